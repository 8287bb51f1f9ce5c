#!/usr/bin/python3
"""Faults on a live CAN link (label `can`: a real vcan0, inside user-mode Linux where needed).

    test_can_faults.py --board BOARD_SIM --ahrs AHRS

One `ahrs run --can vcan0` through three faults:
  link     vcan0 is taken down for 1 s and brought up mid-stream: the host keeps running, resumes,
           and counts the gap (the first sample after it carries lost > 0).
  foreign  cangen floods other IDs (standard 0x080, extended 0x12345678), FLOOD_FRAMES each at
           2 ms gaps (1000 frames/s together, 3 times our traffic; more starves the single-CPU
           user-mode Linux guest itself): ignored, not one of our samples lost in that window.
           The flood is verified: both cangen run through it and exit 0, and a separate candump
           counts every one of their frames on the bus.
  restart  the board process is killed (SIGKILL) and a new one started: the host resumes with the
           new board's samples and follows its attitude (truth of the new run); the host's record
           replayed with `--filter gyro` does not.
The calibration leaves the gyro bias to the filter (e2e.write_biased_calibration).
"""

import argparse
import csv
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402
from test_serial_e2e import RATE_HZ  # noqa: E402

FLOOD_FRAMES = 2000  # per cangen: 4 s at 2 ms gaps
FLOOD_IDS = (("080", []), ("12345678", ["-e"]))
# After the restart (judged from 10 s on: the filter carries the old attitude and re-converges).
RESTART_RMSE_DEG = (2.0, 2.0, 3.0)
RESTART_MAX_DEG = 6.0


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def ip_link(state):
    r = subprocess.run(["ip", "link", "set", "dev", e2e.CAN_IFACE, state], capture_output=True,
                       text=True, timeout=10)
    e2e.check(r.returncode == 0, f"ip link set {state}: {r.stderr}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--filter", default="mekf", help="the live host's filter (gyro: see the "
                    "test fail)")
    a = ap.parse_args()
    e2e.require_vcan()
    iface = e2e.CAN_IFACE
    w = e2e.workdir("can-faults")
    cal = os.path.join(w, "cal.toml")
    truth1 = os.path.join(w, "truth1.csv")
    truth2 = os.path.join(w, "truth2.csv")
    est = os.path.join(w, "est.csv")
    rec = os.path.join(w, "rec.candump")
    e2e.write_biased_calibration(a.board, cal)

    host = e2e.Proc("host", [a.ahrs, "run", "--can", iface, "--calibration", cal, "--filter",
                             a.filter, "--record", rec, "--out", est, "--format", "csv",
                             "--status-interval", "1"], w)
    time.sleep(1.0)
    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--can", iface, "--duration", "0",
                               "--truth", truth1], w)
    t0 = time.monotonic()

    def at(t):
        time.sleep(max(0.0, t0 + t - time.monotonic()))

    # link down and up
    at(8.0)
    rows_before_down = e2e.csv_rows(est)
    ip_link("down")
    time.sleep(1.0)
    ip_link("up")
    e2e.log(f"vcan0 down for 1 s after {rows_before_down} rows")
    at(12.0)
    e2e.check(host.alive(), f"the host ended after the link fault: {host.stderr_text()}")
    e2e.check(board.alive(), f"the board ended after the link fault: {board.stderr_text()}")
    rows_after_up = e2e.csv_rows(est)
    e2e.check(rows_after_up > rows_before_down + 2 * RATE_HZ,
              f"the host did not resume after the link came back: {rows_before_down} rows "
              f"before, {rows_after_up} 3 s after")

    # foreign traffic, counted on the bus by a listener of its own
    counted = os.path.join(w, "foreign.candump")
    spy = e2e.Proc("candump-foreign", ["candump", "-L", f"{iface},080:7FF,12345678:1FFFFFFF"],
                   w, stdout=counted)
    time.sleep(0.5)
    e2e.check(spy.alive(), f"candump (flood counter) ended early: {spy.stderr_text()}")
    floods = [e2e.Proc(f"cangen{i}", ["cangen", iface, "-I", ident, "-L", "8", "-D", "r",
                                      "-g", "2", "-n", FLOOD_FRAMES, *extra], w)
              for i, (ident, extra) in enumerate(FLOOD_IDS)]
    flood_start_rows = e2e.csv_rows(est)
    time.sleep(1.0)
    for f in floods:
        e2e.check(f.alive(), f"{f.name} ended within 1 s of {FLOOD_FRAMES} frames at 2 ms gaps "
                  f"(rc {f.p.returncode}): {f.stderr_text()}")
    for f in floods:
        rc = f.wait(60)
        e2e.check(rc == 0, f"{f.name} exited with {rc}: {f.stderr_text()}")
    flood_end_rows = e2e.csv_rows(est)
    time.sleep(0.5)
    spy.stop(signal.SIGINT, 5)
    with open(counted) as f:
        ids = [line.split()[2].split("#")[0] for line in f if line.strip()]
    per_id = {ident: ids.count(ident) for ident in ("080", "12345678")}
    e2e.log(f"foreign traffic: {per_id} frames counted on the bus; host rows {flood_start_rows} "
            f"-> {flood_end_rows}")
    e2e.check(all(n == FLOOD_FRAMES for n in per_id.values()),
              f"the flood did not happen as planned: {per_id} frames, {FLOOD_FRAMES} each sent")

    # board killed and restarted
    at(20.0)
    board.stop(signal.SIGKILL, 5)
    kill_rows = e2e.csv_rows(est)
    time.sleep(1.0)
    board2 = e2e.Proc("board2", [a.board, "--scenario", "cart", "--can", iface, "--duration",
                                 "30", "--truth", truth2], w)
    rc = board2.wait(90)
    e2e.check(rc == 0, f"the restarted board exited with {rc}: {board2.stderr_text()}")
    time.sleep(1.0)
    host_rc = host.stop(signal.SIGINT)
    e2e.log("host stderr tail:\n" + "\n".join(host.stderr_text().splitlines()[-3:]))
    e2e.check(host_rc == 0, f"ahrs run exited with {host_rc}")

    out = rows(est)
    # link: the gap is counted on the first sample after it
    gap_rows = [r for r in out[rows_before_down:rows_after_up] if int(r["lost"]) > 0]
    e2e.check(gap_rows, "no sample after the link fault reports lost samples")
    lost = int(gap_rows[0]["lost"])
    e2e.log(f"link fault: first sample after it at counter {gap_rows[0]['counter']}, lost {lost}")
    e2e.check(0.5 * RATE_HZ <= lost <= 3 * RATE_HZ,
              f"link down 1 s at {RATE_HZ} Hz, host counts {lost} lost")
    # foreign: consecutive counters, nothing lost, while the flood ran
    window = out[flood_start_rows:flood_end_rows]
    e2e.check(len(window) >= 3 * RATE_HZ, f"only {len(window)} samples during the flood")
    cs = [int(r["counter"]) for r in window]
    e2e.check(cs == list(range(cs[0], cs[0] + len(cs))) and
              all(r["lost"] == "0" for r in window),
              "samples lost while foreign traffic flooded the bus")
    # restart: the new board's samples come through and the attitude follows its truth
    tail = after_restart(out, kill_rows, os.path.join(w, "after_restart.csv"))
    e2e.check(tail is not None, "fewer than 20 s of samples after the board restart (30 s run)")
    e2e.check_attitude(truth2, tail, RESTART_RMSE_DEG, RESTART_MAX_DEG, skip_s=10.0,
                       min_samples=10 * RATE_HZ, match="order")
    # Negative control: the same input (the host's record) through the gyro-only filter.
    gyro = os.path.join(w, "gyro_only.csv")
    r = subprocess.run([a.ahrs, "replay", rec, "--calibration", cal, "--filter", "gyro", "--out",
                        gyro, "--no-progress"], capture_output=True, text=True, timeout=300)
    e2e.check(r.returncode == 0, f"ahrs replay --filter gyro: {r.stderr}")
    gout = rows(gyro)
    e2e.check([g["counter"] for g in gout] == [o["counter"] for o in out],
              "the replay of the record has other rows than the live run")
    gtail = after_restart(gout, kill_rows, os.path.join(w, "gyro_after_restart.csv"))
    rc, gs = e2e.attitude_within(truth2, gtail, RESTART_RMSE_DEG, RESTART_MAX_DEG, skip_s=10.0,
                                 min_samples=10 * RATE_HZ, match="order")
    e2e.log(f"negative control, --filter gyro after the restart: {e2e.error_text(gs)}")
    e2e.check(rc == 1, "the gyro-only replay passes the restart tolerance")
    e2e.log("PASS")


def after_restart(out, kill_rows, path):
    """The rows of the new board (written to path as CSV), None when under 20 s of them. The host
    keeps its own unwrapped counter across the board's restart (the new board counts from 0
    again): the new board's samples start after the last jump in that counter."""
    after = out[kill_rows:]
    jumps = [i for i in range(1, len(after))
             if int(after[i]["counter"]) != int(after[i - 1]["counter"]) + 1]
    if jumps:
        after = after[jumps[-1]:]
    if len(after) < 20 * RATE_HZ:
        return None
    with open(path, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        wr.writeheader()
        wr.writerows(after)
    return path


if __name__ == "__main__":
    main()

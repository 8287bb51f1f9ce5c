#!/usr/bin/python3
"""Faults on a live CAN link (label `can`: a real vcan0, inside user-mode Linux where needed).

    test_can_faults.py --board BOARD_SIM --ahrs AHRS

One `ahrs run --can vcan0` through three faults:
  link     vcan0 is taken down for 1 s and brought up mid-stream: the host keeps running, resumes,
           and counts the gap (the first sample after it carries lost > 0).
  foreign  cangen floods other IDs (standard 0x080, extended 0x12345678) for 4 s at 2 ms gaps
           each (1000 frames/s, 3 times our traffic; more starves the single-CPU user-mode Linux
           guest itself): ignored, not one of our samples lost in that window.
  restart  the board process is killed (SIGKILL) and a new one started: the host resumes with the
           new board's samples and follows its attitude (truth of the new run).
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
    a = ap.parse_args()
    e2e.require_vcan()
    iface = e2e.CAN_IFACE
    w = e2e.workdir("can-faults")
    cal = os.path.join(w, "cal.toml")
    truth1 = os.path.join(w, "truth1.csv")
    truth2 = os.path.join(w, "truth2.csv")
    est = os.path.join(w, "est.csv")
    r = subprocess.run([a.board, "--write-calibration", cal], capture_output=True, text=True,
                       timeout=30)
    e2e.check(r.returncode == 0, f"--write-calibration failed: {r.stderr}")

    host = e2e.Proc("host", [a.ahrs, "run", "--can", iface, "--calibration", cal, "--out", est,
                             "--format", "csv", "--status-interval", "1"], w)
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

    # foreign traffic
    floods = [e2e.Proc(f"cangen{i}", ["cangen", iface, "-I", ident, "-L", "8", "-D", "r",
                                      "-g", "2", *extra], w)
              for i, (ident, extra) in enumerate([("080", []), ("12345678", ["-e"])])]
    flood_start_rows = e2e.csv_rows(est)
    time.sleep(4.0)
    for f in floods:
        f.stop(signal.SIGINT, 5)
    flood_end_rows = e2e.csv_rows(est)
    e2e.log(f"foreign traffic for 4 s: host rows {flood_start_rows} -> {flood_end_rows}")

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
    # The host keeps its own unwrapped counter across the board's restart (the new board counts
    # from 0 again): the new board's samples start after the last jump in that counter.
    after = out[kill_rows:]
    jumps = [i for i in range(1, len(after))
             if int(after[i]["counter"]) != int(after[i - 1]["counter"]) + 1]
    if jumps:
        after = after[jumps[-1]:]
    e2e.check(len(after) >= 20 * RATE_HZ,
              f"only {len(after)} samples after the board restart (30 s run)")
    tail = os.path.join(w, "after_restart.csv")
    with open(tail, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        wr.writeheader()
        wr.writerows(after)
    # The filter carries over the old attitude and re-converges: judge from 10 s on.
    e2e.check_attitude(truth2, tail, (2.0, 2.0, 3.0), 6.0, skip_s=10.0,
                       min_samples=10 * RATE_HZ, match="order")
    e2e.log("PASS")


if __name__ == "__main__":
    main()

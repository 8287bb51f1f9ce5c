#!/usr/bin/python3
"""End to end over SocketCAN (label `can`: a real vcan0, inside user-mode Linux where needed).

    test_can_e2e.py --board BOARD_SIM --ahrs AHRS [--duration S]

One board run, three checks:
  live     ahrs-board-sim (cart scenario, --truth) -> vcan0 -> `ahrs run --can vcan0`: every
           sample set arrives (none lost), and the attitude matches the truth (TOLERANCE_* of
           test_serial_e2e, the gyro bias left to the filter as there); the capture below
           replayed with `--filter gyro` does not.
  replay   `candump -l vcan0` captured the same traffic; `ahrs replay` of that capture gives the
           same attitude as the live run, sample for sample.
  player   `canplayer` plays the capture onto vcan0 (real time); a second `ahrs run --can vcan0`
           decodes it to the same attitude, sample for sample.
"""

import argparse
import csv
import glob
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402
from test_serial_e2e import (BIAS_TOLERANCE_DPS, RATE_HZ, STILL_S, TOLERANCE_MAX_DEG,  # noqa: E402
                             TOLERANCE_RMSE_DEG)

# Same pipeline, same samples: the outputs may differ only in the last printed digit.
SAME_Q_TOL = 1e-6
SAME_DEG_TOL = 1e-4


def read_est(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def compare_runs(a_rows, b_rows, what):
    """The two outputs cover the same samples with the same attitude."""
    e2e.check(len(a_rows) > 0, f"{what}: no rows")
    e2e.check(len(a_rows) == len(b_rows),
              f"{what}: {len(b_rows)} rows, the live run has {len(a_rows)}")
    worst_q = worst_deg = 0.0
    for i, (a, b) in enumerate(zip(a_rows, b_rows)):
        e2e.check(a["counter"] == b["counter"],
                  f"{what}: row {i}: counter {b['counter']}, live {a['counter']}")
        for k in ("qw", "qx", "qy", "qz"):
            worst_q = max(worst_q, abs(float(a[k]) - float(b[k])))
        for k in ("roll", "pitch", "yaw"):
            d = abs(float(a[k]) - float(b[k]))
            worst_deg = max(worst_deg, min(d, 360.0 - d))
    e2e.log(f"{what}: {len(a_rows)} rows, largest difference to the live run: "
            f"q {worst_q:.2e}, angles {worst_deg:.2e} deg")
    e2e.check(worst_q <= SAME_Q_TOL and worst_deg <= SAME_DEG_TOL,
              f"{what}: attitude differs from the live run (q {worst_q}, {worst_deg} deg)")


def settle(path, polls=50):
    last = -1
    for _ in range(polls):
        n = e2e.csv_rows(path)
        if n == last:
            return n
        last = n
        e2e.time.sleep(0.2)
    return last


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--filter", default="mekf", help="the live host's filter (gyro: see the "
                    "test fail)")
    a = ap.parse_args()
    e2e.require_vcan()
    iface = e2e.CAN_IFACE

    w = e2e.workdir("can")
    cal = os.path.join(w, "cal.toml")
    truth = os.path.join(w, "truth.csv")
    live = os.path.join(w, "live.csv")
    e2e.write_biased_calibration(a.board, cal)

    # Listeners first (CAN is a broadcast bus): the capture and the live host see every frame.
    dump = e2e.Proc("candump", ["candump", "-l", iface], w, cwd=w)
    host = e2e.Proc("host", [a.ahrs, "run", "--can", iface, "--calibration", cal, "--filter",
                             a.filter, "--out", live, "--format", "csv"], w)
    e2e.time.sleep(1.0)
    e2e.check(host.alive(), f"ahrs run ended early: {host.stderr_text()}")
    e2e.check(dump.alive(), f"candump ended early: {dump.stderr_text()}")
    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--can", iface, "--rate", RATE_HZ,
                               "--duration", a.duration, "--truth", truth], w)
    rc = board.wait(a.duration + 60)
    e2e.check(rc is not None, f"the board did not end within {a.duration + 60} s")
    e2e.check(rc == 0, f"the board exited with {rc}: {board.stderr_text()}")
    settle(live)
    host_rc = host.stop(signal.SIGINT)
    dump.stop(signal.SIGINT)
    e2e.log("host stderr tail:\n" + "\n".join(host.stderr_text().splitlines()[-4:]))
    e2e.check(host_rc == 0, f"ahrs run exited with {host_rc} after SIGINT")

    # live
    truth_rows = e2e.csv_rows(truth)
    live_rows = read_est(live)
    e2e.log(f"board samples {truth_rows}, live attitude rows {len(live_rows)}")
    e2e.check(truth_rows >= 0.95 * a.duration * RATE_HZ, f"only {truth_rows} truth rows")
    # Every set from the end of the host's start-up still period (gyro null) on, none missing.
    counters = [int(r["counter"]) for r in live_rows]
    e2e.check(len(counters) > 0 and counters[0] <= STILL_S * RATE_HZ,
              f"live: first attitude at counter {counters[:1]}")
    e2e.check(counters == list(range(counters[0], truth_rows)),
              f"live: {len(live_rows)} attitude rows, counters {counters[0]}..{counters[-1]}, "
              f"for {truth_rows} sample sets sent: sets missing")
    e2e.check(all(r["lost"] == "0" for r in live_rows), "live: the host reports lost samples")
    min_samples = int((a.duration - STILL_S - 6) * RATE_HZ)
    e2e.check_attitude(truth, live, TOLERANCE_RMSE_DEG, TOLERANCE_MAX_DEG,
                       min_samples=min_samples, match="counter")
    e2e.check_bias_estimate(live, a.duration, BIAS_TOLERANCE_DPS)

    # replay of the candump capture
    logs = glob.glob(os.path.join(w, "candump-*.log"))
    e2e.check(len(logs) == 1, f"candump -l wrote {logs}")
    capture = logs[0]
    with open(capture) as f:
        lines = f.read().splitlines()
    e2e.log(f"candump capture {os.path.basename(capture)}: {len(lines)} frames")
    e2e.check(len(lines) >= 3 * truth_rows, f"capture has {len(lines)} frames for "
              f"{truth_rows} sample sets (3 frames each)")
    replay = os.path.join(w, "replay.csv")
    r = e2e.subprocess.run([a.ahrs, "replay", capture, "--calibration", cal, "--out", replay,
                            "--no-progress"], capture_output=True, text=True, timeout=120)
    e2e.check(r.returncode == 0, f"ahrs replay failed ({r.returncode}): {r.stderr}")
    compare_runs(live_rows, read_est(replay), "replay of the candump capture")
    e2e.check_gyro_only_fails(a.ahrs, capture, cal, truth, TOLERANCE_RMSE_DEG, TOLERANCE_MAX_DEG,
                              match="counter", min_samples=min_samples, workdir_path=w)

    # canplayer of the capture onto vcan0, decoded by a second live host
    played = os.path.join(w, "played.csv")
    host2 = e2e.Proc("host2", [a.ahrs, "run", "--can", iface, "--calibration", cal, "--out",
                               played, "--format", "csv"], w)
    e2e.time.sleep(1.0)
    e2e.check(host2.alive(), f"ahrs run ended early: {host2.stderr_text()}")
    player = e2e.Proc("canplayer", ["canplayer", "-I", capture], w)
    rc = player.wait(a.duration + 60)
    e2e.check(rc == 0, f"canplayer: exit {rc}: {player.stderr_text()}")
    settle(played)
    host2_rc = host2.stop(signal.SIGINT)
    e2e.check(host2_rc == 0, f"ahrs run (canplayer) exited with {host2_rc}")
    compare_runs(live_rows, read_est(played), "canplayer -> vcan0 -> ahrs run")
    e2e.log("PASS")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""End to end over a pty: ahrs-board-sim (cart scenario, --truth) -> pty -> `ahrs run --serial`.

    test_serial_e2e.py --board BOARD_SIM --ahrs AHRS --form checked|paper [--duration S]

The simulated board writes its frames to a pseudo-terminal (its UART, paced at 115200 baud); the
host reads it with its real termios serial code, calibrates with the board's nominal calibration
and fuses. The attitude must match the scenario's truth: see TOLERANCE below. Every sample the
board sent must come out (checked form: by counter, none lost; paper form: by count).
"""

import argparse
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402

# RMSE limits (roll, pitch, yaw) and the largest total attitude error of any sample, degrees,
# after the first 5 s (filter start-up). The simulated sensors have noise, bias, drift and
# quantisation; the cart's roll/pitch jitter and the loop through +-180 deg of yaw are the load.
# Measured (2-core machine under heavy load): checked 0.35/0.21/0.50 RMSE, 1.36 max; paper
# 0.70/0.34/0.87, 3.43 max. The paper form has no counter: a stall of either process makes the
# host see an arrival gap and assume lost samples (wrong dt), hence its wider limits.
TOLERANCE_RMSE_DEG = (1.0, 1.0, 1.5)
TOLERANCE_MAX_DEG = 3.0
PAPER_TOLERANCE_RMSE_DEG = (1.5, 1.5, 2.0)
PAPER_TOLERANCE_MAX_DEG = 6.0
RATE_HZ = 100
STILL_S = 2  # the host's default start-up still period (gyro null)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--form", choices=["checked", "paper"], required=True)
    ap.add_argument("--duration", type=float, default=40.0)
    a = ap.parse_args()

    w = e2e.workdir(f"serial-{a.form}")
    cal = os.path.join(w, "cal.toml")
    truth = os.path.join(w, "truth.csv")
    est = os.path.join(w, "est.csv")
    r = e2e.subprocess.run([a.board, "--write-calibration", cal], capture_output=True,
                           text=True, timeout=30)
    e2e.check(r.returncode == 0 and os.path.exists(cal),
              f"ahrs-board-sim --write-calibration failed: {r.stderr}")

    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--form", a.form, "--out", "pty",
                               "--rate", RATE_HZ, "--duration", a.duration, "--truth", truth],
                     w)
    pty = e2e.wait_pty(board)
    host = e2e.Proc("host", [a.ahrs, "run", "--serial", pty, "--baud", "115200",
                             "--calibration", cal, "--out", est, "--format", "csv"], w)
    rc = board.wait(a.duration + 60)
    e2e.check(rc is not None, f"the board did not end within {a.duration + 60} s")
    e2e.check(rc == 0, f"the board exited with {rc}: {board.stderr_text()}")
    # The host has read everything once its output stops growing.
    last = -1
    for _ in range(50):
        n = e2e.csv_rows(est)
        if n == last:
            break
        last = n
        e2e.time.sleep(0.2)
    host_rc = host.stop(signal.SIGINT)
    e2e.log(f"host exit code {host_rc}; host stderr tail:\n" +
            "\n".join(host.stderr_text().splitlines()[-5:]))
    e2e.check(host_rc == 0, f"ahrs run exited with {host_rc} after SIGINT")

    truth_rows = e2e.csv_rows(truth)
    est_rows = e2e.csv_rows(est)
    e2e.log(f"board samples (truth rows) {truth_rows}, host attitude rows {est_rows}")
    e2e.check(truth_rows >= 0.95 * a.duration * RATE_HZ,
              f"the board wrote {truth_rows} truth rows for {a.duration} s at {RATE_HZ} Hz")
    # The host opens the pty after the board created it (at most the first second may be missed)
    # and measures the gyro null over the first STILL_S of still samples before its first output.
    e2e.check(est_rows >= truth_rows - RATE_HZ * (1 + STILL_S),
              f"the host produced {est_rows} attitude rows for {truth_rows} samples")
    e2e.check(est_rows <= truth_rows, f"{est_rows} attitude rows for {truth_rows} samples")
    paper = a.form == "paper"
    s = e2e.check_attitude(truth, est, PAPER_TOLERANCE_RMSE_DEG if paper else TOLERANCE_RMSE_DEG,
                           PAPER_TOLERANCE_MAX_DEG if paper else TOLERANCE_MAX_DEG,
                           min_samples=int((a.duration - STILL_S - 6) * RATE_HZ))
    if a.form == "checked":
        e2e.check(s["match"] == "counter", "checked-form output should carry the counter")
    e2e.log("PASS")


if __name__ == "__main__":
    main()

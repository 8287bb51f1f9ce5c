#!/usr/bin/python3
"""End to end over a pty: ahrs-board-sim (cart scenario, --truth) -> pty -> `ahrs run --serial`.

    test_serial_e2e.py --board BOARD_SIM --ahrs AHRS --form checked|paper [--duration S]
                       [--filter NAME]

The simulated board writes its frames to a pseudo-terminal (its UART, paced at 115200 baud); the
host reads it with its real termios serial code, calibrates with the board's nominal calibration
and fuses. The calibration carries the nominal gyro null (e2e.NOMINAL_GYRO_NULL), so the
simulated gyro's bias stays in the rates and the filter has to estimate it. The attitude must
match the scenario's truth: see TOLERANCE below; the bias estimate must match the simulated bias.
Every sample the board sent must come out (checked form: by counter, none lost; paper form: by
count). Negative control: the host's record of the run replayed with `--filter gyro` (no fusion)
must fail the same tolerance. `--filter gyro` on the live host shows the test failing.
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
# Set from what mekf measures with the gyro bias left to it: the largest of each figure over the
# runs below (40 s, 2-core machine under heavy load), times MARGIN.
#   checked: 4 runs of this test and 2 of e2e_serial_corrupted: RMSE 0.355..0.371 /
#            0.208..0.221 / 0.732..0.837, largest error 1.546..1.688
#   paper:   5 runs: RMSE 0.449..1.460 / 0.297..1.397 / 0.594..1.762, largest 1.581..5.945 (no
#            counter: a stall of either process makes the host see an arrival gap and assume
#            lost samples, hence the spread; the largest figures are of a run with user-mode
#            Linux and a parallel ctest on the 2-core machine, where the host assumed 128 lost)
# The gyro-only filter on the same input (the negative control below): checked RMSE 4.75..4.95 /
# 5.55..5.67 / 8.62..10.65, largest 16.07..18.04; paper 4.98..6.36 / 5.20..7.20 / 3.15..3.58,
# largest 13.25..14.92 (order-matched). Without the bias it passed all three (issue 12).
MARGIN = 1.5
CHECKED_MEASURED_RMSE_DEG = (0.371, 0.221, 0.837)
CHECKED_MEASURED_MAX_DEG = 1.688
PAPER_MEASURED_RMSE_DEG = (1.460, 1.397, 1.762)
PAPER_MEASURED_MAX_DEG = 5.945
TOLERANCE_RMSE_DEG = tuple(round(MARGIN * x, 2) for x in CHECKED_MEASURED_RMSE_DEG)
TOLERANCE_MAX_DEG = round(MARGIN * CHECKED_MEASURED_MAX_DEG, 2)
PAPER_TOLERANCE_RMSE_DEG = tuple(round(MARGIN * x, 2) for x in PAPER_MEASURED_RMSE_DEG)
PAPER_TOLERANCE_MAX_DEG = round(MARGIN * PAPER_MEASURED_MAX_DEG, 2)
# The mekf's gyro bias estimate at the end of the run against the simulated bias, per axis.
BIAS_TOLERANCE_DPS = 0.15
RATE_HZ = 100
STILL_S = 2  # the host's default start-up still period (gyro null; not used with a file null)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--form", choices=["checked", "paper"], required=True)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--filter", default="mekf", help="the live host's filter (gyro: see the "
                    "test fail)")
    a = ap.parse_args()

    w = e2e.workdir(f"serial-{a.form}")
    cal = os.path.join(w, "cal.toml")
    truth = os.path.join(w, "truth.csv")
    est = os.path.join(w, "est.csv")
    rec = os.path.join(w, "rec.log")
    e2e.write_biased_calibration(a.board, cal)

    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--form", a.form, "--out", "pty",
                               "--rate", RATE_HZ, "--duration", a.duration, "--truth", truth],
                     w)
    pty = e2e.wait_pty(board)
    host = e2e.Proc("host", [a.ahrs, "run", "--serial", pty, "--baud", "115200",
                             "--calibration", cal, "--filter", a.filter, "--record", rec,
                             "--out", est, "--format", "csv"], w)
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
    tol_rmse = PAPER_TOLERANCE_RMSE_DEG if paper else TOLERANCE_RMSE_DEG
    tol_max = PAPER_TOLERANCE_MAX_DEG if paper else TOLERANCE_MAX_DEG
    min_samples = int((a.duration - STILL_S - 6) * RATE_HZ)
    s = e2e.check_attitude(truth, est, tol_rmse, tol_max, min_samples=min_samples)
    if a.form == "checked":
        e2e.check(s["match"] == "counter", "checked-form output should carry the counter")
    e2e.check_bias_estimate(est, a.duration, BIAS_TOLERANCE_DPS)
    e2e.check_gyro_only_fails(a.ahrs, rec, cal, truth, tol_rmse, tol_max, match=s["match"],
                              min_samples=min_samples)
    e2e.log("PASS")


if __name__ == "__main__":
    main()

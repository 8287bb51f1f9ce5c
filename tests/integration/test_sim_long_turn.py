#!/usr/bin/python3
"""A level turn for 20 minutes at the board's CAN rate (100 Hz), through the whole chain.

    test_sim_long_turn.py --board BOARD_SIM --ahrs AHRS [--minutes M]

The scenario of the soak run (scripts/soak_scenario.toml: 6 deg/s without end, the gyro's bias
random walk of 0.003 deg/s/sqrt(s)) on the simulated board (`ahrs-board-sim --fast`, frames to a
file at 921600 baud, the truth beside), replayed by the host with the board's nominal calibration
and compared with the truth by the board's counter (scripts/attitude_error.py). The bias of the
gyros drifts the whole time and there is no rest to measure it, so the filter must follow it
through the magnetometer in motion:

  default             heading RMSE <= 0.9 deg, largest total error <= 2 deg (the filter with the
                      board's gyro bias walk; measured 0.45 and 1.03 deg with the gyro scale
                      state, 0.73 and 1.70 deg before it)
  negative control    the same replay with BROAD's bias walk ([filter.params]
                      gyro_bias_rw_radps2_rthz = 5e-6, the estimator's generic default) must
                      fail that bound (measured 1.19 and 2.62 deg; 3.45 and 6.11 before the scale
                      state, whose random walk, at a constant rate, follows part of a drifting
                      vertical bias): the test can tell the two.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
MAX_YAW_RMSE_DEG = 0.9
MAX_TOTAL_DEG = 2.0


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exit {r.returncode}: {r.stderr.strip()[-400:]}")
    return r


def score(a, frames, truth, cal, work, name, config=None):
    est = os.path.join(work, name + ".csv")
    cmd = [a.ahrs, "replay", frames, "--calibration", cal, "--out", est]
    if config:
        cmd += ["--config", config]
    run(cmd)
    r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "attitude_error.py"),
                        "--truth", truth, "--est", est, "--skip-s", "20", "--json"],
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        sys.exit(f"FAIL: attitude_error.py {name}: {r.stderr.strip()}")
    s = json.loads(r.stdout)
    if s["matched"] < 0.9 * a.minutes * 60 * 100:
        sys.exit(f"FAIL: {name}: only {s['matched']} samples matched the truth")
    yaw, total = s["rmse_deg"]["yaw"], s["total_max_deg"]
    print(f"{name}: yaw RMSE {yaw:.3f} deg, largest total {total:.3f} deg, "
          f"{s['matched']} samples matched")
    return yaw, total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--minutes", type=float, default=20.0)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="ahrs-long-turn-") as work:
        frames, truth = os.path.join(work, "turn.txt"), os.path.join(work, "truth.csv")
        cal = os.path.join(work, "cal.toml")
        run([a.board, "--scenario-file", os.path.join(ROOT, "scripts", "soak_scenario.toml"),
             "--rate", "100", "--baud", "921600", "--duration", str(a.minutes * 60), "--fast",
             "--out", frames, "--truth", truth, "--write-calibration", cal])
        broad = os.path.join(work, "broad_bias_walk.toml")
        with open(broad, "w") as f:
            f.write("[filter.params]\ngyro_bias_rw_radps2_rthz = 5e-6\n")
        yaw, total = score(a, frames, truth, cal, work, "default")
        yaw_b, total_b = score(a, frames, truth, cal, work, "broad-bias-walk", broad)
    ok = yaw <= MAX_YAW_RMSE_DEG and total <= MAX_TOTAL_DEG
    control_fails = yaw_b > MAX_YAW_RMSE_DEG or total_b > MAX_TOTAL_DEG
    if not ok:
        print(f"FAIL: default beyond yaw RMSE {MAX_YAW_RMSE_DEG} / largest {MAX_TOTAL_DEG} deg")
    if not control_fails:
        print("FAIL: the negative control (BROAD's bias walk) passed the bound: the test cannot "
              "tell a filter that does not follow the drift")
    return 0 if ok and control_fails else 1


if __name__ == "__main__":
    sys.exit(main())

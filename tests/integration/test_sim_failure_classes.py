#!/usr/bin/python3
"""The held-out failure classes of issue 9 on the simulated board, through the whole chain.

    test_sim_failure_classes.py --board BOARD_SIM --ahrs AHRS [--scenario NAME]...

For each scenario the real firmware runs on the simulated board (`ahrs-board-sim --fast`, frames
to a file, the truth beside), the host replays the frames with the board's nominal calibration
(`ahrs replay`: decoding, fixed-point calibration, start-up gyro null, the filter), and the
attitude is compared with the truth by the board's sample counter:

  fast-rotation   bursts to 1500 deg/s with 30 s rests, +0.3 % gyro scale error on z:
                  15 s into each rest the heading error of `mekf` is below 1 deg; `gyro` (no
                  fusion) keeps more than 3 deg after one of the bursts.
  carried-magnet  a magnet fixed to the sensor for 60 s while it turns (norm +-30 %, direction
                  20-30 deg off): the heading error of `mekf` stays below 3 deg through the 60 s
                  and the 20 s after; `paper` (no disturbance rejection) and `mekf` without
                  its azimuth check (mag_heading_tol_rad = 0) go beyond 3 deg.
  tapping         taps every 0.7 s through slow motion and rest: tilt below 1.5 deg and heading
                  below 2 deg for `mekf`.
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402

RATE_HZ = 200
# A line that carries every frame at RATE_HZ (83-byte frames: 16.6 kB/s); the board's default
# 115200 baud carries 11.5 kB/s and the firmware drops a third of the frames.
BAUD = 460800


def load_csv(path, cols):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        idx = [header.index(c) for c in cols]
        data = [[float(row[i]) for i in idx] for row in reader if row]
    return np.array(data)


def errors(truth_path, est_path):
    """Per matched sample: truth time, heading error, tilt error (deg), by counter."""
    t = load_csv(truth_path, ["counter", "t", "qw", "qx", "qy", "qz"])
    e = load_csv(est_path, ["counter", "qw", "qx", "qy", "qz"])
    by_counter = {int(c) % 65536: i for i, c in enumerate(t[:, 0])}
    rows = []
    for c, w, x, y, z in e:
        i = by_counter.get(int(c) % 65536)
        if i is None or not math.isfinite(w):
            continue
        tw, tx, ty, tz = t[i, 2:6]
        # d = q_est (x) q_true^-1, error in the navigation frame; heading about its vertical.
        dw = w * tw + x * tx + y * ty + z * tz
        dz = -w * tz + x * ty - y * tx + z * tw
        dw, dz = abs(dw), abs(dz)
        heading = 2 * math.degrees(math.atan2(dz, dw))
        tilt = 2 * math.degrees(math.acos(min(1.0, math.hypot(dw, dz))))
        rows.append((t[i, 1], heading, tilt))
    return np.array(rows)


def run_chain(a, scenario, filt, workdir, params=None):
    """Board -> frames -> `ahrs replay --filter filt` (with [filter.params] `params`): errors."""
    base = os.path.join(workdir, scenario)
    raw, truth, cal = base + ".raw", base + "_truth.csv", base + "_cal.toml"
    if not os.path.exists(raw):
        r = e2e.subprocess.run([a.board, "--scenario", scenario, "--fast", "--rate", str(RATE_HZ),
                                "--baud", str(BAUD), "--out", raw, "--truth", truth,
                                "--write-calibration", cal, "--seed", "3"],
                               capture_output=True, text=True, timeout=300)
        e2e.check(r.returncode == 0, f"ahrs-board-sim {scenario} failed: {r.stderr}")
    est = f"{base}_{filt}{'_params' if params else ''}.csv"
    cmd = [a.ahrs, "replay", raw, "--calibration", cal, "--filter", filt, "--rate", str(RATE_HZ),
           "--out", est]
    if params:
        conf = base + "_params.toml"
        with open(conf, "w") as f:
            f.write("[filter.params]\n" + "".join(f"{k} = {v}\n" for k, v in params.items()))
        cmd += ["--config", conf]
    r = e2e.subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    e2e.check(r.returncode == 0, f"ahrs replay {scenario} {filt} failed: {r.stderr}")
    err = errors(truth, est)
    e2e.check(len(err) > 1000, f"{scenario} {filt}: only {len(err)} samples matched")
    return err


def at(err, t_s):
    i = int(np.argmin(np.abs(err[:, 0] - t_s)))
    return err[i]


def fast_rotation(a, w):
    lead_in, burst, rest = 10.0, 10.0, 30.0  # the scenario's defaults (scenario.hpp)
    checks = [lead_in + k * (burst + rest) + burst + 15.0 for k in range(3)]
    mekf = run_chain(a, "fast-rotation", "mekf", w)
    heads = [at(mekf, t)[1] for t in checks]
    e2e.log(f"fast-rotation mekf: heading 15 s into each rest {[round(h, 3) for h in heads]} deg")
    e2e.check(max(heads) < 1.0, f"fast-rotation: mekf heading {heads} deg, limit 1")
    gyro = run_chain(a, "fast-rotation", "gyro", w)
    gheads = [at(gyro, t)[1] for t in checks]
    e2e.log(f"fast-rotation gyro: {[round(h, 2) for h in gheads]} deg")
    e2e.check(max(gheads) > 3.0, f"fast-rotation: gyro alone {gheads} deg (scenario too easy)")


def carried_magnet(a, w):
    lead_in, start = 10.0, 30.0  # the magnet is on for 60 s from here, the turning goes on 20 s
    # `mekf` without its check of the field's azimuth against the heading (the magnet gives the
    # reference's norm and dip at moments) and `paper` (no rejection at all) must fail.
    runs = (("mekf", None), ("mekf", {"mag_heading_tol_rad": 0}), ("paper", None))
    for filt, params in runs:
        err = run_chain(a, "carried-magnet", filt, w, params)
        window = err[err[:, 0] >= lead_in + start]
        worst = float(np.max(window[:, 1]))
        name = filt + (" " + str(params) if params else "")
        e2e.log(f"carried-magnet {name}: max heading error from the magnet on {worst:.2f} deg")
        if filt == "mekf" and not params:
            e2e.check(worst < 3.0, f"carried-magnet: mekf heading {worst:.2f} deg, limit 3")
        else:
            e2e.check(worst > 3.0, f"carried-magnet: {name} {worst:.2f} deg (scenario too easy)")


def tapping(a, w):
    err = run_chain(a, "tapping", "mekf", w)
    settled = err[err[:, 0] > 10.0]
    h, t = float(np.max(settled[:, 1])), float(np.max(settled[:, 2]))
    e2e.log(f"tapping mekf: max heading {h:.2f} deg, max tilt {t:.2f} deg")
    e2e.check(h < 2.0 and t < 1.5, f"tapping: heading {h:.2f} (limit 2), tilt {t:.2f} (1.5) deg")


SCENARIOS = {"fast-rotation": fast_rotation, "carried-magnet": carried_magnet,
             "tapping": tapping}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--scenario", action="append", choices=sorted(SCENARIOS))
    a = ap.parse_args()
    w = e2e.workdir("sim_failure_classes")
    for name in a.scenario or sorted(SCENARIOS):
        SCENARIOS[name](a, w)
    e2e.log("PASS")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""How far the estimate lags BROAD's truth: inclination RMSE per trial against a shift.

    build/host-release/tests/host/estimator/est_broad_runner mekf gyro_delay_s=0 dump=DIR
    /usr/bin/python3 scripts/broad_lag.py DIR [--broad ../shared/data/broad]

For each DIR/<trial>_mekf.csv it compares the truth of sample i with the estimate of sample
i + s (linearly interpolated between samples) for s = 0 to 3 samples, and prints the RMSE of the
angle between the two "up" vectors in the sensor frame (the inclination error, without BROAD's
alignment; so it differs a little from `ahrs eval`). The s with the smallest figure is the lag.
"""

import argparse
import glob
import gzip
import os

import numpy as np

SHIFTS = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)


def up(a):
    """The navigation frame's vertical in the sensor frame, per row of quaternions qw..qz."""
    w, x, y, z = (a[c] for c in ("qw", "qx", "qy", "qz"))
    return np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], 1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dump", help="est_broad_runner dump=DIR output")
    ap.add_argument("--broad", default="../shared/data/broad")
    a = ap.parse_args()
    files = sorted(glob.glob(os.path.join(a.dump, "*_mekf.csv")))
    if not files:
        raise SystemExit(f"no *_mekf.csv in {a.dump}")
    print("%-45s %s" % ("trial", " ".join("%+7.1f" % s for s in SHIFTS)))
    for f in files:
        trial = os.path.basename(f)[: -len("_mekf.csv")]
        with gzip.open(os.path.join(a.broad, trial + ".csv.gz")) as g:
            truth = np.genfromtxt(g, delimiter=",", names=True)
        ut, ue = up(truth), up(np.genfromtxt(f, delimiter=",", names=True))
        n = min(len(ut), len(ue))
        ut, ue = ut[:n], ue[:n]
        ok = np.isfinite(ut[:, 0]) & np.isfinite(ue[:, 0])
        out = []
        for s in SHIFTS:
            k, fr = int(np.floor(s)), s - np.floor(s)
            b = (1 - fr) * np.roll(ue, -k, axis=0) + fr * np.roll(ue, -k - 1, axis=0)
            b /= np.linalg.norm(b, axis=1, keepdims=True)
            m = ok & np.roll(ok, -k) & np.roll(ok, -k - 1)
            m[:10] = m[-10:] = False
            c = np.clip((ut * b).sum(1)[m], -1, 1)
            out.append(np.sqrt((np.degrees(np.arccos(c)) ** 2).mean()))
        print("%-45s %s" % (trial, " ".join("%7.3f" % v for v in out)))


if __name__ == "__main__":
    main()

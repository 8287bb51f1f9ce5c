#!/usr/bin/python3
"""Plots roll, pitch and yaw against time like the paper's Fig. 6, to a PNG file.

Run with /usr/bin/python3 (Debian's python3-numpy and python3-matplotlib); `ahrs plot` calls it.

    /usr/bin/python3 scripts/plot_attitude.py --out fig.png \
        [--truth TRUTH.csv[.gz]] [--title TEXT] [--max-points N] EST.csv[=LABEL] ...

EST.csv: output of `ahrs estimate` (columns t, roll, pitch, yaw in degrees), one per filter.
TRUTH: any CSV with t and either roll_deg, pitch_deg, yaw_deg (ahrs-board-sim --truth), or roll,
pitch, yaw, or a quaternion qw, qx, qy, qz (e.g. a BROAD trial, sensor-to-ENU); NaN rows are gaps.
The truth must be in the same navigation frame as the estimates (NED, or ENU with --frame enu).
Files ending in .gz are read compressed.
The PNG is written beside --out and renamed into place (a failure leaves an existing file as it
was); a device or other non-regular --out is written directly. Exit 3 when --out cannot be written.
"""

import argparse
import csv
import gzip
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_columns(path):
    """Returns {column name: numpy array of float} for a CSV file with a header line."""
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            sys.exit(f"plot_attitude: {path}: empty file")
        rows = []
        for line_no, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                sys.exit(f"plot_attitude: {path}:{line_no}: {len(row)} fields, header has "
                         f"{len(header)}")
            rows.append(row)

    def num(s):
        s = s.strip()
        if not s:
            return math.nan
        try:
            return float(s)
        except ValueError:
            return math.nan

    data = np.array([[num(v) for v in r] for r in rows], dtype=float).reshape(-1, len(header))
    return {name: data[:, i] for i, name in enumerate(header)}


def euler_zyx_deg(qw, qx, qy, qz):
    """ZYX Euler angles (roll, pitch, yaw) in degrees of body-to-nav quaternions."""
    n = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qx * qz), -1.0, 1.0))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return np.degrees(roll), np.degrees(pitch), np.degrees(yaw)


def angles(cols, path):
    for names in (("roll_deg", "pitch_deg", "yaw_deg"), ("roll", "pitch", "yaw")):
        if all(n in cols for n in names):
            return tuple(cols[n] for n in names)
    if all(n in cols for n in ("qw", "qx", "qy", "qz")):
        return euler_zyx_deg(cols["qw"], cols["qx"], cols["qy"], cols["qz"])
    sys.exit(f"plot_attitude: {path}: needs roll/pitch/yaw (or _deg) or qw,qx,qy,qz columns")


def decimate(arrays, max_points):
    n = len(arrays[0])
    step = max(1, int(math.ceil(n / max_points)))
    return [a[::step] for a in arrays]


def break_wraps(y):
    """NaN between samples that jump by more than 180 deg, so a wrapped angle draws no vertical
    line across the plot."""
    y = y.copy()
    jump = np.abs(np.diff(y)) > 180.0
    y[1:][jump] = np.nan
    return y


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("estimates", nargs="+", help="EST.csv[=LABEL] from `ahrs estimate`")
    p.add_argument("--truth", help="truth CSV (see above)")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.add_argument("--title", default="", help="figure title")
    p.add_argument("--max-points", type=int, default=6000, help="points per curve (decimation)")
    args = p.parse_args()

    series = []
    for spec in args.estimates:
        path, _, label = spec.partition("=")
        cols = read_columns(path)
        if "t" not in cols:
            sys.exit(f"plot_attitude: {path}: no t column")
        series.append((label or path, cols["t"], *angles(cols, path)))

    truth = None
    if args.truth:
        cols = read_columns(args.truth)
        if "t" not in cols:
            sys.exit(f"plot_attitude: {args.truth}: no t column")
        truth = (cols["t"], *angles(cols, args.truth))

    fig, axes = plt.subplots(3, 1, figsize=(10, 8.5), sharex=True)
    names = ("roll", "pitch", "yaw")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, ax in enumerate(axes):
        if truth is not None:
            t, y = decimate([truth[0], truth[1 + k]], args.max_points)
            ax.plot(t, break_wraps(y), color="0.55", lw=3.0, label="truth")
        for i, (label, t, *ang) in enumerate(series):
            t, y = decimate([t, ang[k]], args.max_points)
            ax.plot(t, break_wraps(y), color=colours[i % len(colours)], lw=0.9, label=label)
        ax.set_ylabel(f"{names[k]} / deg")
        ax.grid(True, alpha=0.3)
        if k != 1:  # roll and yaw live in (-180, 180]
            ax.set_ylim(-185, 185)
            ax.set_yticks([-180, -90, 0, 90, 180])
    axes[0].legend(loc="upper right", fontsize="small", ncol=len(series) + 1)
    axes[-1].set_xlabel("t / s")
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    try:
        save_png(fig, args.out)
    except OSError as e:
        print(f"plot_attitude: {args.out}: cannot be written: {e.strerror or e}", file=sys.stderr)
        sys.exit(3)
    print(f"plot_attitude: wrote {args.out}", file=sys.stderr)


def save_png(fig, out):
    """The figure to OUT: through a temporary file beside it, fsynced, then renamed into place."""
    if os.path.exists(out) and not os.path.isfile(out):
        fig.savefig(out, dpi=110, format="png")
        return
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(out) or ".",
                               prefix="." + os.path.basename(out) + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, dpi=110, format="png")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise


if __name__ == "__main__":
    main()

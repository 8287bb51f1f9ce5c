#!/usr/bin/env python3
"""The same results on the build machine and on the target architecture (run under qemu-user).

Both builds process the committed replay tests/data/cross/cart_50hz.raw.gz (see
make_replay_log.py): the native programs (build/host-release) and the cross-compiled ones.

  integer    cross_dump (decoder counters and frames, calibration parameters, calibrated values
             of every frame and of all 65536 codes, the flash record): byte-identical output.
  replay     `ahrs replay --filter F` for mekf, paper and gyro: the same rows; the columns that
             come from integers (t, t_host, counter, lost, flags, form) byte-identical; the
             floating-point ones within the stated tolerance (TOLERANCE below: the filters use
             libm and Eigen, whose last bits differ between architectures: FMA contraction,
             vectorised reductions, libm implementations).

  compare_archs.py integer --native NATIVE_cross_dump --target TARGET_cross_dump
                           [--emulator QEMU] --log LOG
  compare_archs.py replay --native NATIVE_ahrs --target TARGET_ahrs [--emulator QEMU]
                          --log LOG --calibration TOML
Exit 0 agree, 1 differ, 77 (skipped) when the native build is missing.
"""
import argparse
import csv
import io
import math
import os
import subprocess
import sys

# Largest difference accepted per column (absolute). Quaternion components are printed with 9
# decimals, angles (deg) and att_std with 6, biases (rad/s) with 9.
TOLERANCE = {
    "qw": 1e-6, "qx": 1e-6, "qy": 1e-6, "qz": 1e-6,
    "roll": 1e-4, "pitch": 1e-4, "yaw": 1e-4,
    "bias_x": 1e-8, "bias_y": 1e-8, "bias_z": 1e-8,
    "att_std": 1e-4,
}
EXACT = {"t", "t_host", "counter", "lost", "flags", "form"}


def run(cmd, emulator=None):
    full = ([emulator] if emulator else []) + cmd
    p = subprocess.run(full, capture_output=True, timeout=900)
    if p.returncode != 0:
        sys.exit(f"{' '.join(full)}: exit {p.returncode}\n{p.stderr.decode(errors='replace')}")
    return p.stdout


def need_native(path):
    if not os.access(path, os.X_OK):
        print(f"SKIP: no native build at {path}: build host-release first "
              "(the reference the target is compared with)", file=sys.stderr)
        sys.exit(77)


def compare_integer(args):
    need_native(args.native)
    native = run([args.native, args.log]).decode()
    target = run([args.target, args.log], args.emulator).decode()
    if native == target:
        print(f"integer results identical: {len(native.splitlines())} lines")
        print(native)
        return 0
    for i, (a, b) in enumerate(zip(native.splitlines(), target.splitlines())):
        if a != b:
            print(f"line {i + 1} differs:\n  native: {a}\n  target: {b}")
    print("integer results differ between the architectures")
    return 1


def read_csv(text):
    return list(csv.DictReader(io.StringIO(text.decode())))


def compare_filter(args, filt):
    cmd = ["replay", args.log, "--calibration", args.calibration, "--filter", filt,
           "--status-interval", "0", "--no-progress", "--out", "-"]
    native = read_csv(run([args.native] + cmd))
    target = read_csv(run([args.target] + cmd, args.emulator))
    problems = []
    if len(native) != len(target) or not native:
        return [f"{filt}: {len(native)} rows native, {len(target)} target"], {}
    if list(native[0]) != list(target[0]):
        return [f"{filt}: columns differ: {list(native[0])} vs {list(target[0])}"], {}
    worst = {c: 0.0 for c in TOLERANCE}
    for i, (a, b) in enumerate(zip(native, target)):
        for col in a:
            if col in EXACT or col not in TOLERANCE:
                if a[col] != b[col]:
                    problems.append(f"{filt} row {i + 1} {col}: {a[col]} vs {b[col]}")
                continue
            x, y = float(a[col]), float(b[col])
            if math.isnan(x) or math.isnan(y):
                if math.isnan(x) != math.isnan(y):
                    problems.append(f"{filt} row {i + 1} {col}: {a[col]} vs {b[col]}")
                continue
            d = abs(x - y)
            if col == "yaw":
                d = min(d, 360.0 - d)
            worst[col] = max(worst[col], d)
            if d > TOLERANCE[col]:
                problems.append(f"{filt} row {i + 1} {col}: {a[col]} vs {b[col]} "
                                f"(|d| {d:g} > {TOLERANCE[col]:g})")
    print(f"{filt}: {len(native)} rows; largest differences: "
          + ", ".join(f"{c} {worst[c]:.3g}" for c in TOLERANCE))
    return problems, worst


def compare_replay(args):
    need_native(args.native)
    problems = []
    for filt in ("mekf", "paper", "gyro"):
        p, _ = compare_filter(args, filt)
        problems += p
    if problems:
        print("\n".join(problems[:40]))
        print(f"replay outputs differ: {len(problems)} values outside tolerance or not identical")
        return 1
    print("replay outputs agree (integer columns identical, the others within tolerance)")
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["integer", "replay"])
    ap.add_argument("--native", required=True)
    ap.add_argument("--target", required=True)
    ap.add_argument("--emulator")
    ap.add_argument("--log", required=True)
    ap.add_argument("--calibration")
    args = ap.parse_args()
    return compare_integer(args) if args.what == "integer" else compare_replay(args)


if __name__ == "__main__":
    sys.exit(main())

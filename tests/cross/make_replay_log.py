#!/usr/bin/env python3
"""Makes the committed replay of the cross-architecture tests (tests/data/cross/):

  cart_50hz.raw.gz   50 s of the simulated board (the paper's cart, 50 Hz, checked frames, status
                     sentences; yaw passes +-180 deg at 36 s; the accelerometer z channel
                     saturated from 45 s), then damaged as a bad cable would: in 3 % of the lines
                     a flipped bit, a lost tail, a line lost whole or garbage bytes between lines
                     (seeded, so the file is the same every time)
  board.toml         the board's nominal calibration

  make_replay_log.py --board build/host-release/firmware/board/linux/ahrs-board-sim \
      --out-dir tests/data/cross
"""
import argparse
import gzip
import os
import random
import subprocess
import tempfile


def damage(lines, rng):
    out = []
    for line in lines:
        if rng.random() >= 0.03:
            out.append(line)
            continue
        kind = rng.randrange(4)
        if kind == 0:  # one flipped bit in the body
            i = rng.randrange(1, max(2, len(line) - 2))
            out.append(line[:i] + bytes([line[i] ^ (1 << rng.randrange(7))]) + line[i + 1:])
        elif kind == 1:  # the tail lost
            out.append(line[: rng.randrange(1, len(line))])
        elif kind == 2:  # the line lost whole (a gap in the counter)
            pass
        else:  # garbage between lines
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))))
            out.append(line)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "cart.raw")
        cal = os.path.join(args.out_dir, "board.toml")
        subprocess.run([args.board, "--scenario", "cart", "--rate", "50", "--duration", "50",
                        "--seed", "7", "--fast", "--fault", "saturated:2@45", "--out", raw,
                        "--write-calibration", cal], check=True)
        lines = open(raw, "rb").read().splitlines(keepends=True)
    damaged = b"".join(damage(lines, random.Random(14)))
    # mtime 0 and no name in the header: the same bytes every time.
    with open(os.path.join(args.out_dir, "cart_50hz.raw.gz"), "wb") as f:
        with gzip.GzipFile(filename="", mode="wb", fileobj=f, compresslevel=9, mtime=0) as gz:
            gz.write(damaged)
    print(f"{len(lines)} lines in, {len(damaged)} bytes out")


if __name__ == "__main__":
    main()

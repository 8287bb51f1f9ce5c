#!/usr/bin/env python3
"""The QEMU board variant: the real image's sample path on the emulated Cortex-M4, with the ADC
codes read from a host file through semihosting behind the SPI interface (semihosted_adc.hpp).

  qemu_adc.py frames --qemu Q --image ahrs-fw-qemu-<form>.elf --form checked|paper
                     --vectors qemu_vectors --board-sim ahrs-board-sim --work DIR
      A code sequence recorded from the simulated board (the cart scenario, 15 s at 100 Hz) plus
      edge codes goes to the image; every $GPADC frame it sends must equal, byte for byte and in
      order, what common's encoder on the host makes of the same codes (qemu_vectors frames).
      No frame may be missing, dropped or torn.
  qemu_adc.py erase --qemu Q --image ahrs-fw-qemu-erase.elf --board-sim ahrs-board-sim --work DIR
      The image stores a calibration after 300 ms; its flash erase stalls the chip with every
      interrupt masked for 400 ms (fault injection: QEMU's erases take no time). Every set must
      still arrive, in order; the counter must jump once, by the ticks of the stall (the time base
      survived it: with SysTick's milliseconds lost the jump would be ~0 and the board's time
      400 ms behind); the first status after it says sample_gap = 1, a later one 0.
  qemu_adc.py digest --qemu Q --image ahrs-fw-caldigest.elf --vectors qemu_vectors --work DIR
      The image runs the fixed-point calibration over all 65536 codes for every record of a host
      file and prints a CRC-32 per record through semihosting; each must equal the host's.

QEMU runs under `timeout -s KILL` and must end by itself through semihosting (exit status 0).
The frames run uses `-icount shift=4,sleep=off`: guest time follows the instructions executed (16 ns
each), not the host's clock, so a loaded host cannot starve the guest's main loop into sample
overruns and the run is the same every time (byte-identical output), and idle time is skipped. (The digest run has no timing and runs
faster without it.)
Exit 0 on success; 1 with the reason.
"""
import argparse
import os
import re
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from qemu_boot import checksum_ok, fail, status_fields  # noqa: E402

CODES_FILE = "ahrs-adc-codes.bin"  # the names qemu_variant.cpp opens
RECORDS_FILE = "ahrs-cal-records.bin"
SEMIHOST_OUT = "semihosting.txt"
FRAME_RE = re.compile(r"^\$GPADC,((?:0x[0-9A-F]{4},){9})0x[0-9A-F]{4},N\*[0-9A-F]{2}$")


def edge_sets():
    """Codes at the ends of the range and single bits, in every channel. (A chip whose channels
    all read 0 is the driver's "MISO stuck low" fault, no frame: one code of each chip is 1.)"""
    sets = [[0, 0, 0, 0, 0, 1, 0, 0, 1], [0xFFFF] * 9, [0x5555, 0xAAAA] * 4 + [0x7FFF],
            [0x8000] * 9]
    sets += [[(1 << ((b + c) % 16)) for c in range(9)] for b in range(16)]
    return sets


def recorded_sets(board_sim, work):
    """The simulated board's own frames (checked form): the codes it measured, in order."""
    r = subprocess.run([board_sim, "--scenario", "cart", "--rate", "100", "--duration", "15",
                        "--fast", "--out", "stdout", "--no-status"],
                       capture_output=True, timeout=60, cwd=work)
    if r.returncode != 0:
        fail(f"ahrs-board-sim failed: {r.stderr.decode(errors='replace')}")
    sets = []
    for line in r.stdout.decode("ascii").split("\r\n"):
        m = FRAME_RE.match(line)
        if m:
            sets.append([int(v, 16) for v in m.group(1).rstrip(",").split(",")])
    if len(sets) < 1000:
        fail(f"only {len(sets)} frames recorded from ahrs-board-sim")
    return sets


def run_qemu(a, seconds, icount):
    out_path = os.path.join(a.work, SEMIHOST_OUT)
    if os.path.exists(out_path):
        os.remove(out_path)
    cmd = ["timeout", "-s", "KILL", str(seconds), a.qemu, "-M", "netduinoplus2"]
    cmd += ["-icount", "shift=4,sleep=off"] if icount else []
    cmd += ["-kernel", os.path.abspath(a.image), "-nographic", "-serial", "null", "-serial", "stdio",
           "-monitor", "none", "-chardev", f"file,id=semihost,path={SEMIHOST_OUT}",
           "-semihosting-config", "enable=on,target=native,chardev=semihost"]
    print("running:", " ".join(cmd))
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=a.work, stdin=subprocess.DEVNULL, capture_output=True)
    wall = time.monotonic() - t0
    uart = p.stdout.decode("ascii", errors="replace")
    semihost = open(out_path).read() if os.path.exists(out_path) else ""
    if p.returncode != 0:
        fail(f"QEMU ended with rc {p.returncode} (137: killed by the timeout; the image did not "
             f"finish) {p.stderr.decode(errors='replace')}\n---- semihosting ----\n{semihost}",
             uart[-3000:])
    return uart, semihost, wall


def frames(a):
    os.makedirs(a.work, exist_ok=True)
    sets = recorded_sets(a.board_sim, a.work) + edge_sets()
    with open(os.path.join(a.work, CODES_FILE), "wb") as f:
        for s in sets:
            f.write(struct.pack("<9H", *s))
    expected = subprocess.run([a.vectors, "frames", CODES_FILE, a.form], cwd=a.work,
                              capture_output=True, check=True).stdout.decode("ascii")
    uart, semihost, wall = run_qemu(a, 40, icount=True)
    if f"adc-file sets {len(sets)} done" not in semihost:
        fail(f"the image did not report reading all {len(sets)} sets: {semihost!r}", uart[-2000:])

    # Every sentence starts with '$'; the paper frame has no line end, so split there.
    sentences = ["$" + s for s in uart.split("$")[1:]]
    got = [s for s in sentences if s.startswith("$GPADC")]
    want = ["$" + s for s in expected.split("$")[1:]]
    for i, (g, w) in enumerate(zip(got, want)):
        if g != w:
            fail(f"frame {i} differs:\n  image {g!r}\n  host  {w!r}")
    if len(got) != len(want):
        fail(f"the image sent {len(got)} frames, the host encoder made {len(want)}")
    if "".join(got) != expected:
        fail("the frames differ from the host's bytes")
    others = [s for s in sentences if not s.startswith("$GPADC")]
    for s in others:
        line = s.rstrip("\r\n")
        if not (s.endswith("\r\n") and line[:6] in ("$GPTXT", "$GPSTS") and checksum_ok(line)):
            fail(f"unexpected bytes between the frames: {s!r}")
    status = [status_fields(s.rstrip("\r\n"), uart) for s in others if s.startswith("$GPSTS")]
    if not status or status[-1]["uart_dropped"] != 0 or status[-1]["spi_faults"] != 0:
        fail(f"the status reports drops or SPI faults: {status[-1:]}")
    print(f"PASS: {len(got)} {a.form} frames from the image ({len(sets) - len(edge_sets())} "
          f"recorded sets + {len(edge_sets())} edge sets) equal the host encoder's bytes "
          f"({len(expected)} bytes); {len(status)} status sentences, no drop; QEMU {wall:.1f} s")


CHECKED_RE = re.compile(r"^\$GPADC,((?:0x[0-9A-F]{4},){9})(0x[0-9A-F]{4}),N\*[0-9A-F]{2}\r\n$")


def erase(a):
    os.makedirs(a.work, exist_ok=True)
    recorded = recorded_sets(a.board_sim, a.work)
    sets = recorded + recorded[:700]  # 2.2 s of sets: statuses at 1 s and 2 s
    with open(os.path.join(a.work, CODES_FILE), "wb") as f:
        for s in sets:
            f.write(struct.pack("<9H", *s))
    uart, semihost, wall = run_qemu(a, 40, icount=True)
    sentences = ["$" + s for s in uart.split("$")[1:]]
    frames_ = []
    for s in sentences:
        if s.startswith("$GPADC"):
            m = CHECKED_RE.match(s)
            if not m or not checksum_ok(s.rstrip("\r\n")):
                fail(f"bad frame {s!r}")
            frames_.append(([int(v, 16) for v in m.group(1).rstrip(",").split(",")],
                            int(m.group(2), 16)))
    if [c for c, _ in frames_] != sets:
        fail(f"{len(frames_)} frames; not every set arrived in order ({len(sets)} sets)")
    steps = [(i, b[1] - a_[1]) for i, (a_, b) in enumerate(zip(frames_, frames_[1:]), 1)
             if b[1] - a_[1] != 1]
    if len(steps) != 1:
        fail(f"counter steps other than 1: {steps[:10]} (want exactly one jump)")
    at, step = steps[0]
    skipped = step - 1
    if not 395 <= skipped <= 405:
        fail(f"the counter jumps by {step} at frame {at}: {skipped} ticks skipped for a 400 ms "
             f"stall at 1 kHz (the time base did not come through the erase)")
    status = [status_fields(s.rstrip("\r\n"), uart) for s in sentences if s.startswith("$GPSTS")]
    if len(status) < 2 or status[0]["sample_gap"] != 1 or status[-1]["sample_gap"] != 0:
        fail(f"sample_gap in the statuses {[s['sample_gap'] for s in status]}: want 1 first "
             f"(the erase was before 1 s), then 0")
    print(f"PASS: the erase skipped {skipped} ticks (counter {frames_[at - 1][1]} -> "
          f"{frames_[at][1]}), all {len(sets)} sets arrived in order, sample_gap "
          f"{[s['sample_gap'] for s in status]} in the statuses at uptime "
          f"{[s['uptime'] for s in status]} s; QEMU {wall:.1f} s")


def digest(a):
    os.makedirs(a.work, exist_ok=True)
    expected = subprocess.run([a.vectors, "records", RECORDS_FILE], cwd=a.work,
                              capture_output=True, check=True, text=True).stdout.splitlines()
    uart, semihost, wall = run_qemu(a, 90, icount=False)
    got = [l for l in semihost.splitlines() if l.startswith("cal-digest")]
    if got != expected:
        fail("the image's digests differ from the host's:\n  image " + "\n        ".join(got) +
             "\n  host  " + "\n        ".join(expected), uart[-1000:])
    print(f"PASS: {len(got)} calibrations x 65536 codes: the Cortex-M4 digests equal the host's "
          f"({', '.join(l.split()[-1] for l in got)}); QEMU {wall:.1f} s")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=("frames", "erase", "digest"))
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--vectors", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--form", choices=("checked", "paper"), default="checked")
    ap.add_argument("--board-sim", default="")
    a = ap.parse_args()
    if not os.path.isfile(a.image):
        fail(f"firmware image not found: {a.image} (build the fw-release preset first)")
    {"frames": frames, "erase": erase, "digest": digest}[a.mode](a)


if __name__ == "__main__":
    main()

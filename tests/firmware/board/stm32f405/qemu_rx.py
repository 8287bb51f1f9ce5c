#!/usr/bin/env python3
"""The receive line of the real image in QEMU: bytes written to QEMU's `-serial stdio` reach
USART2 (QEMU 7.2 models its receiver, RXNE interrupt included), the board's interrupt puts them
into its receive ring, and the app takes them: the status sentence counts them (uart_rx_bytes)
and any it lost (uart_rx_overruns). Every byte must be accounted for.

  qemu_rx.py --qemu qemu-system-arm --image ahrs-fw.elf [--seconds 4]

Sends three command-sized lines 0.3 s apart, then a burst of 600 bytes, after the banner.
Exit 0 on success; 1 with the reason and the captured output.
"""
import argparse
import os
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from qemu_boot import checksum_ok, fail, status_fields  # noqa: E402

LINES = [b"$PAHRS,STATUS*00\r\n", b"$PAHRS,RATE,100*00\r\n", b"$PAHRS,CAL,READ*00\r\n"]
BURST = bytes(range(32, 127)) * 6 + b"\r\n" * 15  # 600 bytes


def feed(stdin, banner_seen):
    banner_seen.wait(10)
    for line in LINES:
        stdin.write(line)
        stdin.flush()
        time.sleep(0.3)
    stdin.write(BURST)
    stdin.flush()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--seconds", type=float, default=4.0)
    a = ap.parse_args()
    if not os.path.isfile(a.image):
        fail(f"firmware image not found: {a.image} (build the fw-release preset first)")
    cmd = ["timeout", "-s", "KILL", str(a.seconds), a.qemu, "-M", "netduinoplus2", "-kernel",
           a.image, "-nographic", "-serial", "null", "-serial", "stdio", "-monitor", "none"]
    print("running:", " ".join(cmd))
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    banner_seen = threading.Event()
    feeder = threading.Thread(target=feed, args=(p.stdin, banner_seen), daemon=True)
    feeder.start()
    out = b""
    while True:
        chunk = p.stdout.read1(4096)
        if not chunk:
            break
        out += chunk
        if b"start=ok" in out:
            banner_seen.set()
    p.wait()
    text = out.decode("ascii", errors="replace")
    if p.returncode not in (137, -9):
        fail(f"QEMU ended by itself (rc {p.returncode}): {p.stderr.read().decode()}", text)
    sent = sum(len(x) for x in LINES) + len(BURST)
    rows = [status_fields(l, text) for l in text.split("\r\n")[:-1]
            if l.startswith("$GPSTS,") and checksum_ok(l)]
    if not rows:
        fail("no status sentences", text)
    last = rows[-1]
    if last["rx_bytes"] + last["rx_overruns"] != sent:
        fail(f"sent {sent} bytes; the board counts {last['rx_bytes']} received and "
             f"{last['rx_overruns']} lost", text)
    if last["rx_bytes"] < sum(len(x) for x in LINES):
        fail(f"only {last['rx_bytes']} bytes received: the command lines did not all arrive",
             text)
    if any(b["rx_bytes"] < a_["rx_bytes"] for a_, b in zip(rows, rows[1:])):
        fail("the received-byte count went down", text)
    print(f"PASS: {sent} bytes sent through -serial stdio; the board received "
          f"{last['rx_bytes']} and counted {last['rx_overruns']} lost "
          f"({time.monotonic() - t0:.1f} s)")


if __name__ == "__main__":
    main()

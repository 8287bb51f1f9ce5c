#!/usr/bin/env python3
"""The command channel of the real image in QEMU: command sentences written to QEMU's
`-serial stdio` reach USART2's receiver, the app runs them and its replies come back between the
status sentences (docs/protocol.md).

  qemu_command.py --qemu qemu-system-arm --image ahrs-fw.elf [--seconds 5]

After the banner: INFO, STATUS, RATE,200, a STATUS with the same seq (a replay), a line with a
bad checksum, and STATUS again. Checks each reply (checksum, seq, verb, fields), that the rate
change shows in the next status sentences, and the command counters of the last STATUS.
Exit 0 on success; 1 with the reason and the captured output.
"""
import argparse
import os
import re
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from qemu_boot import checksum_ok, fail, status_fields  # noqa: E402


def nmea(body):
    x = 0
    for c in body.encode():
        x ^= c
    return f"${body}*{x:02X}\r\n".encode()


COMMANDS = [nmea("GPCMD,1,INFO"), nmea("GPCMD,2,STATUS"), nmea("GPCMD,3,RATE,200"),
            nmea("GPCMD,3,STATUS"), b"$GPCMD,4,STATUS*00\r\n", nmea("GPCMD,5,STATUS")]


def feed(stdin, banner_seen):
    banner_seen.wait(10)
    for line in COMMANDS:
        stdin.write(line)
        stdin.flush()
        time.sleep(0.4)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--seconds", type=float, default=5.0)
    a = ap.parse_args()
    if not os.path.isfile(a.image):
        fail(f"firmware image not found: {a.image} (build the fw-release preset first)")
    cmd = ["timeout", "-s", "KILL", str(a.seconds), a.qemu, "-M", "netduinoplus2", "-kernel",
           a.image, "-nographic", "-serial", "null", "-serial", "stdio", "-monitor", "none"]
    print("running:", " ".join(cmd))
    p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    banner_seen = threading.Event()
    threading.Thread(target=feed, args=(p.stdin, banner_seen), daemon=True).start()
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
    lines = text.split("\r\n")
    replies = [l for l in lines if l.startswith("$GPRSP,")]
    for r in replies:
        if not checksum_ok(r):
            fail(f"reply with a bad checksum: {r}", text)
    # The UID: QEMU's netduinoplus2 maps nothing at 0x1FFF7A10, so the board's probe of it takes a
    # bus fault, skips the load and reports zeros (a plain read locks QEMU up; garbage would mean
    # the skipped load's register was reported).
    want = [r"\$GPRSP,1,INFO,OK,0\.3,(?!00000000)[0-9A-F]{8},0{24},[0-3]\*",
            r"\$GPRSP,2,STATUS,OK,100,CHECKED,ON,ON,[0-3],1,0,0,0,0,0\*",
            r"\$GPRSP,3,RATE,OK,200\*",
            r"\$GPRSP,3,STATUS,ERR,replay\*",
            r"\$GPRSP,-,\?,ERR,syntax\*",
            r"\$GPRSP,5,STATUS,OK,200,CHECKED,ON,ON,[0-3],3,1,0,0,1,0\*"]
    if len(replies) != len(want):
        fail(f"{len(replies)} replies for {len(want)} commands: {replies}", text)
    for w, r in zip(want, replies):
        if not re.match(w, r):
            fail(f"reply {r!r} does not match {w!r}", text)
    rates = [status_fields(l, text)["rate"] for l in lines
             if l.startswith("$GPSTS,") and checksum_ok(l)]
    if not rates or rates[-1] != 200 or rates[0] != 100:
        fail(f"the status sentences' rates {rates} do not show the change to 200 Hz", text)
    print(f"PASS: {len(replies)} replies as expected; status rates {rates}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""A corrupting serial relay: one pty in, a second pty pair out, seeded faults in known frames.

    serial_corrupt_relay.py --in /dev/pts/N --log FAULTS.jsonl [--seed S] [--fraction F]
                            [--start-counter C] [--linger-s S]

Reads the byte stream of ahrs-board-sim from its pty (--in), creates a new pty pair and prints
"pty: /dev/pts/M" on stderr (the slave, for `ahrs run --serial`), and forwards every sentence to
the new pair's master. From the checked frame with counter >= --start-counter on, each `$GPADC`
frame is, with probability --fraction (seeded, so the set is known and repeatable), damaged in one
of these ways, chosen so that the result is a well-formed damage the decoder must reject as a bad
checksum (no '$', '*', ',', 'N', CR or LF is created or destroyed):

  bitflip   one bit flipped in one hex digit of one value (the counter included)
  insert    1..8 garbage bytes inserted inside a value, their XOR non-zero
  delete    1..3 hex digits deleted from one value, their XOR non-zero
  drop      the whole frame dropped (a lost sample, nothing to reject)
  swap      (only on request, --kinds) two adjacent different digits of a value swapped: the
            NMEA XOR checksum cannot detect it, so the host must accept a wrong frame; used to
            show that the test's checks do fail when a wrong frame gets through

Independently, with probability --fraction / 2, 1..16 garbage bytes (no '$', CR, LF) are inserted
between two sentences (counted by the host as garbage bytes, no sample lost).

Every fault is written to --log as one JSON line as it happens ({"counter": c, "kind": k, ...});
a final {"summary": {...}} line follows at the end of the input. After the end of the input
(the board exited) the relay keeps the output pty open for --linger-s seconds, so that the host
reads everything, then exits; SIGTERM/SIGINT end it at once. With --wait-go it discards its
input until SIGUSR1 (whole lines only), so that the host sees no partial first line and the
output pty's buffer never fills while nobody reads it.
"""

import argparse
import json
import os
import random
import select
import signal
import sys
import time
import tty

SAFE_GARBAGE = bytes(b for b in range(0x20, 0x7F) if chr(b) not in "$*,N\r\n")
HEX = b"0123456789ABCDEFabcdef"
FORBIDDEN = set(b"$*,N\r\n")


def value_digit_spans(frame):
    """[(start, end)] of the hex digits of each value of a $GPADC frame (bytes after '0x')."""
    spans = []
    star = frame.index(b"*")
    body = frame[:star]
    pos = 0
    while True:
        i = body.find(b",0x", pos)
        if i < 0:
            break
        s = i + 3
        e = s
        while e < len(body) and body[e] in HEX:
            e += 1
        spans.append((s, e))
        pos = e
    return spans


def xor(bs):
    x = 0
    for b in bs:
        x ^= b
    return x


def corrupt(frame, rng, kinds):
    """Returns (new_bytes or None for dropped, kind, detail dict)."""
    kind = rng.choice(kinds)
    spans = value_digit_spans(frame)
    s, e = rng.choice(spans)
    if kind == "bitflip":
        while True:
            i = rng.randrange(s, e)
            bit = rng.randrange(8)
            nb = frame[i] ^ (1 << bit)
            if nb not in FORBIDDEN and nb != 0:
                break
        out = bytearray(frame)
        out[i] = nb
        return bytes(out), kind, {"offset": i, "bit": bit}
    if kind == "insert":
        while True:
            g = bytes(rng.choice(SAFE_GARBAGE) for _ in range(rng.randint(1, 8)))
            if xor(g) != 0:
                break
        i = rng.randrange(s, e + 1)
        return frame[:i] + g + frame[i:], kind, {"offset": i, "bytes": g.decode()}
    if kind == "delete":
        while True:
            n = rng.randint(1, min(3, e - s))
            i = rng.randrange(s, e - n + 1)
            if xor(frame[i:i + n]) != 0:
                break
        return frame[:i] + frame[i + n:], kind, {"offset": i, "deleted": n}
    if kind == "swap":  # NOT in the default set: the XOR checksum cannot see a transposition
        for _ in range(100):
            i = rng.randrange(s, e - 1)
            if frame[i] != frame[i + 1]:
                out = bytearray(frame)
                out[i], out[i + 1] = frame[i + 1], frame[i]
                return bytes(out), kind, {"offset": i}
        return frame, kind, {"offset": None}
    return None, "drop", {}


def write_all(fd, data, deadline_s=5.0):
    end = time.monotonic() + deadline_s
    while data:
        if time.monotonic() > end:
            raise TimeoutError("output pty not drained")
        try:
            n = os.write(fd, data)
            data = data[n:]
        except BlockingIOError:
            select.select([], [fd], [], 0.1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--in", dest="inp", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fraction", type=float, default=0.05)
    ap.add_argument("--start-counter", type=int, default=500)
    ap.add_argument("--kinds", default="bitflip,insert,delete,drop")
    ap.add_argument("--linger-s", type=float, default=30.0)
    ap.add_argument("--wait-go", action="store_true",
                    help="discard the input until SIGUSR1 (sent once the host has opened the "
                    "output pty), then forward from 0.5 s later on")
    a = ap.parse_args()
    kinds = a.kinds.split(",")

    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    go_at = [None if a.wait_go else 0.0]
    signal.signal(signal.SIGUSR1, lambda *_: go_at.__setitem__(0, time.monotonic() + 0.5))

    fin = os.open(a.inp, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    tty.setraw(fin)
    master, slave = os.openpty()
    tty.setraw(slave)  # no echo, no CR/LF translation before the host sets its own raw mode
    os.set_blocking(master, False)
    print(f"pty: {os.ttyname(slave)}", file=sys.stderr, flush=True)

    rng = random.Random(a.seed)
    log = open(a.log, "w")
    counts = {k: 0 for k in ["bitflip", "insert", "delete", "drop", "swap"]}
    counts.update(frames=0, garbage_between_bytes=0, garbage_between_runs=0, forwarded_bytes=0)
    buf = b""
    eof = False
    while not stop and not eof:
        r, _, _ = select.select([fin, master], [], [], 0.5)
        if master in r:
            try:
                os.read(master, 4096)  # nothing is expected from the host; keep it drained
            except (BlockingIOError, OSError):
                pass
        if fin not in r:
            continue
        try:
            chunk = os.read(fin, 4096)
        except BlockingIOError:
            continue
        except OSError:  # EIO: the board closed its master
            chunk = b""
        if not chunk:
            eof = True
            chunk = b""
        buf += chunk
        if go_at[0] is None or time.monotonic() < go_at[0]:
            nl = buf.rfind(b"\n")  # not forwarding yet: keep only a partial last line
            buf = buf[nl + 1:]
            continue
        out = bytearray()
        while True:
            nl = buf.find(b"\n")
            if nl < 0:
                break
            line, buf = buf[:nl + 1], buf[nl + 1:]
            dollar = line.find(b"$")
            if dollar > 0:  # bytes before the sentence go through unchanged
                out += line[:dollar]
                line = line[dollar:]
            if line.startswith(b"$GPADC,") and b"*" in line:
                fields = line[:line.index(b"*")].split(b",")
                if len(fields) == 12:  # $GPADC + 9 codes + counter + N: checked form
                    counts["frames"] += 1
                    counter = int(fields[10], 16)
                    counts.setdefault("first_counter", counter)
                    counts["last_counter"] = counter
                    if counter >= a.start_counter and rng.random() < a.fraction / 2:
                        g = bytes(rng.choice(SAFE_GARBAGE) for _ in range(rng.randint(1, 16)))
                        out += g
                        counts["garbage_between_bytes"] += len(g)
                        counts["garbage_between_runs"] += 1
                        log.write(json.dumps({"before_counter": counter, "kind": "garbage",
                                              "bytes": len(g)}) + "\n")
                    if counter >= a.start_counter and rng.random() < a.fraction:
                        new, kind, detail = corrupt(line, rng, kinds)
                        counts[kind] += 1
                        log.write(json.dumps({"counter": counter, "kind": kind, **detail}) + "\n")
                        log.flush()
                        if new is None:
                            continue
                        line = new
            out += line
        if eof and buf:
            out += buf
            buf = b""
        if out:
            counts["forwarded_bytes"] += len(out)
            write_all(master, bytes(out))
    log.write(json.dumps({"summary": counts}) + "\n")
    log.close()
    print(f"relay: end of input, {counts}", file=sys.stderr, flush=True)
    end = time.monotonic() + a.linger_s
    while not stop and time.monotonic() < end:
        r, _, _ = select.select([master], [], [], 0.2)
        if r:
            try:
                os.read(master, 4096)
            except OSError:
                pass
    os.close(master)
    os.close(slave)


if __name__ == "__main__":
    main()

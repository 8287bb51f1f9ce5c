#!/usr/bin/python3
"""Decodes frames from our CAN encoder with canmatrix (independent DBC reader) and compares.

usage: dbc_check.py VECTORS_PROGRAM DBC_FILE

VECTORS_PROGRAM prints one JSON object per line: {"log": "<candump -l line>", "expect": {...}}.
Fails when a frame's ID is not in the DBC, its DLC differs from the DBC's, the DBC's signal set
for the frame differs from the expected names, or any decoded raw value differs.
"""
import json
import re
import subprocess
import sys

import canmatrix
import canmatrix.formats

LOG_RE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3})#([0-9A-F]{0,16})$")


def main():
    program, dbc_path = sys.argv[1], sys.argv[2]
    db = canmatrix.formats.loadp_flat(dbc_path)
    out = subprocess.run([program], check=True, capture_output=True, text=True).stdout
    frames = 0
    signals = 0
    errors = []
    seen_ids = set()
    for line in out.splitlines():
        vec = json.loads(line)
        m = LOG_RE.match(vec["log"])
        if not m:
            errors.append(f"not a candump log line: {vec['log']!r}")
            continue
        can_id = int(m.group(3), 16)
        data = bytes.fromhex(m.group(4))
        frame = db.frame_by_id(canmatrix.ArbitrationId(can_id))
        if frame is None:
            errors.append(f"id 0x{can_id:03X} not in the DBC")
            continue
        seen_ids.add(can_id)
        if frame.size != len(data):
            errors.append(f"{frame.name}: DBC size {frame.size}, frame has {len(data)} bytes")
            continue
        expect = vec["expect"]
        names = {s.name for s in frame.signals}
        if names != set(expect):
            errors.append(f"{frame.name}: DBC signals {sorted(names)} != ours {sorted(expect)}")
            continue
        decoded = frame.decode(data)
        for name, value in expect.items():
            got = int(decoded[name].raw_value)
            if got != value:
                errors.append(f"{vec['log']}: {name} = {got} (DBC) != {value} (ours)")
            signals += 1
        frames += 1
    all_ids = {f.arbitration_id.id for f in db.frames}
    if seen_ids != all_ids:
        errors.append(f"DBC ids {sorted(all_ids)} not all exercised: {sorted(seen_ids)}")
    for e in errors[:50]:
        print("MISMATCH", e)
    print(f"{frames} frames, {signals} signals checked against {dbc_path}, {len(errors)} errors")
    return 1 if errors or frames == 0 else 0


if __name__ == "__main__":
    sys.exit(main())

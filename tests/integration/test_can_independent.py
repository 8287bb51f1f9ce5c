#!/usr/bin/python3
"""Independent CAN clients (label `can`): Debian's python3-can reads the simulated board's frames
from vcan0, and our DBC file (common/dbc/ahrs.dbc) decodes them with python3-canmatrix, a DBC
library that shares no code with the project. The decoded sample sets and status fields must
equal what our decoder (common/: CanReassembler, unpack_status, via can_decode_log) makes of the
same frames, and every sample set the board sent must be there.

    test_can_independent.py --board BOARD_SIM --decoder CAN_DECODE_LOG [--duration S]
"""

import argparse
import json
import logging
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402

logging.disable(logging.WARNING)  # canmatrix warns about optional format plug-ins
import can  # noqa: E402
import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402

DBC = os.path.join(e2e.SOURCE_DIR, "common", "dbc", "ahrs.dbc")
BASE = 0x100
CHANNELS = [("AHRS_ACCEL", "Accel"), ("AHRS_GYRO", "Gyro"), ("AHRS_MAG", "Mag")]
STATUS_SIGNALS = {
    "UptimeS": "uptime_s", "Samples": "samples", "UartFramesDropped": "uart_frames_dropped",
    "SpiFaults": "spi_faults", "FirmwareMinor": "firmware_minor",
    "FirmwareMajor": "firmware_major", "WatchdogResets": "watchdog_resets",
    "SampleRateHz": "sample_rate_hz", "CalibrationState": "calibration_state",
    "ClockFallback": "clock_fallback", "SampleGap": "sample_gap", "CanState": "can_state",
    "CanSetsDropped": "can_sets_dropped", "CanTxAborted": "can_tx_aborted",
    "CanBusOff": "can_bus_off", "CanRxOverruns": "can_rx_overruns",
    "UartRxBytes": "uart_rx_bytes", "UartRxOverruns": "uart_rx_overruns"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--duration", type=float, default=5.0)
    a = ap.parse_args()
    e2e.require_vcan()
    w = e2e.workdir("can-independent")

    db = canmatrix.formats.loadp_flat(DBC)
    names = {f.arbitration_id.id: f.name for f in db.frames}
    e2e.check(sorted(names) == list(range(BASE, BASE + 10)),
              f"the DBC describes IDs {sorted(hex(i) for i in names)}, expected 0x100..0x109")

    bus = can.Bus(interface="socketcan", channel=e2e.CAN_IFACE, receive_own_messages=False,
                  can_filters=[{"can_id": BASE, "can_mask": 0x7F0, "extended": False}])
    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--can", e2e.CAN_IFACE,
                               "--duration", a.duration], w)
    frames = []
    deadline = time.monotonic() + a.duration + 60
    while time.monotonic() < deadline:
        msg = bus.recv(timeout=0.5)
        if msg is not None:
            frames.append(msg)
        elif not board.alive():
            break
    bus.shutdown()
    rc = board.wait(10)
    e2e.check(rc == 0, f"the board exited with {rc}: {board.stderr_text()}")
    m = re.search(r"samples (\d+)", board.stderr_text())
    e2e.check(m is not None, f"no sample count in the board's report: {board.stderr_text()}")
    board_samples = int(m.group(1))

    # The independent decoding: canmatrix with the DBC.
    sets = {}
    status = {}
    log_path = os.path.join(w, "capture.log")
    with open(log_path, "w") as log:
        for msg in frames:
            e2e.check(not msg.is_extended_id and not msg.is_remote_frame and msg.dlc == 8,
                      f"unexpected frame from the board: {msg}")
            log.write(f"({msg.timestamp:.6f}) {e2e.CAN_IFACE} {msg.arbitration_id:03X}#"
                      f"{bytes(msg.data).hex().upper()}\n")
            frame = db.frame_by_id(canmatrix.ArbitrationId(msg.arbitration_id))
            e2e.check(frame is not None, f"ID 0x{msg.arbitration_id:03X} is not in the DBC")
            sig = {k: int(v.raw_value) for k, v in frame.decode(bytes(msg.data)).items()}
            for i, (fname, prefix) in enumerate(CHANNELS):
                if frame.name == fname:
                    codes = sets.setdefault(sig[prefix + "Counter"], [None] * 9)
                    for j, axis in enumerate("XYZ"):
                        codes[3 * i + j] = sig[prefix + axis]
            for k, v in sig.items():
                if k in STATUS_SIGNALS:
                    status[STATUS_SIGNALS[k]] = v
    e2e.log(f"python-can received {len(frames)} frames; canmatrix decoded {len(sets)} sample "
            f"sets; the board reports {board_samples} samples")
    complete = {c: v for c, v in sets.items() if None not in v}
    e2e.check(len(complete) == board_samples,
              f"{len(complete)} complete sets decoded, the board sent {board_samples}")

    # Our decoder over the same frames.
    r = subprocess.run([a.decoder, log_path], capture_output=True, text=True, timeout=60)
    e2e.check(r.returncode == 0, f"can_decode_log failed: {r.stderr}")
    ours = {}
    our_status = {}
    counters = None
    for line in r.stdout.splitlines():
        obj = json.loads(line)
        if "set" in obj:
            ours[obj["set"]] = obj["codes"]
        elif "status" in obj:
            our_status = {k: v for k, v in obj.items() if k != "status"}
        elif "counters" in obj:
            counters = obj["counters"]
    e2e.check(ours == complete,
              f"decoders differ: ours {len(ours)} sets, canmatrix {len(complete)}; first "
              f"difference at counter "
              f"{next((c for c in sorted(complete) if ours.get(c) != complete[c]), None)}")
    e2e.check(counters["sets_incomplete"] == 0 and counters["sets_conflicting"] == 0,
              f"our reassembler dropped sets: {counters}")
    e2e.check(status != {}, "no status frames from the board")
    e2e.check(our_status == status,
              f"status fields differ: ours {our_status}, canmatrix {status}")
    e2e.check(status["sample_rate_hz"] == 100, f"status says {status['sample_rate_hz']} Hz")
    e2e.log(f"both decoders agree on {len(ours)} sample sets and the status {status}")
    e2e.log("PASS")


if __name__ == "__main__":
    main()

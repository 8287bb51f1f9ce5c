#!/usr/bin/python3
"""End to end with a corrupted serial stream: board -> pty -> corrupting relay -> pty -> host.

    test_serial_corrupted.py --board BOARD_SIM --ahrs AHRS [--duration S] [--seed N]

ahrs-board-sim (cart scenario, checked frames, --truth) writes to its pty; serial_corrupt_relay.py
reads it and forwards into a second pty pair whose slave `ahrs run --serial` opens, damaging a
seeded, known 5 % of the frames (one flipped bit, inserted garbage, deleted digits, or the whole
frame dropped) and inserting garbage between frames, and logging exactly which counters it hit.

Asserted:
  (a) no damaged or dropped counter appears in the host's output; the output's counters are
      exactly the board's counters minus those, and each row's `lost` equals the counters
      missing before it;
  (b) the host's final summary: checksum rejections == frames damaged in the body (every damage
      is built to break the XOR checksum only), no other rejection cause, garbage bytes == the
      garbage inserted between frames, lost == damaged + dropped frames;
  (c) the attitude matches the truth within e2e_serial_checked's tolerances (with the gyro bias
      left to the filter, as there), and the host's record of the run replayed with
      `--filter gyro` does not.
"""

import argparse
import csv
import json
import os
import re
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402
from test_serial_e2e import (BIAS_TOLERANCE_DPS, RATE_HZ, STILL_S, TOLERANCE_MAX_DEG,  # noqa: E402
                             TOLERANCE_RMSE_DEG)

RELAY = os.path.join(e2e.HERE, "serial_corrupt_relay.py")
FRACTION = 0.05
START_COUNTER = 800  # faults from 8 s on: the host is past its start-up (still period) by then


def parse_summary(text):
    """The last status line of the host's stderr (its final summary) as a dict of counters."""
    lines = [l for l in text.splitlines() if l.startswith("ahrs: ") and "| rejected" in l]
    e2e.check(lines, f"no status/summary line on the host's stderr:\n{text}")
    line = lines[-1]
    m = re.search(r"\| rejected (\d+)(?: \(([^)]*)\))? \| garbage bytes (\d+) \| lost (\d+)",
                  line)
    e2e.check(m, f"cannot parse the host's summary: {line}")
    causes = {}
    if m.group(2):
        for part in m.group(2).split(", "):
            name, n = part.rsplit(" ", 1)
            causes[name] = int(n)
    return {"line": line, "rejected": int(m.group(1)), "causes": causes,
            "garbage": int(m.group(3)), "lost": int(m.group(4))}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--seed", type=int, default=20261213)
    ap.add_argument("--kinds", default="bitflip,insert,delete,drop",
                    help="the relay's fault kinds (add 'swap' to see the checks fail)")
    ap.add_argument("--filter", default="mekf", help="the live host's filter (gyro: see the "
                    "test fail)")
    a = ap.parse_args()

    w = e2e.workdir("serial-corrupted")
    cal = os.path.join(w, "cal.toml")
    truth = os.path.join(w, "truth.csv")
    est = os.path.join(w, "est.csv")
    faults = os.path.join(w, "faults.jsonl")
    rec = os.path.join(w, "rec.log")
    e2e.write_biased_calibration(a.board, cal)

    board = e2e.Proc("board", [a.board, "--scenario", "cart", "--form", "checked", "--out",
                               "pty", "--rate", RATE_HZ, "--duration", a.duration, "--truth",
                               truth], w)
    board_pty = e2e.wait_pty(board)
    relay = e2e.Proc("relay", [sys.executable, RELAY, "--in", board_pty, "--log", faults,
                               "--seed", a.seed, "--fraction", FRACTION, "--start-counter",
                               START_COUNTER, "--linger-s", 60, "--wait-go", "--kinds", a.kinds], w)
    host_pty = e2e.wait_pty(relay)
    host = e2e.Proc("host", [a.ahrs, "run", "--serial", host_pty, "--baud", "115200",
                             "--calibration", cal, "--filter", a.filter, "--record", rec,
                             "--out", est, "--format", "csv"], w)

    def host_has_pty():
        try:
            fds = os.listdir(f"/proc/{host.p.pid}/fd")
        except FileNotFoundError:
            return False
        for fd in fds:
            try:
                if os.readlink(f"/proc/{host.p.pid}/fd/{fd}") == host_pty:
                    return True
            except OSError:
                pass
        e2e.check(host.alive(), f"ahrs run ended early (rc {host.p.returncode}): "
                  f"{host.stderr_text()}")
        return False
    e2e.wait_for(host_has_pty, 20, f"ahrs run to open {host_pty}")
    relay.send(signal.SIGUSR1)  # the relay forwards from now on (0.5 s later: after the flush)
    rc = board.wait(a.duration + 60)
    e2e.check(rc is not None, f"the board did not end within {a.duration + 60} s")
    e2e.check(rc == 0, f"the board exited with {rc}: {board.stderr_text()}")
    e2e.wait_for(lambda: "relay: end of input" in relay.stderr_text() or not relay.alive(),
                 15, "the relay to see the end of the board's stream")
    e2e.check(relay.alive(), f"the relay ended early: {relay.stderr_text()}")
    last = -1
    for _ in range(50):  # the host has read everything once its output stops growing
        n = e2e.csv_rows(est)
        if n == last:
            break
        last = n
        e2e.time.sleep(0.2)
    host_rc = host.stop(signal.SIGINT)
    relay.stop(signal.SIGTERM)
    herr = host.stderr_text()
    e2e.log("host stderr tail:\n" + "\n".join(herr.splitlines()[-3:]))
    e2e.check(host_rc == 0, f"ahrs run exited with {host_rc} after SIGINT")

    # The relay's record of what it did.
    hit = {}
    summary = None
    with open(faults) as f:
        for line in f:
            j = json.loads(line)
            if "summary" in j:
                summary = j["summary"]
            elif "counter" in j:
                hit[j["counter"]] = j["kind"]
    e2e.check(summary is not None, "the relay wrote no summary")
    damaged = [c for c, k in hit.items() if k != "drop"]
    dropped = [c for c, k in hit.items() if k == "drop"]
    e2e.log(f"relay: {summary['frames']} frames, damaged {len(damaged)} (bitflip "
            f"{summary['bitflip']}, insert {summary['insert']}, delete {summary['delete']}), "
            f"dropped {len(dropped)}, garbage between frames {summary['garbage_between_bytes']} "
            f"bytes in {summary['garbage_between_runs']} runs")
    e2e.check(len(hit) >= 0.02 * summary["frames"] and summary["garbage_between_runs"] >= 5 and
              all(summary[k] >= 5 for k in a.kinds.split(",")),
              f"too few faults for a meaningful test: {summary}")

    # (a) The host's output rows: never a damaged or dropped counter; exactly the others.
    with open(est, newline="") as f:
        rows = [(int(r["counter"]), int(r["lost"])) for r in csv.DictReader(f)]
    with open(truth, newline="") as f:
        sent = [int(r["counter"]) for r in csv.DictReader(f)]
    e2e.check(rows, "the host wrote no attitude rows")
    first, lastc = rows[0][0], rows[-1][0]
    e2e.check(first < START_COUNTER, f"the host's first row is counter {first}: it started after "
              f"the faults began at {START_COUNTER}, the counts below would not add up")
    bad_rows = [c for c, _ in rows if c in hit]
    e2e.check(not bad_rows, f"{len(bad_rows)} output rows carry counters of damaged/dropped "
              f"frames (accepted as valid): {bad_rows[:10]}")
    expected = [c for c in sent if first <= c <= lastc and c not in hit]
    got = [c for c, _ in rows]
    e2e.check(got == expected, f"output counters differ from the board's minus the faulted ones: "
              f"{len(got)} rows, {len(expected)} expected; first difference at "
              f"{next((i for i, (x, y) in enumerate(zip(got, expected)) if x != y), None)}")
    for (pc, _), (c, lost) in zip(rows, rows[1:]):
        e2e.check(lost == c - pc - 1, f"row {c}: lost {lost}, but {c - pc - 1} counters are "
                  f"missing since {pc}")
    # The board's last frame or so may still sit in its UART model at its exit (not on the wire):
    # the host must have output the last frame the relay forwarded.
    last_fwd = max(c for c in range(summary["first_counter"], summary["last_counter"] + 1)
                   if c not in hit)
    e2e.check(lastc == last_fwd, f"the host's last row is {lastc}, the relay forwarded up to "
              f"{last_fwd} (board: {sent[-1]})")

    # (b) The host's counters account for every fault.
    s = parse_summary(herr)
    e2e.log(f"host summary: {s['line']}")
    in_range = [c for c in hit if first < c <= lastc]
    e2e.check(len(in_range) == len(hit), f"faults outside the host's output range: "
              f"{sorted(set(hit) - set(in_range))}")
    e2e.check(s["causes"].get("checksum", 0) == len(damaged),
              f"checksum rejections {s['causes'].get('checksum', 0)}, frames damaged in the "
              f"body {len(damaged)} (each damage breaks only the checksum)")
    others = {k: v for k, v in s["causes"].items() if k != "checksum"}
    e2e.check(not others, f"rejection causes other than checksum: {others}")
    e2e.check(s["rejected"] == len(damaged), f"rejected {s['rejected']} != {len(damaged)}")
    e2e.check(s["garbage"] == summary["garbage_between_bytes"],
              f"garbage bytes {s['garbage']} != {summary['garbage_between_bytes']} inserted "
              f"between frames")
    e2e.check(s["lost"] == len(hit), f"lost {s['lost']} != {len(hit)} damaged + dropped frames")

    # (c) The attitude, as e2e_serial_checked.
    min_samples = int((a.duration - STILL_S - 6) * RATE_HZ * 0.9)
    st = e2e.check_attitude(truth, est, TOLERANCE_RMSE_DEG, TOLERANCE_MAX_DEG,
                            min_samples=min_samples)
    e2e.check(st["match"] == "counter", "checked-form output should carry the counter")
    e2e.check_bias_estimate(est, a.duration, BIAS_TOLERANCE_DPS)
    e2e.check_gyro_only_fails(a.ahrs, rec, cal, truth, TOLERANCE_RMSE_DEG, TOLERANCE_MAX_DEG,
                              match="counter", min_samples=min_samples)
    e2e.log("PASS")


if __name__ == "__main__":
    main()

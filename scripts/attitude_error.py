#!/usr/bin/python3
"""Error of an estimated attitude against the truth of a simulated scenario.

Run with /usr/bin/python3 (Debian's python3-numpy). Used by scripts/demo and the end-to-end tests.

    /usr/bin/python3 scripts/attitude_error.py --truth TRUTH.csv --est EST.csv
        [--match counter|order] [--skip-s S] [--max-rmse-deg R,P,Y] [--max-abs-deg D]
        [--min-samples N] [--json]

TRUTH.csv: `ahrs-board-sim --truth` output, columns counter, t, qw, qx, qy, qz, roll_deg,
pitch_deg, yaw_deg (body-to-NED).
EST.csv: `ahrs run`/`ahrs replay` CSV output, columns at least counter, qw, qx, qy, qz, roll,
pitch, yaw (degrees), optionally form.

Matching the rows:
  counter  (default when EST has counters and is not paper form) the board's sample counter;
           both sides are compared modulo 65536, walking forward, so the 16-bit wire counter of
           the checked and CAN forms matches the truth's full counter.
  order    (paper form, which has no counter) consecutive rows; the offset between the first
           estimate and the truth is the one, within the first --search-s seconds of the truth,
           that minimises the attitude error; it is reported.
Errors: roll, pitch and yaw differences wrapped to (-180, 180]; the total attitude error is the
rotation angle of q_true^-1 q_est. The first --skip-s seconds of the estimate (filter start-up)
are left out.
Exit code: 0 within the limits given, 1 beyond them, 2 for bad input (no overlap, bad files).
"""

import argparse
import csv
import json
import math
import sys

import numpy as np

PROG = "attitude_error"


def die(msg):
    print(f"{PROG}: error: {msg}", file=sys.stderr)
    sys.exit(2)


def read_csv(path, required):
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            try:
                header = [h.strip() for h in next(reader)]
            except StopIteration:
                die(f"{path}: empty file")
            rows = [r for r in reader if r]
    except OSError as e:
        die(f"{path}: {e.strerror}")
    missing = [c for c in required if c not in header]
    if missing:
        die(f"{path}: missing column(s) {', '.join(missing)} (header: {','.join(header)})")
    cols = {}
    for i, name in enumerate(header):
        vals = []
        for line_no, r in enumerate(rows, start=2):
            if len(r) != len(header):
                die(f"{path}:{line_no}: {len(r)} fields, header has {len(header)}")
            vals.append(r[i].strip())
        cols[name] = vals
    return cols, len(rows)


def floats(values, path, name):
    try:
        return np.array([float(v) if v else math.nan for v in values], dtype=float)
    except ValueError:
        die(f"{path}: column {name} is not numeric")


def wrap_deg(a):
    """Wraps to (-180, 180]."""
    w = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def quat_angle_deg(qt, qe):
    """Rotation angle of qt^-1 qe for unit quaternions (rows w, x, y, z)."""
    dot = np.abs(np.sum(qt * qe, axis=1) /
                 (np.linalg.norm(qt, axis=1) * np.linalg.norm(qe, axis=1)))
    return np.degrees(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def match_by_counter(truth_counter, est_counter):
    """Indices (truth, est) of rows with the same counter modulo 65536, walking forward."""
    where = {}
    for i, c in enumerate(truth_counter):
        where.setdefault(int(c) % 65536, []).append(i)
    ti, ei = [], []
    last = -1
    for j, c in enumerate(est_counter):
        if math.isnan(c):
            continue
        cands = where.get(int(c) % 65536)
        if not cands:
            continue
        k = next((i for i in cands if i > last), None)
        if k is None:
            continue
        ti.append(k)
        ei.append(j)
        last = k
    return np.array(ti, dtype=int), np.array(ei, dtype=int)


def match_by_order(tq, eq, rate_hz, search_s, skip):
    """Best offset of consecutive rows (estimate row j <-> truth row j + k)."""
    n_e, n_t = len(eq), len(tq)
    max_k = min(n_t - 1, int(search_s * rate_hz))
    best = None
    for k in range(0, max_k + 1):
        n = min(n_e, n_t - k)
        if n <= skip + 10:
            break
        idx = np.arange(skip, n, max(1, (n - skip) // 400))
        err = np.mean(quat_angle_deg(tq[idx + k], eq[idx]))
        if best is None or err < best[0]:
            best = (err, k)
    if best is None:
        die("estimate and truth do not overlap")
    k = best[1]
    n = min(n_e, n_t - k)
    return np.arange(n) + k, np.arange(n), k


def main():
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("--truth", required=True)
    ap.add_argument("--est", required=True)
    ap.add_argument("--match", choices=["auto", "counter", "order"], default="auto")
    ap.add_argument("--skip-s", type=float, default=5.0,
                    help="seconds of the estimate left out at the start (default 5)")
    ap.add_argument("--search-s", type=float, default=30.0,
                    help="order matching: largest start offset tried, s (default 30)")
    ap.add_argument("--max-rmse-deg", default=None, help="R,P,Y limits for the RMSE")
    ap.add_argument("--max-abs-deg", type=float, default=None,
                    help="limit of the total attitude error of every matched sample")
    ap.add_argument("--min-samples", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    a = ap.parse_args()

    tcols, n_t = read_csv(a.truth, ["counter", "t", "qw", "qx", "qy", "qz", "roll_deg",
                                    "pitch_deg", "yaw_deg"])
    ecols, n_e = read_csv(a.est, ["qw", "qx", "qy", "qz", "roll", "pitch", "yaw"])
    if n_t < 2:
        die(f"{a.truth}: fewer than two rows")
    if n_e < 1:
        die(f"{a.est}: no rows")
    tt = floats(tcols["t"], a.truth, "t")
    rate_hz = (n_t - 1) / (tt[-1] - tt[0]) if tt[-1] > tt[0] else 100.0
    tq = np.stack([floats(tcols[c], a.truth, c) for c in ("qw", "qx", "qy", "qz")], axis=1)
    teul = np.stack([floats(tcols[c], a.truth, c) for c in ("roll_deg", "pitch_deg", "yaw_deg")],
                    axis=1)
    eq = np.stack([floats(ecols[c], a.est, c) for c in ("qw", "qx", "qy", "qz")], axis=1)
    eeul = np.stack([floats(ecols[c], a.est, c) for c in ("roll", "pitch", "yaw")], axis=1)

    forms = set(ecols.get("form", []))
    match = a.match
    if match == "auto":
        match = "counter" if "counter" in ecols and forms != {"paper"} else "order"
    skip = int(round(a.skip_s * rate_hz))
    offset = None
    if match == "counter":
        if "counter" not in ecols:
            die(f"{a.est}: no counter column for --match counter")
        ti, ei = match_by_counter(floats(tcols["counter"], a.truth, "counter"),
                                  floats(ecols["counter"], a.est, "counter"))
    else:
        ti, ei, offset = match_by_order(tq, eq, rate_hz, a.search_s, skip)
    keep = ei >= skip
    ti, ei = ti[keep], ei[keep]
    if len(ti) < max(1, a.min_samples):
        die(f"only {len(ti)} matched samples after the first {a.skip_s:g} s "
            f"(need {max(1, a.min_samples)})")
    # NaN estimates (filter not initialised) count as failures, not as gaps.
    d = wrap_deg(eeul[ei] - teul[ti])
    total = quat_angle_deg(tq[ti], eq[ei])
    nan_rows = int(np.sum(~np.isfinite(total)))
    rmse = np.sqrt(np.nanmean(d ** 2, axis=0))
    summary = {
        "matched": int(len(ti)),
        "estimate_rows": int(n_e),
        "truth_rows": int(n_t),
        "match": match,
        "offset_samples": offset,
        "skip_s": a.skip_s,
        "rmse_deg": {"roll": float(rmse[0]), "pitch": float(rmse[1]), "yaw": float(rmse[2])},
        "max_abs_deg": {"roll": float(np.nanmax(np.abs(d[:, 0]))),
                        "pitch": float(np.nanmax(np.abs(d[:, 1]))),
                        "yaw": float(np.nanmax(np.abs(d[:, 2])))},
        "total_rmse_deg": float(np.sqrt(np.nanmean(total ** 2))),
        "total_max_deg": float(np.nanmax(total)),
        "nan_rows": nan_rows,
    }
    failures = []
    if nan_rows:
        failures.append(f"{nan_rows} matched rows are not finite")
    if a.max_rmse_deg:
        try:
            lim = [float(x) for x in a.max_rmse_deg.split(",")]
        except ValueError:
            die("--max-rmse-deg wants R,P,Y")
        if len(lim) != 3:
            die("--max-rmse-deg wants R,P,Y")
        for name, val, l in zip(("roll", "pitch", "yaw"), rmse, lim):
            if not val <= l:
                failures.append(f"{name} RMSE {val:.3f} deg > {l:g} deg")
    if a.max_abs_deg is not None and not summary["total_max_deg"] <= a.max_abs_deg:
        failures.append(f"largest total error {summary['total_max_deg']:.3f} deg > "
                        f"{a.max_abs_deg:g} deg")
    summary["failures"] = failures

    if a.json:
        print(json.dumps(summary))
    else:
        r = summary["rmse_deg"]
        m = summary["max_abs_deg"]
        how = "by sample counter" if match == "counter" else \
            f"in order, offset {offset} samples"
        print(f"attitude error vs truth: {summary['matched']} samples matched {how}, "
              f"first {a.skip_s:g} s left out")
        print(f"  RMSE  roll {r['roll']:.3f}  pitch {r['pitch']:.3f}  yaw {r['yaw']:.3f} deg"
              f"   (total {summary['total_rmse_deg']:.3f} deg)")
        print(f"  max   roll {m['roll']:.3f}  pitch {m['pitch']:.3f}  yaw {m['yaw']:.3f} deg"
              f"   (total {summary['total_max_deg']:.3f} deg)")
        for f in failures:
            print(f"  FAIL: {f}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""The pictures in the docs, regenerated: the paper's Fig. 6 on the simulated board, and BROAD.

Run with /usr/bin/python3 (Debian's python3-numpy and python3-matplotlib), from the project root,
after `cmake --build --preset host-release`:

    /usr/bin/python3 scripts/figures.py fig6 [--out docs/img/fig6-cart.png]
    /usr/bin/python3 scripts/figures.py broad [--out-dir docs/img] [--broad ../shared/data/broad]

fig6   The paper's cart experiment (`ahrs-board-sim --scenario cart`, the real firmware on the
       simulated board, frames to a file), replayed by the host with gyro-only integration
       (Fig. 6(a)), the paper's EKF (`--filter paper`) and `mekf`, against the simulator's truth:
       roll, pitch and yaw against time in one figure, and a table of RMSE and largest error
       (scripts/attitude_error.py, matched by the board's counter).
broad  `ahrs eval` on the BROAD trials: a per-trial bar chart of the total RMSE of our filters,
       with the ten-trial means that VQF and Madgwick publish (../shared/data/broad/README.md has
       no per-trial figures for them); and error against time for two trials (fast rotation, a
       magnet attached 1 cm from the sensor) from `ahrs estimate --frame enu`.
Each figure carries its attribution. The tables are printed in Markdown for docs/evaluation.md.
"""

import argparse
import csv
import gzip
import json
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.join(ROOT, "build", "host-release")
AHRS = os.path.join(BUILD, "host", "app", "ahrs")
BOARD = os.path.join(BUILD, "firmware", "board", "linux", "ahrs-board-sim")
BROAD_CREDIT = ("BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0; "
                "VQF and Madgwick: published code, default parameters, ten-trial means")
# The ten-trial means of ../shared/data/broad/README.md (total RMSE, deg).
PUBLISHED_MEANS = {"VQF": 3.03, "Madgwick (beta 0.1)": 5.79}


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"figures: {' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()[-500:]}")
    return r


def read_csv(path, cols):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", newline="") as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    idx = [rows[0].index(c) for c in cols]
    return np.array([[float(r[i]) for i in idx] for r in rows[1:] if r], dtype=float)


def save(fig, out):
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    print(f"figures: wrote {os.path.relpath(out, ROOT)}", file=sys.stderr)


def wrap180(d):
    return (d + 180.0) % 360.0 - 180.0


def fig6(a):
    """The figure in the paper's condition (the gyro's zero drift uncorrected: no start-up null,
    `calibration.still_timeout_s` 0.05 s, so the nominal null); the table in both conditions."""
    labels = {"gyro": "gyro only (Fig. 6(a))", "paper": "the paper's EKF", "mekf": "mekf"}
    colours = {"gyro": "tab:red", "paper": "tab:orange", "mekf": "tab:blue"}
    with tempfile.TemporaryDirectory(prefix="ahrs-fig6-") as w:
        frames, truth, cal = (os.path.join(w, n) for n in ("cart.txt", "truth.csv", "cal.toml"))
        nonull = os.path.join(w, "no-null.toml")
        with open(nonull, "w") as f:
            f.write("[calibration]\nstill_timeout_s = 0.05\n")
        run([a.board, "--scenario", "cart", "--fast", "--baud", "921600", "--seed", "1",
             "--out", frames, "--truth", truth, "--write-calibration", cal])
        tr = read_csv(truth, ["counter", "t", "roll_deg", "pitch_deg", "yaw_deg"])
        by_counter = {int(c) % 65536: i for i, c in enumerate(tr[:, 0])}
        series, table = {}, []
        for condition, extra in (("no null (the paper's)", ["--config", nonull]),
                                 ("start-up null (ours)", [])):
            for filt in ("gyro", "paper", "mekf"):
                est = os.path.join(w, filt + ".csv")
                run([a.ahrs, "replay", frames, "--calibration", cal, "--filter", filt, "--out",
                     est, *extra])
                r = subprocess.run(["/usr/bin/python3",
                                    os.path.join(ROOT, "scripts", "attitude_error.py"), "--truth",
                                    truth, "--est", est, "--json"], capture_output=True, text=True)
                table.append((condition, labels[filt], json.loads(r.stdout)))
                if extra:
                    e = read_csv(est, ["counter", "roll", "pitch", "yaw"])
                    keep = [i for i, c in enumerate(e[:, 0]) if int(c) % 65536 in by_counter]
                    rows = [by_counter[int(e[i, 0]) % 65536] for i in keep]
                    series[filt] = (tr[rows, 1], e[keep, 1:4], tr[rows, 4])
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        ax = axes[k]
        ax.plot(tr[:, 1], tr[:, 2 + k], color="black", lw=1.6, label="truth")
        for filt, (t, ang, _) in series.items():
            ax.plot(t, ang[:, k], color=colours[filt], lw=0.9, label=labels[filt])
        ax.set_ylabel(f"{name} / deg")
        ax.grid(True, alpha=0.3)
    for filt, (t, ang, yaw_true) in series.items():
        axes[3].plot(t, wrap180(ang[:, 2] - yaw_true), color=colours[filt], lw=0.9)
    axes[3].set_ylabel("yaw error / deg")
    axes[3].grid(True, alpha=0.3)
    axes[0].legend(loc="upper left", fontsize="small", ncol=4)
    axes[-1].set_xlabel("t / s")
    fig.suptitle("The paper's cart experiment, simulated board, gyro zero drift uncorrected "
                 "(as in Fig. 6)")
    fig.text(0.01, 0.005, "regenerate: /usr/bin/python3 scripts/figures.py fig6", fontsize=7)
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, a.out)
    print("| gyro null | filter | RMSE roll / pitch / yaw, deg | largest total error, deg |")
    print("|---|---|---|---|")
    for condition, label, s in table:
        r = s["rmse_deg"]
        print(f"| {condition} | {label} | {r['roll']:.2f} / {r['pitch']:.2f} / {r['yaw']:.2f} | "
              f"{s['total_max_deg']:.2f} |")


def quat_error_deg(q_est, q_gt):
    """BROAD's metric per row: total and heading error of q_est (x) q_gt^-1, degrees."""
    w1, x1, y1, z1 = q_est.T
    w2, x2, y2, z2 = (q_gt * np.array([1, -1, -1, -1])).T
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    n = np.sqrt(w * w + (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2) ** 2 +
                (w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2) ** 2 + z * z)
    w, z = np.abs(w / n), z / n
    total = np.degrees(2 * np.arccos(np.clip(w, 0, 1)))
    heading = np.degrees(2 * np.arctan2(np.abs(z), w))
    return total, heading


def broad(a):
    filters = ["mekf", "mekf-smooth", "paper"]
    with tempfile.TemporaryDirectory(prefix="ahrs-broad-") as w:
        scores = os.path.join(w, "scores.csv")
        cmd = [a.ahrs, "eval", "--broad", a.broad, "--csv", scores]
        for f in filters:
            cmd += ["--filter", f]
        run(cmd, cwd=ROOT)
        with open(scores, newline="") as f:
            rows = list(csv.DictReader(f))
        trials = sorted({r["trial"] for r in rows} - {"mean"})
        total = {f: [next(float(r["total_deg"]) for r in rows
                          if r["trial"] == t and r["filter"] == f) for t in trials]
                 for f in filters}
        fig, ax = plt.subplots(figsize=(11, 5))
        width = 0.8 / len(filters)
        top = 8.0  # the paper's filter reaches 63 deg: bars beyond are cut and labelled
        for i, f in enumerate(filters):
            x = np.arange(len(trials)) + (i - 1) * width
            ax.bar(x, np.minimum(total[f], top), width, label=f)
            for xi, v in zip(x, total[f]):
                if v > top:
                    ax.text(xi, top * 0.97, f"{v:.0f}", ha="center", va="top", fontsize=7,
                            rotation=90, color="white")
        ax.set_ylim(0, top)
        for (name, v), style in zip(PUBLISHED_MEANS.items(), ("--", ":")):
            ax.axhline(v, color="black", ls=style, lw=1, label=f"{name}: mean of the ten, {v}")
        ax.set_xticks(np.arange(len(trials)))
        ax.set_xticklabels([t.split("_")[0] + " " + " ".join(t.split("_")[1:3]) for t in trials],
                           rotation=30, ha="right", fontsize=8)
        ax.set_ylabel("total RMSE / deg")
        ax.grid(True, axis="y", alpha=0.3)
        # Above the axes: inside, the legend covered the first trial's bars.
        ax.legend(fontsize="small", loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=5,
                  frameon=False)
        ax.set_title("BROAD, per trial: total RMSE (BROAD's metric)", pad=24)
        fig.text(0.01, 0.005, BROAD_CREDIT + "; regenerate: /usr/bin/python3 scripts/figures.py "
                 "broad", fontsize=7)
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        save(fig, os.path.join(a.out_dir, "broad-per-trial.png"))
        print("| trial | " + " | ".join(filters) + " |")
        print("|---|" + "---|" * len(filters))
        for k, t in enumerate(trials):
            print(f"| {t} | " + " | ".join(f"{total[f][k]:.2f}" for f in filters) + " |")
        for stem, title in (("06_undisturbed_fast_rotation_A", "fast rotation"),
                            ("32_disturbed_attached_magnet_1cm", "magnet attached 1 cm away")):
            path = os.path.join(a.broad, stem + ".csv.gz")
            gt = read_csv(path, ["t", "qw", "qx", "qy", "qz", "valid"])
            fig, ax = plt.subplots(figsize=(10, 4))
            for f in ("mekf", "mekf-smooth"):
                est = os.path.join(w, f"{stem}_{f}.csv")
                run([a.ahrs, "estimate", "--imu-csv", path, "--frame", "enu", "--filter", f,
                     "--out", est])
                e = read_csv(est, ["t", "qw", "qx", "qy", "qz"])
                tot, head = quat_error_deg(e[:, 1:5], gt[: len(e), 1:5])
                ax.plot(e[:, 0], tot, lw=0.9, label=f"{f}: total")
                ax.plot(e[:, 0], head, lw=0.7, ls="--", label=f"{f}: heading")
            ax.fill_between(gt[:, 0], 0, 1, where=gt[:, 5] > 0, transform=ax.get_xaxis_transform(),
                            color="grey", alpha=0.12, label="scored (BROAD's mask)")
            ax.set_xlabel("t / s")
            ax.set_ylabel("error / deg")
            ax.set_title(f"BROAD trial {stem.split('_')[0]}: {title}")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small", ncol=3)
            fig.text(0.01, 0.005, BROAD_CREDIT.split(";")[0] + "; regenerate: /usr/bin/python3 "
                     "scripts/figures.py broad", fontsize=7)
            fig.tight_layout(rect=(0, 0.03, 1, 1))
            save(fig, os.path.join(a.out_dir, f"broad-{stem.split('_')[0]}.png"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ahrs", default=AHRS)
    ap.add_argument("--board", default=BOARD)
    sub = ap.add_subparsers(dest="what", required=True)
    f6 = sub.add_parser("fig6")
    f6.add_argument("--out", default=os.path.join(ROOT, "docs", "img", "fig6-cart.png"))
    br = sub.add_parser("broad")
    br.add_argument("--out-dir", default=os.path.join(ROOT, "docs", "img"))
    br.add_argument("--broad", default=os.path.join(ROOT, "..", "shared", "data", "broad"))
    a = ap.parse_args()
    for p in (a.ahrs, a.board):
        if not os.access(p, os.X_OK):
            sys.exit(f"figures: {p} missing (cmake --build --preset host-release)")
    fig6(a) if a.what == "fig6" else broad(a)


if __name__ == "__main__":
    main()

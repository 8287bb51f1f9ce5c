#!/usr/bin/python3
"""The soak run's two parts: one leg (board -> link -> `ahrs run`, sampled), and the report.

Run with /usr/bin/python3 (Debian's numpy and matplotlib); scripts/soak starts both legs and then
the report, see there and docs/operations.md ("Soak run").

    soak.py leg --leg serial|can --hours H --interval S --board BOARD_SIM --ahrs AHRS --dir DIR
    soak.py report DIR [--png FILE]

A leg runs, for H hours,
  serial  ahrs-board-sim at 1 kHz, checked frames, 921600 baud line model, on a pty
          -> `ahrs run --serial PTY --baud 921600 --record rec.log --out -`
  can     ahrs-board-sim at 100 Hz on vcan0 -> `ahrs run --can vcan0 --record rec.candump --out -`
with the scenario scripts/soak_scenario.toml (a level turn at 6 deg/s forever: yaw through
+-180 deg every minute; gyro bias random walk, no linear drift, which would leave the gyro's range
within hours). It reads the host's CSV output and the board's truth (--truth) through pipes, as
they come, and matches them by counter. Every S seconds it writes one sample (samples.jsonl):
RSS and open descriptors of the host and the board, their CPU use over the interval, the host's
rows, lost and rejected counts, and the attitude error of the interval's rows against the truth
(RMS and largest, total rotation angle). At the end it stops the board, lets the host drain,
stops it, replays the record through `ahrs replay` and compares that output, byte for byte (a
SHA-256 over the whole stream, and per checkpoint), with the live output. leg.json holds the
result. Nothing grows with the run's length but the record file (about 120 MB per hour at
1 kHz, 10 MB per hour for CAN).

Pass/fail (report): after the warm-up (the first WARMUP_S), RSS grows by at most RSS_SLACK_KIB
and the descriptor counts do not change; lost == rejected == 0 (no faults are injected) and
the board dropped nothing; the replay is byte-identical; every row's attitude error after the
warm-up is at most MAX_ERROR_DEG.
"""

import argparse
import collections
import fcntl
import hashlib
import json
import math
import os
import selectors
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, "soak_scenario.toml")
WARMUP_S = float(os.environ.get("SOAK_WARMUP_S", 300))  # buffers settle, the filter converges
RSS_SLACK_KIB = 256     # RSS growth allowed after the warm-up (page granularity, stdio buffers)
MAX_ERROR_DEG = 5.0     # largest total attitude error of any row after the warm-up
LEGS = {
    "serial": {"rate": 1000, "baud": 921600},
    "can": {"rate": 100, "iface": "vcan0"},
}
CLK_TCK = os.sysconf("SC_CLK_TCK")
F_SETPIPE_SZ = 1031  # <linux/fcntl.h>; Python's fcntl has it from 3.10 only

_procs = []


def log(msg):
    print(f"soak: {msg}", flush=True)


def die(msg):
    print(f"soak: error: {msg}", file=sys.stderr, flush=True)
    sys.exit(2)


def start(name, argv, d, **kw):
    err = open(os.path.join(d, f"{name}.err"), "wb")
    log(f"start {name}: {' '.join(str(a) for a in argv)}")
    p = subprocess.Popen([str(a) for a in argv], stderr=err, start_new_session=True, **kw)
    _procs.append(p)
    return p


def end_all():
    for p in _procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def proc_figures(pid):
    """(RSS KiB, open descriptors, CPU seconds) of a live process; None once it has gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS:"))
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        cpu_s = (int(fields[11]) + int(fields[12])) / CLK_TCK
        return rss, fds, cpu_s
    except (OSError, StopIteration, ValueError, IndexError):
        return None


def quat_angle_deg(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


class LineStream:
    """Complete lines from a non-blocking pipe, with a running SHA-256 of every byte."""

    def __init__(self, f):
        self.f = f  # keeps the descriptor open
        self.fd = f.fileno()
        os.set_blocking(self.fd, False)
        self.buf = b""
        self.hash = hashlib.sha256()
        self.bytes = 0
        self.eof = False

    def read(self):
        try:
            chunk = os.read(self.fd, 1 << 20)
        except BlockingIOError:
            return []
        if not chunk:
            self.eof = True
            return []
        self.hash.update(chunk)
        self.bytes += len(chunk)
        self.buf += chunk
        parts = self.buf.split(b"\n")
        self.buf = parts.pop()
        return parts


class Matcher:
    """Host rows against the truth by counter. The host's counter is the board's (unwrapped from
    16 bits; it starts within the board's first second, so the two agree) and the truth is the
    board's --truth. The truth comes block-buffered, so host rows wait (up to PENDING_S) for
    theirs; the truth of the last minute is kept."""

    PENDING_S = 10

    def __init__(self, rate_hz):
        self.rate = rate_hz
        self.truth = {}
        self.keep = 60 * rate_hz
        self.cols = None
        self.pending = collections.deque()
        self.rows = 0
        self.lost = 0
        self.unmatched = 0
        self.interval = []  # total error (deg) of this interval's matched rows
        self.worst_after_warmup = 0.0
        self.worst_row = None

    def add_truth(self, line):
        if line.startswith(b"counter"):
            return
        f = line.split(b",")
        c = int(f[0])
        self.truth[c] = (float(f[1]), (float(f[2]), float(f[3]), float(f[4]), float(f[5])))
        self.truth.pop(c - self.keep, None)

    def add_row(self, line):
        if self.cols is None:
            self.cols = {name: i for i, name in enumerate(line.decode().split(","))}
            return
        f = line.split(b",")
        self.rows += 1
        self.lost += int(f[self.cols["lost"]])
        q = tuple(float(f[self.cols[k]]) for k in ("qw", "qx", "qy", "qz"))
        self.pending.append((int(f[self.cols["counter"]]), q))

    def match(self, final=False):
        """Matches the waiting rows whose truth has come; with final, gives up on the rest."""
        while self.pending:
            c, q = self.pending[0]
            t = self.truth.get(c)
            if t is None:
                if not final and len(self.pending) < self.PENDING_S * self.rate:
                    return
                self.unmatched += 1
                self.pending.popleft()
                continue
            self.pending.popleft()
            err = quat_angle_deg(t[1], q)
            self.interval.append(err)
            if t[0] >= WARMUP_S and err > self.worst_after_warmup:
                self.worst_after_warmup = err
                self.worst_row = c

    def take_interval(self):
        e = self.interval
        self.interval = []
        if not e:
            return None, None, 0
        return math.sqrt(sum(x * x for x in e) / len(e)), max(e), len(e)


def parse_status(err_path):
    """(rejected, lost) of the host's last status line; None before the first."""
    try:
        with open(err_path, "rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 8192))
            tail = f.read().decode(errors="replace").splitlines()
    except OSError:
        return None
    for l in reversed(tail):
        if l.startswith("ahrs: ") and "| rejected " in l:
            rej = int(l.split("| rejected ", 1)[1].split()[0])
            lost = int(l.split("| lost ", 1)[1].split()[0])
            if "| kernel drops " in l:  # CAN: SO_RXQ_OVFL
                lost += int(l.split("| kernel drops ", 1)[1].split()[0])
            return rej, lost
    return None


def board_counters(err_text):
    """The board's final counters (ahrs-board-sim's report on stderr) as a dict."""
    out = {}
    words = err_text.replace(",", " ").split()
    for i, w in enumerate(words[:-1]):
        if w in ("frames_dropped_tx_full", "sets_dropped", "sample_overruns", "spi_faults",
                 "write_errors", "frames_sent", "ticks"):
            try:
                out.setdefault(w, int(words[i + 1]))
            except ValueError:
                pass
    if "lost on the line" in err_text:
        out["uart_bytes_lost"] = int(err_text.split(" sent, ", 1)[1].split()[0])
    return out


def set_pipe_size(fd):
    """Room for seconds of a stream should this reader be held up (1 MiB, the default limit)."""
    try:
        fcntl.fcntl(fd, F_SETPIPE_SZ, 1 << 20)
    except OSError:
        pass


def wait_pty(board, err_path, timeout_s=20):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with open(err_path, "rb") as f:
            for l in f.read().decode(errors="replace").splitlines():
                if l.startswith("pty: "):
                    return l.split(" ", 1)[1].strip()
        if board.poll() is not None:
            die(f"the board ended before printing its pty: rc {board.returncode}")
        time.sleep(0.05)
    die("the board printed no pty")


def replay_hash(ahrs, record, cal, checkpoints, d):
    """SHA-256 and size of `ahrs replay`'s output of the record, and the first checkpoint (byte
    offset) where its running hash differs from the live one."""
    p = start("replay", [ahrs, "replay", record, "--calibration", cal, "--out", "-",
                         "--format", "csv", "--no-progress"], d, stdout=subprocess.PIPE)
    h = hashlib.sha256()
    n = 0
    marks = iter(checkpoints)
    mark = next(marks, None)
    first_diff = None
    while True:
        chunk = p.stdout.read(1 << 20)
        if not chunk:
            break
        while mark is not None and n + len(chunk) >= mark[0]:
            cut = mark[0] - n
            h.update(chunk[:cut])
            n += cut
            chunk = chunk[cut:]
            if first_diff is None and h.copy().hexdigest() != mark[1]:
                first_diff = mark[0]
            mark = next(marks, None)
        h.update(chunk)
        n += len(chunk)
    rc = p.wait()
    return rc, h.hexdigest(), n, first_diff


def leg(a):
    spec = LEGS[a.leg]
    d = os.path.abspath(a.dir)
    os.makedirs(d, exist_ok=True)
    cal = os.path.join(d, "cal.toml")
    r = subprocess.run([a.board, "--write-calibration", cal], capture_output=True, text=True)
    if r.returncode != 0:
        die(f"--write-calibration: {r.stderr}")
    rate = spec["rate"]
    tr_r, tr_w = os.pipe()
    set_pipe_size(tr_r)
    board_argv = [a.board, "--scenario-file", SCENARIO, "--rate", rate, "--duration", 0,
                  "--truth", f"/proc/self/fd/{tr_w}"]
    if a.leg == "serial":
        board_argv += ["--form", "checked", "--baud", spec["baud"], "--out", "pty"]
        record = os.path.join(d, "rec.log")
    else:
        board_argv += ["--can", spec["iface"]]
        record = os.path.join(d, "rec.candump")
    board_err = os.path.join(d, "board.err")
    host_err = os.path.join(d, "host.err")
    if a.leg == "can":  # listeners first: CAN is a broadcast bus
        host = start("host", [a.ahrs, "run", "--can", spec["iface"], "--calibration", cal,
                              "--record", record, "--out", "-", "--format", "csv",
                              "--status-interval", a.interval], d, stdout=subprocess.PIPE)
        time.sleep(1.0)
    board = start("board", board_argv, d, pass_fds=(tr_w,))
    os.close(tr_w)
    if a.leg == "serial":
        pty = wait_pty(board, board_err)
        host = start("host", [a.ahrs, "run", "--serial", pty, "--baud", spec["baud"],
                              "--calibration", cal, "--record", record, "--out", "-",
                              "--format", "csv", "--status-interval", a.interval], d,
                     stdout=subprocess.PIPE)
    truth = LineStream(os.fdopen(tr_r, "rb", buffering=0))
    out = LineStream(host.stdout)
    set_pipe_size(out.fd)
    m = Matcher(rate)
    sel = selectors.DefaultSelector()
    sel.register(truth.fd, selectors.EVENT_READ, truth)
    sel.register(out.fd, selectors.EVENT_READ, out)
    checkpoints = []  # (live output bytes, running hash) at every sample
    samples_path = os.path.join(d, "samples.jsonl")
    t0 = time.monotonic()
    end_t = t0 + a.hours * 3600.0
    next_sample = t0 + a.interval
    last_cpu = {}
    with open(samples_path, "w") as sf:
        while time.monotonic() < end_t:
            for key, _ in sel.select(timeout=0.2):
                s = key.data
                for line in s.read():
                    (m.add_truth if s is truth else m.add_row)(line)
                if s.eof:
                    sel.unregister(s.fd)
                    die(f"the {'board' if s is truth else 'host'} closed its output early")
            m.match()
            if board.poll() is not None or host.poll() is not None:
                die(f"a process ended: board rc {board.poll()}, host rc {host.poll()}")
            now = time.monotonic()
            if now < next_sample:
                continue
            next_sample += a.interval
            rms, worst, n = m.take_interval()
            st = parse_status(host_err)
            rec = {"t_s": round(now - t0, 1), "rows": m.rows, "lost_rows": m.lost,
                   "unmatched": m.unmatched, "err_rms_deg": rms, "err_max_deg": worst,
                   "err_rows": n, "status_rejected": st[0] if st else None,
                   "status_lost": st[1] if st else None,
                   "record_bytes": os.path.getsize(record) if os.path.exists(record) else 0}
            for name, p in (("host", host), ("board", board)):
                fig = proc_figures(p.pid)
                if fig is None:
                    continue
                rss, fds, cpu = fig
                prev = last_cpu.get(name)
                rec[f"{name}_rss_kib"] = rss
                rec[f"{name}_fds"] = fds
                rec[f"{name}_cpu_pct"] = (None if prev is None else
                                          round(100.0 * (cpu - prev[0]) / (now - prev[1]), 2))
                last_cpu[name] = (cpu, now)
            checkpoints.append((out.bytes, out.hash.copy().hexdigest()))
            sf.write(json.dumps(rec) + "\n")
            sf.flush()
            log(f"{a.leg} {rec['t_s']:.0f} s: rows {m.rows} lost {m.lost} rejected "
                f"{rec['status_rejected']} host rss {rec.get('host_rss_kib')} KiB fds "
                f"{rec.get('host_fds')} cpu {rec.get('host_cpu_pct')} % error rms "
                f"{rms if rms is None else round(rms, 3)} max "
                f"{worst if worst is None else round(worst, 3)} deg")

    # The end: the board stops; the host drains what is under way, then stops.
    board.send_signal(signal.SIGINT)
    board_rc = board.wait(timeout=30)
    quiet_since = time.monotonic()
    while time.monotonic() - quiet_since < 3.0:
        got = False
        for key, _ in sel.select(timeout=0.2):
            s = key.data
            lines = s.read()
            got = got or bool(lines)
            for line in lines:
                (m.add_truth if s is truth else m.add_row)(line)
            if s.eof:
                sel.unregister(s.fd)
        if got:
            quiet_since = time.monotonic()
    host.send_signal(signal.SIGINT)
    while not out.eof:
        for line in out.read():
            m.add_row(line)
        if not out.eof:
            time.sleep(0.05)
    host_rc = host.wait(timeout=30)
    m.match(final=True)
    with open(board_err, "rb") as f:
        board_text = f.read().decode(errors="replace")
    with open(host_err, "rb") as f:
        host_tail = f.read().decode(errors="replace").splitlines()[-4:]
    st = parse_status(host_err)
    live_hash = out.hash.hexdigest()
    log(f"live: {m.rows} rows, {out.bytes} bytes, host rc {host_rc}, board rc {board_rc}; "
        f"replaying {record}")
    rrc, rhash, rbytes, first_diff = replay_hash(a.ahrs, record, cal, checkpoints, d)
    result = {
        "leg": a.leg, "rate_hz": rate, "hours": a.hours, "interval_s": a.interval,
        "wall_s": round(time.monotonic() - t0, 1), "rows": m.rows, "lost_rows": m.lost,
        "unmatched_rows": m.unmatched, "rejected": st[0] if st else None,
        "status_lost": st[1] if st else None, "host_rc": host_rc, "board_rc": board_rc,
        "board": board_counters(board_text), "host_summary": host_tail,
        "max_error_after_warmup_deg": m.worst_after_warmup, "worst_counter": m.worst_row,
        "live_bytes": out.bytes, "live_sha256": live_hash, "replay_rc": rrc,
        "replay_bytes": rbytes, "replay_sha256": rhash,
        "replay_identical": rrc == 0 and rhash == live_hash and rbytes == out.bytes,
        "replay_first_difference_at_byte": first_diff,
        "record_bytes": os.path.getsize(record) if os.path.exists(record) else 0,
    }
    with open(os.path.join(d, "leg.json"), "w") as f:
        json.dump(result, f, indent=1)
    log(f"{a.leg} done: {json.dumps(result)}")


def judge(res, samples):
    """The pass/fail checks of one leg: list of (name, ok, detail)."""
    after = [s for s in samples if s["t_s"] >= WARMUP_S and "host_rss_kib" in s]
    checks = []
    for who in ("host", "board"):
        rss = [s[f"{who}_rss_kib"] for s in after if f"{who}_rss_kib" in s]
        fds = sorted({s[f"{who}_fds"] for s in after if f"{who}_fds" in s})
        if rss:
            growth = rss[-1] - min(rss)
            checks.append((f"{who} RSS flat after warm-up", growth <= RSS_SLACK_KIB,
                           f"{min(rss)}..{max(rss)} KiB, last - min {growth} KiB "
                           f"(allowed {RSS_SLACK_KIB})"))
            checks.append((f"{who} descriptors flat after warm-up", len(fds) == 1,
                           f"counts seen {fds}"))
        else:
            checks.append((f"{who} sampled after warm-up", False, "no samples"))
    # The board's own drops (TX queue full, sample overruns) must be zero. Bytes its line model
    # could not hand to a pty nobody had opened yet (before the host started) are not frames the
    # host lost; any byte lost once the host reads shows up as a rejection or a counter gap.
    b = res.get("board", {})
    dropped = b.get("frames_dropped_tx_full", 0) + b.get("sets_dropped", 0) + \
        b.get("sample_overruns", 0)
    checks.append(("nothing lost or rejected (no faults injected)",
                   res["lost_rows"] == 0 and res["rejected"] == 0 and res["status_lost"] == 0
                   and dropped == 0,
                   f"lost {res['lost_rows']} (rows), {res['status_lost']} (status, CAN kernel "
                   f"drops included), rejected {res['rejected']}, board dropped {dropped}; "
                   f"board line bytes not taken before the host opened the pty: "
                   f"{b.get('uart_bytes_lost', 0)}"))
    checks.append(("record replays byte-identical", res["replay_identical"],
                   f"live {res['live_bytes']} B, replay {res['replay_bytes']} B, first "
                   f"difference at byte {res['replay_first_difference_at_byte']}"))
    checks.append((f"attitude error <= {MAX_ERROR_DEG} deg after warm-up",
                   res["max_error_after_warmup_deg"] <= MAX_ERROR_DEG and
                   res["unmatched_rows"] < 0.001 * max(1, res["rows"]),
                   f"largest {res['max_error_after_warmup_deg']:.3f} deg (counter "
                   f"{res['worst_counter']}), unmatched rows {res['unmatched_rows']}"))
    checks.append(("processes ended cleanly", res["host_rc"] == 0 and res["board_rc"] == 0,
                   f"host rc {res['host_rc']}, board rc {res['board_rc']}"))
    return checks


def report(a):
    legs = {}
    for name in LEGS:
        p = os.path.join(a.dir, name, "leg.json")
        if not os.path.exists(p):
            print(f"soak: {name}: no result ({p} missing): FAIL")
            legs[name] = None
            continue
        with open(p) as f:
            res = json.load(f)
        with open(os.path.join(a.dir, name, "samples.jsonl")) as f:
            samples = [json.loads(l) for l in f if l.strip()]
        legs[name] = (res, samples)
    ok = all(v is not None for v in legs.values())
    for name, v in legs.items():
        if v is None:
            continue
        res, samples = v
        print(f"\n{name} ({res['rate_hz']} Hz, {res['wall_s'] / 3600:.2f} h, {res['rows']} rows, "
              f"record {res['record_bytes'] / 1e6:.0f} MB)")
        for label, good, detail in judge(res, samples):
            ok = ok and good
            print(f"  [{'PASS' if good else 'FAIL'}] {label}: {detail}")
        cpu = [s["host_cpu_pct"] for s in samples if s.get("host_cpu_pct") is not None]
        bcpu = [s["board_cpu_pct"] for s in samples if s.get("board_cpu_pct") is not None]
        rms = [s["err_rms_deg"] for s in samples if s.get("err_rms_deg") is not None]
        if cpu:
            print(f"  host CPU {min(cpu):.1f}..{max(cpu):.1f} % (mean {sum(cpu) / len(cpu):.1f}), "
                  f"board CPU mean {sum(bcpu) / max(1, len(bcpu)):.1f} %, per-interval error RMS "
                  f"{min(rms):.3f}..{max(rms):.3f} deg")
    if a.png:
        plot(legs, a.png)
        print(f"\nplot: {a.png}")
    print(f"\nsoak: {'PASS' if ok else 'FAIL'}")
    return 0 if ok else 1


def plot(legs, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for name, v in legs.items():
        if v is None:
            continue
        res, s = v
        h = [x["t_s"] / 3600 for x in s]
        lab = f"{name} ({res['rate_hz']} Hz)"
        ax[0].plot(h, [x.get("host_rss_kib") for x in s], label=f"ahrs, {lab}")
        ax[0].plot(h, [x.get("board_rss_kib") for x in s], "--", label=f"board, {lab}")
        ax[1].plot(h, [x.get("host_fds") for x in s], label=f"ahrs, {lab}")
        ax[1].plot(h, [x.get("board_fds") for x in s], "--", label=f"board, {lab}")
        ax[2].plot(h, [x.get("host_cpu_pct") for x in s], label=f"ahrs, {lab}")
        ax[2].plot(h, [x.get("board_cpu_pct") for x in s], "--", label=f"board, {lab}")
        ax[3].plot(h, [x.get("err_rms_deg") for x in s], label=f"RMS per interval, {lab}")
        ax[3].plot(h, [x.get("err_max_deg") for x in s], ":", label=f"largest per interval, {lab}")
    ax[0].set_ylabel("RSS (KiB)")
    ax[1].set_ylabel("open descriptors")
    ax[2].set_ylabel("CPU (% of a core)")
    ax[3].set_ylabel("attitude error (deg)")
    ax[3].set_xlabel("hours")
    for x in ax:
        x.axvline(WARMUP_S / 3600, color="grey", lw=0.8)
        x.grid(True, alpha=0.3)
        x.legend(fontsize=7, loc="best")
    ax[0].set_title("Soak: simulated board -> ahrs run (grey line: end of warm-up)")
    fig.tight_layout()
    fig.savefig(png, dpi=90)


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    lp = sub.add_parser("leg")
    lp.add_argument("--leg", choices=sorted(LEGS), required=True)
    lp.add_argument("--hours", type=float, required=True)
    lp.add_argument("--interval", type=float, default=60.0)
    lp.add_argument("--board", required=True)
    lp.add_argument("--ahrs", required=True)
    lp.add_argument("--dir", required=True)
    rp = sub.add_parser("report")
    rp.add_argument("dir")
    rp.add_argument("--png")
    a = ap.parse_args()
    if a.cmd == "leg":
        try:
            leg(a)
        finally:
            end_all()
        return 0
    return report(a)


if __name__ == "__main__":
    sys.exit(main())

"""Helpers of the end-to-end tests: real processes, bounded waits, the attitude check.

Imported by the tests/integration/test_*.py scripts, which run under /usr/bin/python3 (Debian's
python3-can, python3-canmatrix, python3-numpy). Every wait is bounded; every process started is
ended at exit (its whole process group).
"""

import atexit
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77  # CTest SKIP_RETURN_CODE
HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.dirname(os.path.dirname(HERE))
ATTITUDE_ERROR = os.path.join(SOURCE_DIR, "scripts", "attitude_error.py")
CAN_IFACE = os.environ.get("AHRS_TEST_CAN_IFACE", "vcan0")

_procs = []


def log(msg):
    print(msg, flush=True)


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr, flush=True)
    sys.exit(1)


def skip(msg):
    print(f"SKIP: {msg}", file=sys.stderr, flush=True)
    sys.exit(SKIP)


def check(cond, msg):
    if not cond:
        fail(msg)


class Proc:
    """A background process in its own process group, stdout/stderr to files."""

    def __init__(self, name, argv, workdir, stdout=None, stdin=None, env=None, cwd=None):
        self.name = name
        self.argv = [str(a) for a in argv]
        self.out_path = stdout or os.path.join(workdir, f"{name}.out")
        self.err_path = os.path.join(workdir, f"{name}.err")
        self._out = open(self.out_path, "wb")
        self._err = open(self.err_path, "wb")
        log(f"start {name}: {' '.join(self.argv)}")
        self.p = subprocess.Popen(self.argv, stdout=self._out, stderr=self._err,
                                  stdin=stdin if stdin is not None else subprocess.DEVNULL,
                                  start_new_session=True, env=env, cwd=cwd)
        _procs.append(self)

    def alive(self):
        return self.p.poll() is None

    def wait(self, timeout_s):
        """Exit code, or None when still running after timeout_s."""
        try:
            return self.p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def send(self, sig):
        if self.alive():
            try:
                os.killpg(self.p.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, sig=signal.SIGINT, timeout_s=10.0):
        """Sends sig, waits, kills after timeout_s; returns the exit code."""
        if self.alive():
            self.send(sig)
            rc = self.wait(timeout_s)
            if rc is None:
                log(f"{self.name} did not end within {timeout_s} s of {sig!r}: killed")
                self.send(signal.SIGKILL)
                self.p.wait(timeout=10)
        self._out.flush()
        self._err.flush()
        return self.p.returncode

    def stderr_text(self):
        with open(self.err_path, "rb") as f:
            return f.read().decode(errors="replace")

    def stdout_text(self):
        with open(self.out_path, "rb") as f:
            return f.read().decode(errors="replace")


@atexit.register
def _end_all():
    for pr in _procs:
        if pr.alive():
            pr.send(signal.SIGKILL)
            try:
                pr.p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass


def wait_for(pred, timeout_s, what, interval_s=0.05):
    deadline = time.monotonic() + timeout_s
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            fail(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(interval_s)


def wait_pty(board, timeout_s=15.0):
    """The pty name that ahrs-board-sim --out pty prints on stderr ("pty: /dev/pts/N")."""
    def find():
        m = re.search(r"pty: (/dev/pts/\d+)", board.stderr_text())
        if m:
            return m.group(1)
        if not board.alive():
            fail(f"ahrs-board-sim ended (rc {board.p.returncode}) before printing its pty:\n"
                 f"{board.stderr_text()}")
        return None
    return wait_for(find, timeout_s, "the board's pty name")


def csv_rows(path):
    """Number of data rows of a CSV file with a header line (0 if absent)."""
    try:
        with open(path, "rb") as f:
            n = sum(1 for _ in f)
    except FileNotFoundError:
        return 0
    return max(0, n - 1)


def attitude_error(truth, est, skip_s=5.0, match="auto", extra=()):
    """Runs scripts/attitude_error.py --json; returns (exit code, summary dict)."""
    argv = [sys.executable, ATTITUDE_ERROR, "--truth", truth, "--est", est, "--json",
            "--skip-s", str(skip_s), "--match", match, *extra]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    if r.returncode == 2 or not r.stdout.strip():
        fail(f"attitude_error failed: {r.stderr.strip()}")
    return r.returncode, json.loads(r.stdout)


def attitude_within(truth, est, max_rmse_deg, max_abs_deg, skip_s=5.0, min_samples=100,
                    match="auto"):
    """attitude_error with the limits: (0 within them, 1 outside, summary)."""
    return attitude_error(truth, est, skip_s=skip_s, match=match, extra=[
        "--max-rmse-deg", ",".join(str(x) for x in max_rmse_deg),
        "--max-abs-deg", str(max_abs_deg), "--min-samples", str(min_samples)])


def error_text(s):
    """The summary's RMSE per axis and largest total error, for the log."""
    r = s["rmse_deg"]
    return (f"RMSE roll {r['roll']:.3f} pitch {r['pitch']:.3f} yaw {r['yaw']:.3f} deg, largest "
            f"total error {s['total_max_deg']:.3f} deg")


def check_attitude(truth, est, max_rmse_deg, max_abs_deg, skip_s=5.0, min_samples=100,
                   match="auto"):
    """Fails unless the estimate matches the truth within the limits; returns the summary."""
    rc, s = attitude_within(truth, est, max_rmse_deg, max_abs_deg, skip_s, min_samples, match)
    log(f"attitude vs truth ({s['matched']} samples, match {s['match']}): {error_text(s)}")
    if rc != 0:
        fail("attitude outside the tolerance: " + "; ".join(s["failures"]))
    return s


# The gyro null of a nominal calibration: 2.5 V, mid-scale of the 16-bit ADC. With it in the
# calibration file the host does not measure the null at start-up, so the simulated gyro's bias
# (0.35, -0.25, 0.30 deg/s at start, plus its drift; docs/simulated-board.md) stays in the rates:
# the filter must estimate it. Integration alone drifts by about 10 deg within these runs.
NOMINAL_GYRO_NULL = (32768, 32768, 32768)
# The simulated gyro's bias against that null, deg/s: bias + drift * t (the random walk adds
# about 0.02 deg/s in 40 s).
SIM_GYRO_BIAS_DPS = (0.35, -0.25, 0.30)
SIM_GYRO_DRIFT_DPS_PER_S = (0.002, -0.0015, 0.003)


def write_biased_calibration(board, path):
    """The board's calibration (ahrs-board-sim --write-calibration) with the nominal gyro null
    instead of a start-up measurement (see NOMINAL_GYRO_NULL)."""
    r = subprocess.run([board, "--write-calibration", path], capture_output=True, text=True,
                       timeout=30)
    check(r.returncode == 0 and os.path.exists(path),
          f"ahrs-board-sim --write-calibration failed: {r.stderr}")
    with open(path) as f:
        text = f.read()
    null = "null = [" + ", ".join(str(c) for c in NOMINAL_GYRO_NULL) + "]"
    new, n = re.subn(r"(?m)^# null = \[.*$", null + "   # nominal: the bias is left to the filter",
                     text)
    check(n == 1, f"no commented gyro null in the calibration written by the board:\n{text}")
    with open(path, "w") as f:
        f.write(new)


def check_bias_estimate(est, t_end_s, tol_dps, last_rows=100):
    """The filter's gyro bias estimate (mekf) at the end of the run is the simulated gyro's
    bias within tol_dps per axis: the attitude is right because the bias was estimated."""
    import csv
    with open(est, newline="") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) > last_rows, f"{len(rows)} rows")
    tail = rows[-last_rows:]
    want = [b + d * t_end_s for b, d in zip(SIM_GYRO_BIAS_DPS, SIM_GYRO_DRIFT_DPS_PER_S)]
    got = [math.degrees(sum(float(r[k]) for r in tail) / len(tail))
           for k in ("bias_x", "bias_y", "bias_z")]
    log(f"gyro bias estimate at the end: {', '.join(f'{g:.3f}' for g in got)} deg/s, simulated "
        f"{', '.join(f'{w:.3f}' for w in want)} deg/s")
    bad = [i for i in range(3) if abs(got[i] - want[i]) > tol_dps]
    check(not bad, f"gyro bias estimate off by more than {tol_dps} deg/s on axes {bad}")


def check_gyro_only_fails(ahrs, log_path, cal, truth, max_rmse_deg, max_abs_deg, skip_s=5.0,
                          match="auto", min_samples=100, workdir_path=None):
    """The negative control of an attitude check: the same recorded input replayed through the
    gyro-only filter (no fusion, no bias estimate) must fail the same tolerance, so that the
    tolerance measures the fusion and not only the integration of the rates."""
    out = os.path.join(workdir_path or os.path.dirname(log_path), "gyro_only.csv")
    r = subprocess.run([ahrs, "replay", log_path, "--calibration", cal, "--filter", "gyro",
                        "--out", out, "--no-progress"], capture_output=True, text=True,
                       timeout=300)
    check(r.returncode == 0, f"ahrs replay --filter gyro failed ({r.returncode}): {r.stderr}")
    rc, s = attitude_within(truth, out, max_rmse_deg, max_abs_deg, skip_s, min_samples, match)
    log(f"negative control, the same input through --filter gyro: {error_text(s)}")
    check(rc == 1, "the gyro-only replay passes the attitude tolerance: it does not measure the "
          "fusion (give the scenario more gyro drift or tighten the tolerance)")
    return s


def workdir(name):
    d = tempfile.mkdtemp(prefix=f"ahrs-e2e-{name}-", dir=os.environ.get("TMPDIR", "/tmp"))
    log(f"work directory: {d} (kept on failure)")
    return d


def have_iface(name):
    return os.path.exists(f"/sys/class/net/{name}")


def require_vcan():
    if not have_iface(CAN_IFACE):
        if os.environ.get("AHRS_VCAN_REQUIRED") == "1":
            fail(f"{CAN_IFACE} is missing although the CAN runner set it up")
        skip(f"{CAN_IFACE} is missing: this kernel has no vcan; the CTest test can_tests_on_vcan "
             "runs this test inside user-mode Linux")

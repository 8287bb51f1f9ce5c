#!/usr/bin/env python3
"""The live page in a real browser: Debian's chromium, headless, against `ahrs replay --realtime
--http` of a committed log.

1. The roll, pitch and yaw the page shows (read back from the DOM over the DevTools protocol) equal the
   attitude the same replay writes to its CSV at the board time the page shows: within 0.1 deg.
2. The model is posed the right way round: its nose and right-hand side, as three.js places them
   (the page writes them into the DOM), point where the CSV's roll, pitch and yaw say, in the
   page's frame (x East, y Up, z South).
3. A screenshot that is not blank, whose 3D canvas has drawn the board (kept as an artefact).

Exit 77 (skipped) only when chromium is not installed; scripts/test counts a skip as a failure.
"""
import argparse
import base64
import csv
import json
import math
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    # WebGL on the CPU (SwiftShader): CI has no GPU; the page is our own, trusted content.
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
]


class Browser:
    """Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe: commands
    on fd 3, answers on fd 4, NUL-separated JSON), so that no port is opened for it."""

    def __init__(self, profile):
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        os.set_inheritable(to_child_r, True)
        os.set_inheritable(from_child_w, True)
        cmd = ["chromium", *CHROMIUM_FLAGS, "--user-data-dir=" + profile,
               "--remote-debugging-pipe", "--window-size=1024,760", "about:blank"]
        # fds 3 and 4 in the child are the pipe ends chromium expects.
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, pass_fds=(3, 4),
            preexec_fn=lambda: (os.dup2(to_child_r, 3), os.dup2(from_child_w, 4)))
        os.close(to_child_r)
        os.close(from_child_w)
        self._buf = b""
        self._id = 0
        self.session = None

    def call(self, method, params=None, timeout_s=30, session=True):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session and self.session:
            msg["sessionId"] = self.session
        os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                answer = json.loads(raw)
                if answer.get("id") == self._id:
                    if "error" in answer:
                        raise RuntimeError("%s: %s" % (method, answer["error"]))
                    return answer["result"]
            ready, _, _ = select.select([self._from_child], [], [], 0.5)
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium ended: " + self.proc.stderr.read().decode()[-2000:])
                self._buf += chunk
        raise RuntimeError(method + ": no answer from chromium")

    def open(self, url):
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)
        attached = self.call("Target.attachToTarget",
                             {"targetId": target["targetId"], "flatten": True}, session=False)
        self.session = attached["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": 1024, "height": 760, "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.navigate", {"url": url})

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        return r["result"].get("value")

    def screenshot(self, path):
        r = self.call("Page.captureScreenshot", {"format": "png"})
        with open(path, "wb") as f:
            f.write(base64.b64decode(r["data"]))

    def close(self):
        try:
            self.call("Browser.close", session=False, timeout_s=10)
        except RuntimeError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_child)
        os.close(self._from_child)


# What the page shows, read in one go (one event's values).
READ_PAGE = """document.getElementById("model") === null ? null : JSON.stringify({
  t: document.body.dataset.t || null,
  roll: document.getElementById('roll').textContent,
  pitch: document.getElementById('pitch').textContent,
  yaw: document.getElementById('yaw').textContent,
  nose: document.getElementById('model').dataset.nose || null,
  right: document.getElementById('model').dataset.right || null,
  renderer: document.getElementById('model').dataset.renderer || null,
  rendererText: document.getElementById('renderer').textContent,
  frames: Number(document.getElementById('model').dataset.frames || 0),
  rect: document.getElementById('model').dataset.rect || null,
  link: document.getElementById('link').textContent,
  status: document.getElementById('status').textContent,
  html: document.documentElement.outerHTML})"""


def start_replay(a, out_csv):
    cmd = [a.ahrs, "replay", "--realtime", a.log, "--calibration", a.calibration, "--http", "0",
           "--out", out_csv, "--status-interval", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 20
    lines = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"live page at (http://\S+)", line)
        if m:
            return proc, m.group(1)
    proc.kill()
    sys.exit("no 'live page at URL' line from ahrs replay:\n" + "".join(lines))


def csv_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def nose_and_right(roll, pitch, yaw):
    """Body x and y axes in NED for ZYX Euler angles (deg), then in the page's frame."""
    r, p, y = (math.radians(v) for v in (roll, pitch, yaw))
    nose = (math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), -math.sin(p))
    right = (math.sin(r) * math.sin(p) * math.cos(y) - math.cos(r) * math.sin(y),
             math.sin(r) * math.sin(p) * math.sin(y) + math.cos(r) * math.cos(y),
             math.sin(r) * math.cos(p))
    to_page = lambda v: (v[1], -v[2], -v[0])  # (N, E, D) -> (x East, y Up, z South)
    return to_page(nose), to_page(right)


def check_screenshot(png, rect):
    import numpy as np
    import matplotlib.image as mpimg
    img = (mpimg.imread(png)[:, :, :3] * 255).astype(int)
    colours = len(np.unique(img.reshape(-1, 3), axis=0))
    if colours < 50:
        return "the screenshot is blank (%d colours)" % colours
    x, y, w, h = (int(round(float(v))) for v in rect.split(","))
    canvas = img[y:y + h, x:x + w]
    green = ((canvas[:, :, 1] > canvas[:, :, 0] + 40) & (canvas[:, :, 1] > canvas[:, :, 2] + 40))
    red = ((canvas[:, :, 0] > canvas[:, :, 1] + 60) & (canvas[:, :, 0] > canvas[:, :, 2] + 60))
    if green.sum() < 500 or red.sum() < 50:
        return "the 3D canvas shows no board (%d green, %d red pixels)" % (green.sum(), red.sum())
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--calibration", required=True)
    ap.add_argument("--artefacts", required=True, help="folder for the screenshot and the DOM")
    ap.add_argument("--page-s", type=float, default=30,
                    help="the longest wait for the page to show attitude")
    a = ap.parse_args()
    if shutil.which("chromium") is None:
        print("chromium not installed (scripts/setup installs it)", file=sys.stderr)
        return 77
    os.makedirs(a.artefacts, exist_ok=True)
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        out_csv = os.path.join(tmp, "replay.csv")
        proc, url = start_replay(a, out_csv)
        shot = os.path.join(a.artefacts, "live_page.png")
        browser = Browser(os.path.join(tmp, "profile"))
        page = {}
        try:
            browser.open(url)
            # Wait until the page has shown a few seconds of attitude (the replay's first 2 s
            # are the start-up gyro null, without records).
            deadline = time.monotonic() + a.page_s
            first_t = None
            while time.monotonic() < deadline:
                page = json.loads(browser.evaluate(READ_PAGE) or "{}")  # {}: still loading
                if page.get("t") is not None:
                    first_t = first_t or float(page["t"])
                    if float(page["t"]) - first_t > 2.0:
                        break
                time.sleep(0.2)
            page = json.loads(browser.evaluate(READ_PAGE) or "{}")
            browser.screenshot(shot)
        except RuntimeError as e:
            failures.append("chromium: %s" % e)
        finally:
            browser.close()
        with open(os.path.join(a.artefacts, "live_page.dom.html"), "w") as f:
            f.write(page.get("html", ""))
        # Stop the replay (SIGINT: a normal end, its CSV committed up to there).
        proc.send_signal(signal.SIGINT)
        proc.stderr.read()
        if proc.wait(timeout=60) != 0:
            failures.append("ahrs replay exited %d" % proc.returncode)
        rows = csv_rows(out_csv) if os.path.exists(out_csv) else []
    t = page.get("t")
    if t is None or not rows:
        failures.append("no attitude on the page (link: %r) or no CSV rows (%d)"
                        % (page.get("link"), len(rows)))
    else:
        row = min(rows, key=lambda x: abs(float(x["t"]) - float(t)))
        if abs(float(row["t"]) - float(t)) > 1e-6:
            failures.append("the page's time %s is not a CSV row's" % t)
        shown = [float(page[k]) for k in ("roll", "pitch", "yaw")]
        want = [float(row[k]) for k in ("roll", "pitch", "yaw")]
        for name, s, w in zip(("roll", "pitch", "yaw"), shown, want):
            print("t %s: %s shown %.2f, CSV %.4f" % (t, name, s, w))
            if abs(s - w) > 0.1:
                failures.append("%s: page %.2f, CSV %.4f at t %s" % (name, s, w, t))
        nose, right = nose_and_right(*want)
        for name, want_v in (("nose", nose), ("right", right)):
            got = [float(v) for v in page[name].split(",")]
            err = max(abs(g - w) for g, w in zip(got, want_v))
            print("%s: page %s, expected %s" % (name, got, ["%.4f" % v for v in want_v]))
            if err > 0.01:
                failures.append("the model's %s points to %s, expected %s" % (name, got, want_v))
        if page.get("renderer") != "webgl" or page.get("frames", 0) < 2:
            failures.append("the 3D view did not draw with WebGL: %s, %s frames"
                            % (page.get("rendererText"), page.get("frames")))
        if os.path.exists(shot) and page.get("rect"):
            why = check_screenshot(shot, page["rect"])
            if why:
                failures.append(why)
        print("status line on the page: " + page.get("status", ""))
        print("screenshot: " + shot)
    for f in failures:
        print("FAIL: " + f, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

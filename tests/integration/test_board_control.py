#!/usr/bin/python3
"""End to end over a pty: the board's command channel (docs/protocol.md).

    test_board_control.py --board BOARD_SIM --ahrs AHRS [--can IFACE]

With --can the same steps run on SocketCAN (the sentences segmented into frames on base + 6 and
base + 7; the board has no UART then), and the serial-only failure checks are left out.

ahrs-board-sim (the firmware app on Linux, its flash a file) on a pty, and `ahrs board ...` /
`ahrs run` against it through the host's real termios code:
  1. an empty flash file: `ahrs board info` says the record is missing, `read-calibration` and
     `ahrs run` without --calibration fail with the choices named;
  2. `ahrs board write-calibration`, then `read-calibration`: the same calibration
     (`ahrs calibrate show` of both prints the same fixed-point parameters and record CRC);
  3. the board stopped and started again on the same flash file: `read-calibration` gives the
     same record;
  4. `ahrs run` with no --calibration takes the board's record, says so, and the attitude is
     within the tolerance of e2e_serial_checked; no sample is lost to the start-up command;
  5. `ahrs board set --rate 200` and the host adopts 200 Hz (the status sentence carries it):
     the output rows are 5 ms apart.
Plus the failures: a board that refuses (CAN,ON on a board without CAN), a device where nobody
answers, and a read-back that differs (a scripted fake board on a pty): each exits 1 with a
message that says which.
"""

import argparse
import os
import pty
import re
import signal
import subprocess
import sys
import threading
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e  # noqa: E402
import test_serial_e2e  # noqa: E402  (the attitude tolerance of e2e_serial_checked)

RUN_S = 25
LINK = "--serial"


def ahrs_cmd(ahrs, args, timeout=30):
    r = subprocess.run([ahrs, *[str(a) for a in args]], capture_output=True, text=True,
                       timeout=timeout)
    e2e.log(f"ahrs {' '.join(str(a) for a in args)} -> {r.returncode}\n{r.stdout}{r.stderr}")
    return r


def start_board(a, w, flash, name, extra=()):
    """The board on a pty (its path) or on CAN (the interface)."""
    link = ["--can", a.can] if a.can else ["--out", "pty", "--pty-hold"]
    board = e2e.Proc(name, [a.board, *link, "--flash", flash, "--duration", 0, *extra], w)
    if a.can:
        e2e.wait_for(lambda: "ahrs-board-sim: scenario" in board.stderr_text(), 15,
                     "the board to start")
        return board, a.can
    return board, e2e.wait_pty(board)


def show(ahrs, path):
    """`ahrs calibrate show` without its first line (which names the file)."""
    r = ahrs_cmd(ahrs, ["calibrate", "show", "--cal", path])
    e2e.check(r.returncode == 0, f"calibrate show {path} failed")
    return r.stdout.splitlines()[1:]


def nmea(body):
    x = 0
    for c in body.encode():
        x ^= c
    return f"${body}*{x:02X}\r\n".encode()


def fake_board(master, stop, tamper):
    """Answers INFO, WBEGIN, WDATA and WEND like a board; READ with the written bytes, one of
    them changed when `tamper` (a valid reply: its CRC matches the changed bytes)."""
    record = bytearray(108)
    buf = b""
    while not stop.is_set():
        try:
            chunk = os.read(master, 256)
        except OSError:
            return
        buf += chunk
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            f = line.strip().decode().split("*")[0].lstrip("$").split(",")
            seq, verb, args = f[1], f[2], f[3:]
            fields = ""
            if verb == "INFO":
                fields = ",0.3,00000000,000000000000000000000000,0"
            elif verb == "WDATA":
                off = int(args[0])
                data = bytes.fromhex(args[1])
                record[off:off + len(data)] = data
                fields = f",{off + len(data)}"
            elif verb == "READ":
                off = int(args[0])
                data = bytearray(record[off:off + 16])
                if tamper and off == 32:
                    data[3] ^= 0x01
                fields = f",{off},{data.hex().upper()},{zlib.crc32(bytes(data)):08X}"
            os.write(master, nmea(f"GPRSP,{seq},{verb},OK{fields}"))


def check_failures(a, w, cal):
    # Nobody answers on this pty.
    master, slave = pty.openpty()
    r = ahrs_cmd(a.ahrs, ["board", "info", "--serial", os.ttyname(slave)])
    e2e.check(r.returncode == 1 and "did not answer INFO" in r.stderr,
              "a silent device must fail with 'did not answer'")
    # A board whose read-back differs from what was written.
    stop = threading.Event()
    t = threading.Thread(target=fake_board, args=(master, stop, True), daemon=True)
    t.start()
    r = ahrs_cmd(a.ahrs, ["board", "write-calibration", "--serial", os.ttyname(slave),
                          "--calibration", cal])
    e2e.check(r.returncode == 1 and "read back differs" in r.stderr,
              "a read-back that differs must fail")
    stop.set()
    os.close(slave)
    os.close(master)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--board", required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--can", help="run on this SocketCAN interface instead of a pty")
    a = ap.parse_args()
    global LINK
    if a.can:
        e2e.require_vcan()
        LINK = "--can"
    w = e2e.workdir("board-control-can" if a.can else "board-control")
    flash = os.path.join(w, "flash.bin")
    cal = os.path.join(w, "cal.toml")
    back = os.path.join(w, "back.toml")
    back2 = os.path.join(w, "back2.toml")
    r = subprocess.run([a.board, "--write-calibration", cal], capture_output=True, timeout=30)
    e2e.check(r.returncode == 0, "ahrs-board-sim --write-calibration failed")

    # 1. An empty flash file.
    board, dev = start_board(a, w, flash, "board1", ["--scenario", "still"])
    r = ahrs_cmd(a.ahrs, ["board", "info", LINK, dev])
    e2e.check(r.returncode == 0 and "calibration record: missing" in r.stdout, "info")
    e2e.check(re.search(r"firmware 0\.3 +build 51D0B0A2 +uid [0-9A-F]{24}", r.stdout), "info")
    with open(flash, "rb") as f:
        e2e.check(set(f.read()) == {0xFF}, "the new flash file is not erased")
    r = ahrs_cmd(a.ahrs, ["board", "read-calibration", LINK, dev, "--out", back])
    e2e.check(r.returncode == 1 and "has no calibration record" in r.stderr, "read, no record")
    r = ahrs_cmd(a.ahrs, ["run", LINK, dev, "--duration", 2, "--out", os.devnull])
    e2e.check(r.returncode == 2 and "has no calibration record" in r.stderr and
              "--calibration FILE" in r.stderr and "ahrs board write-calibration" in r.stderr,
              "ahrs run on a board without a record must name the choices")
    if not a.can:
        r = ahrs_cmd(a.ahrs, ["board", "set", LINK, dev, "--can", "on"])
        e2e.check(r.returncode == 1 and "the board refused CAN: state" in r.stderr, "refusal")

    # 2. Write, read back.
    r = ahrs_cmd(a.ahrs, ["board", "write-calibration", LINK, dev, "--calibration", cal])
    e2e.check(r.returncode == 0 and "identical" in r.stdout, "write-calibration")
    r = ahrs_cmd(a.ahrs, ["board", "read-calibration", LINK, dev, "--out", back])
    e2e.check(r.returncode == 0, "read-calibration")
    e2e.check(show(a.ahrs, cal) == show(a.ahrs, back), "the record read back differs")
    r = ahrs_cmd(a.ahrs, ["board", "info", LINK, dev])
    e2e.check("calibration record: valid" in r.stdout, "info after the write")
    e2e.check(board.stop() == 0, "board 1 did not stop cleanly")

    # 3. The board restarted on the same flash file.
    with open(flash, "rb") as f:
        e2e.check(set(f.read()) != {0xFF}, "the flash file holds no record after the write")
    board, dev = start_board(a, w, flash, "board2", ["--scenario", "still"])
    r = ahrs_cmd(a.ahrs, ["board", "read-calibration", LINK, dev, "--out", back2])
    e2e.check(r.returncode == 0, "read-calibration after the restart")
    e2e.check(show(a.ahrs, cal) == show(a.ahrs, back2), "the record changed across a restart")
    e2e.check(board.stop() == 0, "board 2 did not stop cleanly")

    # 4. ahrs run with no --calibration: the board's record.
    truth = os.path.join(w, "truth.csv")
    est = os.path.join(w, "est.csv")
    board, dev = start_board(a, w, flash, "board3", ["--scenario", "cart", "--truth", truth])
    host = e2e.Proc("host", [a.ahrs, "run", LINK, dev, "--out", est, "--format", "csv",
                             "--duration", RUN_S], w)
    rc = host.wait(RUN_S + 30)
    e2e.check(rc == 0, f"ahrs run exited with {rc}: {host.stderr_text()}")
    err = host.stderr_text()
    e2e.check(f"ahrs: calibration: the board's record on {dev} (CRC-32 0x" in err,
              "the log does not say where the calibration came from")
    e2e.check(f"| cal the board's record on {dev}" in err,
              "the status line does not say where the calibration came from")
    m = re.findall(r"\| lost (\d+)", err)
    # Serial: the frames that came during the command are decoded (held by the client), the port
    # is not flushed when the session opens it. CAN: the session's socket opens after the
    # command; its first frame starts the count, so nothing shows as lost either.
    e2e.check(m and int(m[-1]) <= 2, f"samples lost around the start-up command: {m}")
    board.stop()
    s = e2e.check_attitude(truth, est, test_serial_e2e.TOLERANCE_RMSE_DEG,
                           test_serial_e2e.TOLERANCE_MAX_DEG,
                           min_samples=int((RUN_S - 10) * 100))
    e2e.check(s["match"] == "counter", "checked-form output should carry the counter")

    # 5. The rate set over the channel; the host adopts it.
    baud = [] if a.can else ["--baud", 230400]
    board, dev = start_board(a, w, flash, "board4", ["--scenario", "still", *baud])
    r = ahrs_cmd(a.ahrs, ["board", "set", LINK, dev, *baud, "--rate", 200])
    e2e.check(r.returncode == 0 and "rate 200 Hz" in r.stdout, "set --rate 200")
    est200 = os.path.join(w, "est200.csv")
    r = ahrs_cmd(a.ahrs, ["run", LINK, dev, *baud, "--calibration", cal,
                          "--out", est200, "--format", "csv", "--duration", 6], timeout=40)
    e2e.check(r.returncode == 0, "ahrs run at 200 Hz")
    e2e.check("board reports a sample rate of 200 Hz" in r.stderr,
              "the host did not take the board's rate")
    import csv
    with open(est200, newline="") as f:
        t = [float(row["t"]) for row in csv.DictReader(f)]
    steps = [round(b - x, 4) for x, b in zip(t[-200:], t[-199:])]
    e2e.check(len(t) > 400 and set(steps) == {0.005}, f"output steps {sorted(set(steps))}")
    board.stop()

    if not a.can:
        check_failures(a, w, cal)
    e2e.log("PASS")


if __name__ == "__main__":
    main()

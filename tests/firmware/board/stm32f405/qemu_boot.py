#!/usr/bin/env python3
"""Boots the real STM32F405 image in QEMU (netduinoplus2: an STM32F405 board) and checks that
the firmware survives hardware that is not there.

QEMU models the USART, SysTick and a TIM2 that counts, but no RCC (the crystal never becomes
ready), no CCM, no CAN, no ADC behind SPI1 (reads return 0), and its TIM2 update interrupt does
not come at the programmed rate. So the image must: fall back to the internal oscillator
(clock_fallback = 1), notice that TIM2 does not deliver and tick from SysTick instead, count every
failed ADC burst as an SPI fault at the configured rate, keep sending its $GPSTS status once a
second, and never hang, fault or reset.

  qemu_boot.py --qemu qemu-system-arm --image ahrs-fw.elf [--seconds 5] [--min-status 4]
  qemu_boot.py ... --image ahrs-fw-faulttest.elf --fault-objdump arm-none-eabi-objdump
      the fault-injection image (AHRS_FW_TEST_FAULT_AFTER_MS): it runs, hits an undefined
      instruction, resets, and the second boot must report exactly that fault and run on.
  qemu_boot.py ... --image ahrs-fw-clockfallback.elf --clock-text "clock=hsi-pll ..."
      the forced clock fall-back (AHRS_FW_TEST_CLOCK_FALLBACK): the banner says exactly that
      (its longest line, 61 characters of text), and the status sentences keep coming.
Exit 0 on success; 1 with the reason and the captured output.
"""
import argparse
import os
import subprocess
import sys


def fail(msg, output=""):
    print(f"FAIL: {msg}")
    if output:
        print("---- QEMU output ----")
        print(output)
    sys.exit(1)


def checksum_ok(sentence):
    # "$BODY*HH": XOR of the bytes between '$' and '*'.
    if not sentence.startswith("$") or "*" not in sentence:
        return False
    body, _, hh = sentence[1:].partition("*")
    x = 0
    for ch in body.encode("ascii"):
        x ^= ch
    return len(hh) == 2 and hh.upper() == f"{x:02X}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--min-status", type=int, default=4)
    ap.add_argument("--fault", choices=("udf", "stack"), default="",
                    help="fault-injection image: expect one fault (udf: at its udf instruction, "
                         "found with --objdump; stack: a stack overflow into the guard region, "
                         "found with --nm), a reset, and a second boot that reports it")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--clock-text", default="",
                    help="the exact text of the clock banner line (default: any HSI fall-back "
                         "after hse-not-ready)")
    a = ap.parse_args()

    if not os.path.isfile(a.image):
        fail(f"firmware image not found: {a.image}\n"
             "  build it first: cmake --preset fw-release && cmake --build --preset fw-release\n"
             "  (or point -DAHRS_FIRMWARE_IMAGE=... at it)")
    if not (os.path.isfile(a.qemu) and os.access(a.qemu, os.X_OK)):
        fail(f"qemu-system-arm not found ({a.qemu}); install qemu-system-arm (scripts/setup)")

    # SIGKILL after the time: QEMU still running then is the expected outcome (rc 137 / -9).
    cmd = ["timeout", "-s", "KILL", str(a.seconds), a.qemu, "-M", "netduinoplus2", "-kernel",
           a.image, "-nographic", "-serial", "null", "-serial", "stdio", "-monitor", "none"]
    print("running:", " ".join(cmd))
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True)
    out = p.stdout.decode("ascii", errors="replace")
    err = p.stderr.decode("ascii", errors="replace")
    if p.returncode not in (137, -9):
        fail(f"QEMU ended by itself (rc {p.returncode}) instead of running until killed: "
             f"the firmware crashed or locked up\n{err}", out)

    # Whole lines only (the last one may be cut by the kill), split into boots at the banner.
    lines = out.split("\r\n")[:-1]
    boots = []
    for l in lines:
        if l.startswith("$GPTXT,") and ",ahrs-fw " in l:
            boots.append([])
        if not boots:
            fail(f"output before the boot banner: {l!r}", out)
        boots[-1].append(l)
    want_boots = 2 if a.fault else 1
    if len(boots) != want_boots:
        fail(f"expected {want_boots} boot(s), saw {len(boots)}"
             + (" (a reset loop?)" if len(boots) > want_boots else ""), out)

    if a.fault:
        first, _ = check_boot(boots[0], out, min_status=1, clock_text=a.clock_text)
        texts = boot_texts(boots[1], out)
        faults = [t for sev, t in texts if sev == "00" and t.startswith("last-fault ")]
        if len(faults) != 3:
            fail("the second boot does not report the fault record (3 'last-fault' lines)", out)
        fields = dict(kv.split("=") for t in faults for kv in t.split()[1:])
        if int(fields["ipsr"]) != 3:
            fail(f"fault ipsr={fields['ipsr']}, want 3 (HardFault)", out)
        if not int(fields["hfsr"], 16) & 0x4000_0000:
            fail(f"hfsr={fields['hfsr']}, want FORCED (bit 30)", out)
        if int(fields["count"]) != 1:
            fail(f"fault count={fields['count']}, want 1", out)
        what = (check_udf_fault if a.fault == "udf" else check_stack_fault)(a, fields, out)
        second, _ = check_boot(boots[1], out, min_status=a.min_status, faulted=True,
                               clock_text=a.clock_text)
        print(f"PASS: boot 1 ran {first} status sentences, then {what}, reset; boot 2 reported "
              f"it (ipsr=3 cfsr={fields['cfsr']}) and ran {second} status sentences")
    else:
        n, rows = check_boot(boots[0], out, min_status=a.min_status, clock_text=a.clock_text)
        print(f"PASS: {n} status sentences, clock_fallback=1, spi_faults "
              f"{rows[0]['spi_faults']} -> {rows[-1]['spi_faults']} at {rows[-1]['rate']} Hz, "
              f"no reset, no fault")
    print("---- QEMU output (first lines) ----")
    print("\n".join(lines[:10]))


def check_udf_fault(a, fields, out):
    """The image executes `udf` on its first boot: the record must point at exactly it."""
    dis = subprocess.run([a.objdump, "-d", a.image], capture_output=True, text=True,
                         check=True).stdout
    udf = [int(l.split(":")[0], 16) for l in dis.splitlines() if "\tudf\t" in l]
    if len(udf) != 1:
        fail(f"expected one udf instruction in {a.image}, found {len(udf)}")
    if int(fields["pc"], 16) != udf[0]:
        fail(f"fault pc={fields['pc']}, want the udf at 0x{udf[0]:08x}", out)
    if int(fields["cfsr"], 16) != 0x0001_0000:
        fail(f"cfsr={fields['cfsr']}, want UNDEFINSTR (0x00010000)", out)
    if fields["stack"] != "ok":
        fail(f"stack={fields['stack']} after a udf, want ok", out)
    return f"faulted at the udf (pc=0x{udf[0]:08x})"


def check_stack_fault(a, fields, out):
    """The image recurses without bound on its first boot: the stack runs into the MPU guard
    region. The record must say so: a data access violation (DACCVIOL) with a valid fault
    address (MMARVALID) inside the guard, the frame that could not be stacked below the stack
    limit, hence no pc/lr, and stack=overflow."""
    syms = subprocess.run([a.nm, a.image], capture_output=True, text=True, check=True).stdout
    addr = {l.split()[-1]: int(l.split()[0], 16) for l in syms.splitlines() if len(l.split()) == 3}
    guard, limit = addr["ahrs_stack_guard"], addr["ahrs_stack_limit"]
    cfsr = int(fields["cfsr"], 16)
    if cfsr & 0x82 != 0x82:
        fail(f"cfsr={fields['cfsr']}, want DACCVIOL (0x02) and MMARVALID (0x80)", out)
    if not guard <= int(fields["addr"], 16) < limit:
        fail(f"fault address {fields['addr']} outside the guard 0x{guard:08x}..0x{limit:08x}",
             out)
    if int(fields["sp"], 16) >= limit or fields["stack"] != "overflow":
        fail(f"sp={fields['sp']} stack={fields['stack']}: want the frame below the stack "
             f"limit 0x{limit:08x} and stack=overflow", out)
    if int(fields["pc"], 16) != 0 or int(fields["lr"], 16) != 0:
        fail("pc/lr read from a frame that could not be stacked", out)
    return (f"overflowed its stack into the guard (address {fields['addr']}, "
            f"guard 0x{guard:08x}..0x{limit:08x})")


def boot_texts(lines, out):
    """Boot messages: NMEA text sentences "$GPTXT,01,01,<severity>,<text>*hh"."""
    texts = []
    for l in lines:
        if l.startswith("$GPTXT,"):
            if not checksum_ok(l):
                fail(f"bad checksum: {l!r}", out)
            f = l[1:l.index("*")].split(",")
            if len(f) != 5:
                fail(f"TXT sentence with {len(f)} fields, want 5: {l!r}", out)
            texts.append((f[3], f[4]))
    return texts


BANNER = ("ahrs-fw ", "clock=", "tick=", "spi_hz=", "cal=")  # the lines every boot prints, in order


STATUS_FIELDS = ("uptime", "samples", "uart_dropped", "spi_faults", "version", "wdg", "rate",
                 "cal", "clock_fallback", "sample_gap", "can_state", "can_dropped",
                 "can_tx_aborted", "can_bus_off", "can_rx_overruns", "rx_bytes", "rx_overruns")


def status_fields(sentence, out):
    """The fields of a $GPSTS sentence (board_status.hpp), by name; the version stays text."""
    f = sentence[len("$GPSTS,"):sentence.index("*")].split(",")
    if len(f) != len(STATUS_FIELDS):
        fail(f"status sentence with {len(f)} fields, want {len(STATUS_FIELDS)}: {sentence!r}",
             out)
    return {k: (v if k == "version" else int(v)) for k, v in zip(STATUS_FIELDS, f)}


def check_boot(lines, out, min_status, faulted=False, clock_text=""):
    """Checks one boot's output; returns its number of status sentences and their fields."""
    texts = boot_texts(lines, out)
    starts = [next((i for i, (_, t) in enumerate(texts) if t.startswith(b)), None)
              for b in BANNER]
    if None in starts or starts != sorted(starts):
        fail(f"incomplete boot banner: want lines starting {BANNER} in this order", out)
    if clock_text:
        if not any(sev == "01" and t == clock_text for sev, t in texts):
            fail(f"no warning {clock_text!r}", out)
    elif not any(sev == "01" and "clock=hsi" in t and "fallback=1" in t and
                 "fault=hse-not-ready" in t for sev, t in texts):
        fail("no warning that the clock fell back to the internal oscillator", out)
    if not faulted and any(t.startswith("last-fault") for _, t in texts):
        fail("the firmware reports a fault record", out)
    if not any("start=ok" in t for _, t in texts):
        fail("no 'start=ok' message: App::start() failed", out)

    status = [l for l in lines if l.startswith("$GPSTS,")]
    if len(status) < min_status:
        fail(f"only {len(status)} status sentences in a boot (want >= {min_status})", out)
    if len(status) > 1 and not any(sev == "01" and t.startswith("tick=systick fallback=")
                                   for sev, t in texts):
        fail("TIM2 does not deliver in QEMU, but the image did not report the SysTick fall-back",
             out)
    rows = []
    for s in status:
        if not checksum_ok(s):
            fail(f"bad checksum: {s!r}", out)
        rows.append(status_fields(s, out))
    if rows and rows[0]["uptime"] != 1:
        fail(f"the first status of a boot says uptime {rows[0]['uptime']}, want 1", out)
    for r in rows:
        if r["clock_fallback"] != 1:
            fail("clock_fallback is not 1 although QEMU has no crystal", out)
        if r["samples"] != 0:
            fail("samples counted although no ADC answers in QEMU", out)
    # Skip the first sentence (it covers the switch from TIM2 to SysTick).
    for prev, cur in zip(rows[1:], rows[2:]):
        if cur["uptime"] != prev["uptime"] + 1:
            fail(f"uptime went {prev['uptime']} -> {cur['uptime']}, want +1 per status", out)
        delta = cur["spi_faults"] - prev["spi_faults"]
        rate = cur["rate"]
        if not 0.9 * rate <= delta <= 1.1 * rate:
            fail(f"spi_faults rose by {delta} in one status period, want ~{rate} (one per tick)",
                 out)
    if any(l.startswith("$GPADC") for l in lines):
        fail("sample frames sent although every ADC burst failed", out)
    return len(status), rows


if __name__ == "__main__":
    main()

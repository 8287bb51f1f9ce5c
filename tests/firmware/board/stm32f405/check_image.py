#!/usr/bin/env python3
"""Checks the cross-built STM32F405 image (build/fw-release): it exists with its .bin/.hex/.map
and size report, it starts with a valid vector table, it contains no heap (malloc, free, _sbrk,
operator new), and it fits the budget (flash and RAM, from the linker's section sizes).

  check_image.py --image ahrs-fw.elf --nm arm-none-eabi-nm --size arm-none-eabi-size
                 [--max-flash 32768] [--max-ram 8192]
Exit 0 on success; 1 with a message naming the failed check.
"""
import argparse
import os
import re
import struct
import subprocess
import sys

FLASH_START, FLASH_END = 0x0800_0000, 0x0800_C000  # sectors 0-2 (sector 3: calibration)
SRAM_START, SRAM_END = 0x2000_0000, 0x2002_0000
HEAP_SYMBOLS = re.compile(r"^(malloc|_malloc_r|free|_free_r|realloc|_realloc_r|calloc|_sbrk|_sbrk_r"
                          r"|_Znwj|_Znaj|_Znwm|_Znam|__cxa_throw)$")


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--image", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--size", required=True)
    ap.add_argument("--max-flash", type=int, default=32768)
    ap.add_argument("--max-ram", type=int, default=8192)
    a = ap.parse_args()

    if not os.path.isfile(a.image):
        fail(f"firmware image not found: {a.image}\n"
             "  build it first: cmake --preset fw-release && cmake --build --preset fw-release\n"
             "  (or point -DAHRS_FIRMWARE_IMAGE=... at it)")
    stem = a.image[:-4] if a.image.endswith(".elf") else a.image
    for ext in (".bin", ".hex", ".map", ".size.txt"):
        if not os.path.isfile(stem + ext):
            fail(f"{stem + ext} missing: firmware_executable() must produce it on every build")

    # Vector table: word 0 the initial SP inside SRAM, word 1 the reset handler in flash (Thumb).
    with open(stem + ".bin", "rb") as f:
        sp, reset = struct.unpack("<II", f.read(8))
    if not SRAM_START < sp <= SRAM_END or sp % 8 != 0:
        fail(f"initial stack pointer 0x{sp:08x} is not an 8-aligned SRAM address")
    if not (FLASH_START <= reset < FLASH_END and reset & 1):
        fail(f"reset vector 0x{reset:08x} is not a Thumb address in flash sectors 0-2")
    print(f"vector table: sp=0x{sp:08x} reset=0x{reset:08x}")

    syms = subprocess.run([a.nm, a.image], capture_output=True, text=True, check=True).stdout
    names = [line.split()[-1] for line in syms.splitlines() if line.strip()]
    heap = sorted(n for n in names if HEAP_SYMBOLS.match(n))
    if heap:
        fail(f"heap or exception symbols in the image: {', '.join(heap)}")
    if "ahrs_reset_handler" not in names or "ahrs_vector_table" not in names:
        fail("ahrs_reset_handler / ahrs_vector_table missing: not our start-up code?")
    print(f"no heap: none of malloc/free/_sbrk/operator new among {len(names)} symbols")

    out = subprocess.run([a.size, "-A", "-d", a.image], capture_output=True, text=True,
                         check=True).stdout
    flash = ram = 0
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)", line)
        if not m:
            continue
        name, size, addr = m.group(1), int(m.group(2)), int(m.group(3))
        if FLASH_START <= addr < 0x0810_0000:
            flash += size
        elif SRAM_START <= addr < SRAM_END:
            ram += size
            if name == ".data":
                flash += size
        elif 0x1000_0000 <= addr < 0x1001_0000:
            ram += size
    print(f"flash {flash} bytes (budget {a.max_flash}), RAM incl. stack {ram} bytes "
          f"(budget {a.max_ram})")
    if flash > a.max_flash:
        fail(f"flash use {flash} exceeds the budget of {a.max_flash} bytes")
    if ram > a.max_ram:
        fail(f"RAM use {ram} exceeds the budget of {a.max_ram} bytes")
    print("PASS")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Independent golden vectors for test_calibration.cpp (CalibrationGolden): the scale mantissa and
shift of calibration.hpp computed with exact rational arithmetic (Python Fractions, pi from
Machin's formula to 60 digits), rounded half up to 31 significant bits. The C++ code computes
them with truncating 64-bit integer steps; away from a rounding tie both must agree bit for bit.
Prints C++ initialisers: /usr/bin/python3 tests/common/calibration/golden_params.py"""
from fractions import Fraction


def machin_pi(digits=60):
    one = 10 ** digits

    def arctan_inv(x):
        s = t = one // x
        x2, n, sign = x * x, 1, -1
        while t:
            t //= x2
            n += 2
            s += sign * (t // n)
            sign = -sign
        return s

    return Fraction(4 * (4 * arctan_inv(5) - arctan_inv(239)), one)


PI = machin_pi()


def mant_shift(scale_lsb_per_null_lsb):
    # scale = m * 2^-s with m in [2^30, 2^31), m rounded half up.
    x = scale_lsb_per_null_lsb
    s = 0
    while x * 2 ** s < 2 ** 30:
        s += 1
    while x * 2 ** s >= 2 ** 31:
        s -= 1
    m = x * 2 ** s
    r = int(m + Fraction(1, 2))
    if r == 2 ** 31:
        r //= 2
        s -= 1
    return r, s


def range_channel(mx, mn, ref_micro):
    # 2 * ref / span per code, * 2^20 / 2^15
    return mant_shift(Fraction(2 * ref_micro, 10 ** 6 * (mx - mn)) * 2 ** 5)


def gyro_channel(s_nv):
    # 5000 mV / 65536 / (S_nv * 1e-6 mV) * pi / 180 per code, * 2^20 / 2^15
    return mant_shift(Fraction(5 * 10 ** 9, s_nv) / 65536 * PI / 180 * 2 ** 5)


RANGE = [(40000, 24000, 9810000), (0x9298, 0x6C00, 9810000), (36000, 30000, 600000),
         (32768, 32767, 9810000), (65535, 0, 9810000), (65535, 0, 2047999999), (1, 0, 1),
         (50001, 14000, 9806650), (40275, 23925, 9810000), (12345, 2345, 123456789)]
GYRO = [1, 3, 670000, 700000, 12500000, 666667, 2000000, 1000000000, 4294967295]

if __name__ == "__main__":
    for mx, mn, ref in RANGE:
        m, s = range_channel(mx, mn, ref)
        print(f"      {{{mx}, {mn}, {ref}u, {m}, {s}}},")
    print()
    for sn in GYRO:
        m, s = gyro_channel(sn)
        print(f"      {{{sn}u, {m}, {s}}},")


def digest(null_q15, m, s):
    """CRC-32 (zlib) of the 65536 int32 little-endian outputs of eq. (1) for one channel."""
    import struct
    import zlib
    out = bytearray()
    lim = 2 ** 31 - 1
    for code in range(65536):
        d = (code << 15) - null_q15
        v = (d * m + (1 << (s - 1))) >> s
        out += struct.pack("<i", max(-lim, min(lim, v)))
    return zlib.crc32(bytes(out))


if __name__ == "__main__":
    print()
    for mx, mn, ref in [(40000, 24000, 9810000), (36000, 30000, 600000), (32768, 32767, 9810000)]:
        m, s = range_channel(mx, mn, ref)
        print(f"      {{{mx}, {mn}, {ref}u, 0x{digest((mx + mn) << 14, m, s):08X}u}},")
    m, s = gyro_channel(670000)
    print(f"      gyro 670000 nominal null: 0x{digest(32768 << 15, m, s):08X}u")


def sparse_digest(null_q15, m, s):
    """As digest() over the codes 0, 257, ..., 65535 only (the compile-time check in
    common/src/calibration.cpp)."""
    import struct
    import zlib
    out = bytearray()
    lim = 2 ** 31 - 1
    for code in range(0, 65536, 257):
        d = (code << 15) - null_q15
        v = (d * m + (1 << (s - 1))) >> s
        out += struct.pack("<i", max(-lim, min(lim, v)))
    return zlib.crc32(bytes(out))


if __name__ == "__main__":
    print()
    m, s = range_channel(40000, 24000, 9810000)
    print(f"      sparse accel 40000/24000: 0x{sparse_digest(32000 << 15, m, s):08X}u")
    m, s = range_channel(32768, 32767, 9810000)
    print(f"      sparse accel 32768/32767: 0x{sparse_digest((32768 + 32767) << 14, m, s):08X}u")
    m, s = gyro_channel(670000)
    print(f"      sparse gyro 670000: 0x{sparse_digest(32768 << 15, m, s):08X}u")

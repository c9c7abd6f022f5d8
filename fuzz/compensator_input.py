#!/usr/bin/env python3
"""Writes a `compensator_analyze` input for a custom compensator C = fnum/fden, H = hnum/hden
(ascending coefficients), in the encoding of `flexarm_fuzz::Bytes`: per polynomial a length
byte, then per coefficient the tag byte 3 and the f64's 8 little-endian bytes (exact).

    python3 compensator_input.py FILE 'FNUM' 'FDEN' 'HNUM' 'HDEN'
    python3 compensator_input.py seeds/compensator_analyze/double-lead '1' '1' '1,0.4,0.04' '1'
    python3 compensator_input.py --decode FILE...    # what an input means (any encoding)
"""
import struct
import sys


def encode(polys):
    out = bytearray()
    for p in polys:
        out.append(len(p))
        for c in p:
            out.append(3)
            out += struct.pack("<d", c)
    return bytes(out)


MAX_COEFFICIENTS = 6  # flexarm_fuzz::MAX_COEFFICIENTS


def decode(data):
    """The four polynomials `flexarm_fuzz::Bytes` reads from `data` (zeros past the end)."""
    data = iter(data)

    def byte():
        return next(data, 0)

    def coefficient():
        tag = byte()
        sign = -1.0 if tag & 0x80 else 1.0
        kind = tag & 3
        if kind == 0:
            return 0.0
        if kind == 1:
            return sign * (byte() & 0x7F)
        if kind == 2:
            m = max(byte(), 1)
            e = int.from_bytes(bytes([byte(), byte()]), "little") % 651 - 340
            return sign * float(f"{m}e{e}")
        return struct.unpack("<d", bytes(byte() for _ in range(8)))[0]

    polys = []
    for _ in range(4):
        n = byte() % (MAX_COEFFICIENTS + 1)
        polys.append([coefficient() for _ in range(n)])
    return polys


if __name__ == "__main__":
    if sys.argv[1] == "--decode":
        for path in sys.argv[2:]:
            fn, fd, hn, hd = decode(open(path, "rb").read())
            print(f"{path}: forward_num = {fn!r}, forward_den = {fd!r}, "
                  f"feedback_num = {hn!r}, feedback_den = {hd!r}")
        sys.exit(0)
    path, *polys = sys.argv[1:]
    assert len(polys) == 4, __doc__
    with open(path, "wb") as f:
        f.write(encode([[float(c) for c in p.split(",")] if p else [] for p in polys]))

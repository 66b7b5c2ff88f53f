#!/usr/bin/env python3
"""Writes the seed corpora of the binary fuzz targets (tests/fuzz/seeds/<target>/): a few small,
hand-shaped byte strings per target that decode (fuzz_input.hpp) into plausible operation
sequences, plus a deterministic pseudo-random one. The CSV seeds are written by hand."""
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
NORMAL = 200  # a selector byte >= 13: "centre + unit * scale"


def real(u=0x8000):
    """A double near its centre: selector then a 16-bit unit (0x8000 = exactly the centre)."""
    return bytes([NORMAL, u & 0xFF, u >> 8])


def write(target, name, data):
    d = os.path.join(HERE, "seeds", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def estimator_seeds(target):
    t0 = real()
    meas = real() * 6 + b"\x00" + real() * 3 + b"\x01" + real() * 3 + b"\x01"
    esc = bytes([0, 8]) + real() * 4 + real() + meas  # op 0, time sel 8 (100 Hz)
    wrench = bytes([2, 8]) + real() * 4 + b"\x01" + meas
    norm = bytes([3, 8]) + real() * 5 + b"\x00" + meas
    burst = bytes([5, 40, 0])
    write(target, "hover_esc", t0 + burst + esc * 8)
    write(target, "wrench_then_norm", t0 + burst + wrench * 4 + norm * 4)
    write(target, "clock_faults", t0 + burst + bytes([7, 12]) + bytes([0, 0]) + real() * 5 + meas
          + bytes([6, 2, 3, 0]) + real() + burst + bytes([4]) + burst)
    write(target, "nan_fields", t0 + burst + bytes([6, 8, 0, 0, 0]) + bytes([6, 8, 7, 0, 1]) + burst)
    rnd = random.Random(15)
    write(target, "random", bytes(rnd.randrange(256) for _ in range(400)))


def mpc_seeds(target):
    rnd = random.Random(16)
    state = real() * 13
    ref = real() * 13
    call = b"\x00" + state + ref + b"\x01" + real() * 3 + real() * 2
    write(target, "hover", call * 4)
    write(target, "step", call + b"\x00" + state + real(0xC000) * 3 + real() * 10 + b"\x00" + real() * 5)
    write(target, "random", bytes(rnd.randrange(256) for _ in range(300)))


def generic_seeds(target, seed, n):
    rnd = random.Random(seed)
    write(target, "normal", bytes([NORMAL if i % 3 == 0 else rnd.randrange(256) for i in range(n)]))
    write(target, "random", bytes(rnd.randrange(256) for _ in range(n)))
    write(target, "small", bytes([1, 2, 3, 4] + [NORMAL, 0, 0x80] * 20))


if __name__ == "__main__":
    estimator_seeds("ekf_front_end")
    estimator_seeds("ukf_front_end")
    mpc_seeds("mpc_controller")
    generic_seeds("qp", 17, 600)
    generic_seeds("guidance", 18, 300)

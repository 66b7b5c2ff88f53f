#!/usr/bin/env python3
"""Writes the seed corpora of the binary fuzz targets (tests/fuzz/seeds/<target>/): a few small,
hand-shaped byte strings per target that decode (fuzz_input.hpp) into plausible operation
sequences, plus a deterministic pseudo-random one. The CSV seeds are written by hand."""
import os
import random
import struct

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


def ulog_message(kind, payload):
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def ulog_seeds(target):
    """Small PX4-like logs: header, flag bits, formats (one nested), info, a parameter, two
    instances of a topic, data, a dropout, a sync marker; and the same cut short."""
    head = bytes([0x55, 0x4C, 0x6F, 0x67, 0x01, 0x12, 0x35, 0x01]) + struct.pack("<Q", 0)
    flags = ulog_message("B", bytes(40))
    key = b"char[3] sys_name"
    info = ulog_message("I", bytes([len(key)]) + key + b"PX4")
    pkey = b"float MPC_THR_HOVER"
    param = ulog_message("P", bytes([len(pkey)]) + pkey + struct.pack("<f", 0.5))
    fmts = [b"vehicle_local_position:uint64_t timestamp;float x;float y;float z;float vx;float vy;float vz;",
            b"vehicle_attitude:uint64_t timestamp;float[4] q;",
            b"vehicle_angular_velocity:uint64_t timestamp;float[3] xyz;",
            b"actuator_motors:uint64_t timestamp;float[4] control;",
            b"battery_status:uint64_t timestamp;float voltage_v;",
            b"esc_report:uint64_t timestamp;int32_t esc_rpm;",
            b"esc_status:uint64_t timestamp;esc_report[2] esc;"]
    defs = b"".join(ulog_message("F", f) for f in fmts)
    names = [b"vehicle_local_position", b"vehicle_attitude", b"vehicle_angular_velocity", b"actuator_motors",
             b"battery_status", b"esc_status"]
    subs = b"".join(ulog_message("A", struct.pack("<BH", 0, i) + n) for i, n in enumerate(names))
    subs += ulog_message("A", struct.pack("<BH", 1, 6) + b"battery_status")
    data = b""
    for k in range(4):
        t = struct.pack("<Q", 10000 * k)
        data += ulog_message("D", struct.pack("<H", 4) + t + struct.pack("<f", 12.0))
        data += ulog_message("D", struct.pack("<H", 3) + t + struct.pack("<4f", 0.5, 0.5, 0.5, 0.5))
        data += ulog_message("D", struct.pack("<H", 1) + t + struct.pack("<4f", 1, 0, 0, 0))
        data += ulog_message("D", struct.pack("<H", 2) + t + struct.pack("<3f", 0, 0, 0))
        data += ulog_message("D", struct.pack("<H", 0) + t + struct.pack("<6f", 0, 0, -1, 0, 0, 0))
    data += ulog_message("O", struct.pack("<H", 20))
    data += ulog_message("D", struct.pack("<H", 5) + struct.pack("<Q", 1) + struct.pack("<QiQi", 1, 5, 2, 6))
    data += ulog_message("S", bytes([0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12]))
    log = head + flags + info + param + defs + subs + data
    write(target, "px4_like", log)
    write(target, "truncated", log[:-5])
    write(target, "header_only", head + flags)


if __name__ == "__main__":
    ulog_seeds("ulog")
    estimator_seeds("ekf_front_end")
    estimator_seeds("ukf_front_end")
    mpc_seeds("mpc_controller")
    generic_seeds("qp", 17, 600)
    generic_seeds("guidance", 18, 300)

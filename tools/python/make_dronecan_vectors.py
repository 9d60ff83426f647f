#!/usr/bin/env python3
"""Reference vectors for lqdg's DroneCAN code (include/lqdg/dronecan/), made with the
independent Python implementation on PyPI (`dronecan`, pinned in make-dronecan-vectors.sh).

Writes tests/data/dronecan_vectors.json with
  types       ID, signature, CRC seed and largest payload of every data type we use
  crc         CRC-16-CCITT-FALSE of random bytes from random seeds (dronecan.dsdl.common)
  f32_to_f16  float32 bits -> float16 bits: the raw conversion (f16_from_f32), and the
              saturated and truncated float16 casts, for random, tie, subnormal, overflow
              and special values
  f16_to_f32  float16 bits -> the float32 the reference decodes
  transfers   random messages of every type with random priorities, node IDs and transfer
              IDs: the fields we give the reference, the frames its Transfer.to_frames()
              makes, and the fields its TransferManager + Transfer.from_frames() decode from
              those frames

The C++ tests (tests/dronecan/test_messages.cpp; also test_receiver.cpp, test_bits.cpp and
test_crc.cpp) check both directions against this file: our encoder must produce the same
frames bit for bit, and our receiver and decoders the same fields.
Floats are carried as float32 bit patterns so NaN, infinities and signed zeros survive JSON.
Deterministic for a given --seed.
"""

import argparse
import json
import math
import platform
import random
import struct
import sys
from importlib.metadata import version

import dronecan
from dronecan.dsdl import ArrayType, PrimitiveType
from dronecan.dsdl.common import crc16_from_bytes
from dronecan.transport import (Frame, PrimitiveValue, Transfer, TransferManager,
                                f16_from_f32, f32_from_f16)

T = dronecan.TYPENAMES
RAW = "uavcan.equipment.esc.RawCommand"
STATUS = "uavcan.equipment.esc.Status"
SOLUTION = "uavcan.equipment.ahrs.Solution"
NODESTATUS = "uavcan.protocol.NodeStatus"
GETNODEINFO = "uavcan.protocol.GetNodeInfo"

NODE_NAME_CHARS = "abcdefghijklmnopqrstuvwxyz0123456789.-_"


# ---------------------------------------------------------------------------------------------
# float32 helpers

def f32_from_bits(b):
    return struct.unpack("<f", struct.pack("<I", b & 0xFFFFFFFF))[0]


def bits_from_f32(v):
    return struct.unpack("<I", struct.pack("<f", v))[0]


def to_f32_bits(x):
    """The float32 nearest to x (x must be within float32 range or inf/nan)."""
    return bits_from_f32(x)


def f16_value(h):
    return f32_from_f16(h)


def random_f16_finite(rng):
    while True:
        h = rng.randrange(0, 0x10000)
        if (h & 0x7C00) != 0x7C00:
            return h


def f16_ulp(h):
    e = (h >> 10) & 0x1F
    return 2.0 ** -24 if e == 0 else 2.0 ** (e - 25)


SPECIAL_F32 = [
    0.0, -0.0, math.inf, -math.inf, math.nan, -math.nan,
    65504.0, -65504.0, 65505.0, 65519.0, 65519.99609375, 65520.0, -65520.0, 65536.0, 1e6,
    3.4028234663852886e38, -3.4028234663852886e38,
    2.0 ** -14, 2.0 ** -14 * (1 - 2.0 ** -11), 2.0 ** -24, 2.0 ** -25, -2.0 ** -25,
    2.0 ** -25 * (1 + 2.0 ** -20), 2.0 ** -26, 1.5 * 2.0 ** -24, 2.5 * 2.0 ** -24,
    1e-30, 1.401298464324817e-45, 1.17549435e-38,
    1.91845703125, -1.91845703125, 1.0, -1.0, 0.70710678, 9.81, -9.81, 300.0, 16.8, 12.5,
]
SPECIAL_BITS = [0x7F800001, 0xFF800001, 0x7FC00000, 0xFFC00000, 0x7FFFFFFF, 0x00000001,
                0x807FFFFF, 0x00800000, 0x33000000, 0x33000001, 0x337FFFFF, 0x38800000,
                0x387FE000, 0x477FE000, 0x477FEFFF, 0x477FF000, 0x477FF001]


def random_f32_bits(rng, kind=None):
    kind = kind or rng.choice(["unit", "wide", "tie", "tie", "special", "bits", "f16", "small"])
    if kind == "unit":
        return to_f32_bits(rng.uniform(-1.2, 1.2))
    if kind == "wide":
        return to_f32_bits(rng.choice([-1, 1]) * 10.0 ** rng.uniform(-9, 5.3))
    if kind == "small":  # around the float16 subnormal range
        return to_f32_bits(rng.choice([-1, 1]) * 2.0 ** rng.uniform(-27, -13))
    if kind == "tie":  # exactly half-way between two float16 values
        h = random_f16_finite(rng)
        v = abs(f16_value(h)) + f16_ulp(h) / 2
        return to_f32_bits(math.copysign(v, -1.0 if h & 0x8000 else 1.0))
    if kind == "f16":  # exactly a float16
        return to_f32_bits(f16_value(random_f16_finite(rng)))
    if kind == "special":
        if rng.random() < 0.3:
            return rng.choice(SPECIAL_BITS)
        return to_f32_bits(rng.choice(SPECIAL_F32))
    return rng.randrange(0, 2 ** 32)  # "bits": anything, NaN payloads included


def f16_cast_bits(value, cast_mode):
    pv = PrimitiveValue(PrimitiveType(PrimitiveType.KIND_FLOAT, 16, cast_mode))
    pv.value = value
    return int(pv._bits, 2)


def make_f16_vectors(rng, n_random):
    inputs = [to_f32_bits(x) for x in SPECIAL_F32] + SPECIAL_BITS
    inputs += [random_f32_bits(rng) for _ in range(n_random)]
    to_f16 = []
    for b in inputs:
        v = f32_from_bits(b)
        to_f16.append([b, f16_from_f32(v),
                       f16_cast_bits(v, PrimitiveType.CAST_MODE_SATURATED),
                       f16_cast_bits(v, PrimitiveType.CAST_MODE_TRUNCATED)])
    # float16 -> float32: every exponent, the edges of every binade, and random ones
    hs = set()
    for e in range(32):
        for m in (0, 1, 2, 0x1FF, 0x200, 0x3FE, 0x3FF):
            hs.add((e << 10) | m)
            hs.add(0x8000 | (e << 10) | m)
    while len(hs) < 2048:
        hs.add(rng.randrange(0, 0x10000))
    from_f16 = []
    for h in sorted(hs):
        v = f32_from_f16(h)
        from_f16.append([h, bits_from_f32(v)])
    return to_f16, from_f16


# ---------------------------------------------------------------------------------------------
# messages

def gen_raw_command(rng):
    n = rng.choice([4, 4, 4, rng.randint(0, 20), rng.randint(0, 20), 20, 0, 1])
    cmd = []
    for _ in range(n):
        r = rng.random()
        if r < 0.6:
            cmd.append(rng.randint(0, 8191))
        elif r < 0.8:
            cmd.append(rng.randint(-8192, 8191))
        elif r < 0.9:
            cmd.append(rng.choice([-8192, 8191, 0, -1, 1, 8192, -8193]))
        else:
            cmd.append(rng.randint(-40000, 40000))  # saturated to int14
    inp = {"cmd": cmd}
    return dronecan.uavcan.equipment.esc.RawCommand(cmd=cmd), inp


def gen_esc_status(rng):
    realistic = rng.random() < 0.5
    inp = {
        "error_count": rng.choice([0, rng.randint(0, 100), rng.randrange(0, 2 ** 32), 2 ** 32 - 1]),
        "voltage": to_f32_bits(rng.uniform(10, 26)) if realistic else random_f32_bits(rng),
        "current": to_f32_bits(rng.uniform(-5, 40)) if realistic else random_f32_bits(rng),
        "temperature": to_f32_bits(rng.uniform(280, 360)) if realistic else random_f32_bits(rng),
        "rpm": rng.choice([rng.randint(0, 30000), rng.randint(-131072, 131071),
                           rng.randint(-300000, 300000), 131071, -131072, 131072]),
        "power_rating_pct": rng.choice([rng.randint(0, 100), rng.randint(0, 255), 127, 128]),
        "esc_index": rng.choice([0, 1, 2, 3, rng.randint(0, 31), rng.randint(0, 255)]),
    }
    msg = dronecan.uavcan.equipment.esc.Status(
        error_count=inp["error_count"], voltage=f32_from_bits(inp["voltage"]),
        current=f32_from_bits(inp["current"]), temperature=f32_from_bits(inp["temperature"]),
        rpm=inp["rpm"], power_rating_pct=inp["power_rating_pct"], esc_index=inp["esc_index"])
    return msg, inp


def random_unit_quaternion(rng):
    while True:
        q = [rng.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(c * c for c in q))
        if n > 1e-6:
            return [c / n for c in q]


def gen_solution(rng):
    realistic = rng.random() < 0.6
    usec = rng.choice([rng.randrange(0, 2 ** 56), rng.randrange(0, 2 ** 64), 0, 2 ** 56 - 1,
                       2 ** 56, 123456789])
    if realistic:
        q = [to_f32_bits(c) for c in random_unit_quaternion(rng)]
        w = [to_f32_bits(rng.uniform(-5, 5)) for _ in range(3)]
        a = [to_f32_bits(rng.uniform(-20, 20)) for _ in range(3)]
    else:
        q = [random_f32_bits(rng) for _ in range(4)]
        w = [random_f32_bits(rng) for _ in range(3)]
        a = [random_f32_bits(rng) for _ in range(3)]

    def cov():
        n = rng.choice([0, 0, 0, 1, 3, 6, 9, rng.randint(0, 9)])
        return [to_f32_bits(rng.uniform(0, 0.1)) if realistic else random_f32_bits(rng)
                for _ in range(n)]

    inp = {"timestamp_usec": usec, "orientation_xyzw": q, "orientation_covariance": cov(),
           "angular_velocity": w, "angular_velocity_covariance": cov(),
           "linear_acceleration": a, "linear_acceleration_covariance": cov()}
    fl = lambda bits: [f32_from_bits(b) for b in bits]  # noqa: E731
    msg = dronecan.uavcan.equipment.ahrs.Solution(
        timestamp=T["uavcan.Timestamp"](usec=usec),
        orientation_xyzw=fl(q), orientation_covariance=fl(inp["orientation_covariance"]),
        angular_velocity=fl(w), angular_velocity_covariance=fl(inp["angular_velocity_covariance"]),
        linear_acceleration=fl(a),
        linear_acceleration_covariance=fl(inp["linear_acceleration_covariance"]))
    return msg, inp


def gen_node_status_fields(rng):
    return {
        "uptime_sec": rng.choice([rng.randint(0, 100000), rng.randrange(0, 2 ** 32), 2 ** 32 - 1]),
        "health": rng.choice([0, 0, 1, 2, 3, rng.randint(0, 7)]),
        "mode": rng.choice([0, 0, 1, 2, 3, 7, rng.randint(0, 15)]),
        "sub_mode": rng.choice([0, 0, rng.randint(0, 7), rng.randint(0, 15)]),
        "vendor_specific_status_code": rng.randrange(0, 2 ** 16),
    }


def make_node_status(f):
    return dronecan.uavcan.protocol.NodeStatus(**f)


def gen_node_status(rng):
    f = gen_node_status_fields(rng)
    return make_node_status(f), f


def gen_get_node_info_response(rng):
    st = gen_node_status_fields(rng)
    name_len = rng.choice([1, rng.randint(1, 30), rng.randint(1, 80), 80])
    name = "".join(rng.choice(NODE_NAME_CHARS) for _ in range(name_len))
    coa_len = rng.choice([0, 0, 0, rng.randint(0, 32), rng.randint(0, 255), 255])
    inp = {
        "status": st,
        "software_version": {"major": rng.randint(0, 255), "minor": rng.randint(0, 255),
                             "optional_field_flags": rng.randint(0, 3),
                             "vcs_commit": rng.randrange(0, 2 ** 32),
                             "image_crc": rng.randrange(0, 2 ** 64)},
        "hardware_version": {"major": rng.randint(0, 255), "minor": rng.randint(0, 255),
                             "unique_id": bytes(rng.randrange(256) for _ in range(16)).hex(),
                             "certificate_of_authenticity":
                                 bytes(rng.randrange(256) for _ in range(coa_len)).hex()},
        "name": name,
    }
    hv = inp["hardware_version"]
    msg = dronecan.uavcan.protocol.GetNodeInfo.Response(
        status=make_node_status(st),
        software_version=dronecan.uavcan.protocol.SoftwareVersion(**inp["software_version"]),
        hardware_version=dronecan.uavcan.protocol.HardwareVersion(
            major=hv["major"], minor=hv["minor"], unique_id=list(bytes.fromhex(hv["unique_id"])),
            certificate_of_authenticity=list(bytes.fromhex(hv["certificate_of_authenticity"]))),
        name=name)
    return msg, inp


def gen_get_node_info_request(rng):
    return dronecan.uavcan.protocol.GetNodeInfo.Request(), {}


# decoded fields, as the C++ test reads them back ---------------------------------------------

def f32list(values):
    return [bits_from_f32(v) for v in values]


def decoded_fields(type_name, p):
    if type_name == RAW:
        return {"cmd": list(p.cmd)}
    if type_name == STATUS:
        return {"error_count": p.error_count, "voltage": bits_from_f32(p.voltage),
                "current": bits_from_f32(p.current), "temperature": bits_from_f32(p.temperature),
                "rpm": p.rpm, "power_rating_pct": p.power_rating_pct, "esc_index": p.esc_index}
    if type_name == SOLUTION:
        return {"timestamp_usec": p.timestamp.usec,
                "orientation_xyzw": f32list(p.orientation_xyzw),
                "orientation_covariance": f32list(p.orientation_covariance),
                "angular_velocity": f32list(p.angular_velocity),
                "angular_velocity_covariance": f32list(p.angular_velocity_covariance),
                "linear_acceleration": f32list(p.linear_acceleration),
                "linear_acceleration_covariance": f32list(p.linear_acceleration_covariance)}
    if type_name == NODESTATUS:
        return node_status_fields(p)
    if type_name == GETNODEINFO + ".Response":
        sw, hw = p.software_version, p.hardware_version
        return {"status": node_status_fields(p.status),
                "software_version": {"major": sw.major, "minor": sw.minor,
                                     "optional_field_flags": sw.optional_field_flags,
                                     "vcs_commit": sw.vcs_commit, "image_crc": sw.image_crc},
                "hardware_version": {"major": hw.major, "minor": hw.minor,
                                     "unique_id": bytes(hw.unique_id).hex(),
                                     "certificate_of_authenticity":
                                         bytes(hw.certificate_of_authenticity).hex()},
                "name": bytes(p.name).decode("ascii")}
    if type_name == GETNODEINFO + ".Request":
        return {}
    raise ValueError(type_name)


def node_status_fields(p):
    return {"uptime_sec": p.uptime_sec, "health": p.health, "mode": p.mode,
            "sub_mode": p.sub_mode, "vendor_specific_status_code": p.vendor_specific_status_code}


# transfers ------------------------------------------------------------------------------------

GENERATORS = [
    (RAW, "message", gen_raw_command),
    (STATUS, "message", gen_esc_status),
    (SOLUTION, "message", gen_solution),
    (NODESTATUS, "message", gen_node_status),
    (GETNODEINFO + ".Request", "request", gen_get_node_info_request),
    (GETNODEINFO + ".Response", "response", gen_get_node_info_response),
]


def make_transfer(rng, type_name, kind, gen):
    msg, inp = gen(rng)
    prio = rng.choice([0, 31, rng.randint(0, 31), rng.randint(0, 31)])
    src = rng.choice([1, 127, rng.randint(1, 127), rng.randint(1, 127)])
    tid = rng.randint(0, 31)
    kw = dict(payload=msg, source_node_id=src, transfer_id=tid, transfer_priority=prio)
    dest = None
    if kind != "message":
        dest = rng.choice([d for d in (1, 127, rng.randint(1, 127)) if d != src] or [src % 127 + 1])
        kw.update(dest_node_id=dest, service_not_message=True,
                  request_not_response=(kind == "request"))
    frames = Transfer(**kw).to_frames()

    # decode them with the reference's receive path
    tm = TransferManager()
    done = None
    for i, f in enumerate(frames):
        got = tm.receive_frame(Frame(f.message_id, bytes(f.bytes)))
        assert (got is not None) == (i == len(frames) - 1), "reference reassembly"
        done = got
    t = Transfer()
    t.from_frames(done)
    assert t.source_node_id == src and t.transfer_id == tid and t.transfer_priority == prio
    if kind != "message":
        assert t.dest_node_id == dest and t.request_not_response == (kind == "request")
    rec = {"type": type_name, "kind": kind, "priority": prio, "source": src,
           "destination": dest or 0, "transfer_id": tid, "input": inp,
           "decoded": decoded_fields(type_name, t.payload),
           "frames": [[f.message_id, bytes(f.bytes).hex()] for f in frames]}
    return rec


def type_table():
    out = []
    for name, kind, _ in GENERATORS:
        base = name.rsplit(".", 1)[0] if kind != "message" else name
        t = T[base]
        if kind == "message":
            max_bits = t.get_max_bitlen()
            fields = t.fields
        elif kind == "request":
            max_bits = t.get_max_bitlen_request()
            fields = t.request_fields
        else:
            max_bits = t.get_max_bitlen_response()
            fields = t.response_fields
        # tail array optimization: the last field, a dynamic array of >= 8-bit elements,
        # loses its length prefix
        tao_bits = 0
        if fields:
            last = fields[-1].type
            if (isinstance(last, ArrayType) and last.mode == ArrayType.MODE_DYNAMIC
                    and last.value_type.get_min_bitlen() >= 8):
                tao_bits = last.max_size.bit_length()
        out.append({"name": name, "kind": kind, "id": t.default_dtid,
                    "signature": "0x%016X" % t.get_data_type_signature(),
                    "crc_seed": t.base_crc, "max_bits": max_bits, "tao_prefix_bits": tao_bits,
                    "max_payload": (max_bits - tao_bits + 7) // 8})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=20260412)
    ap.add_argument("--count", type=int, default=300, help="transfers per message type")
    args = ap.parse_args()
    rng = random.Random(args.seed)

    crc = []
    for _ in range(200):
        n = rng.choice([0, 1, 2, 8, rng.randint(0, 40), rng.randint(0, 400)])
        data = bytes(rng.randrange(256) for _ in range(n))
        seed = rng.choice([0xFFFF, rng.randrange(0, 0x10000)])
        crc.append([seed, data.hex(), crc16_from_bytes(data, initial=seed)])

    to_f16, from_f16 = make_f16_vectors(rng, 3000)

    transfers = []
    counts = {RAW: args.count, STATUS: args.count, SOLUTION: args.count,
              NODESTATUS: args.count, GETNODEINFO + ".Request": args.count // 4,
              GETNODEINFO + ".Response": args.count // 3}
    for name, kind, gen in GENERATORS:
        for _ in range(counts[name]):
            transfers.append(make_transfer(rng, name, kind, gen))

    doc = {
        "generator": "tools/python/make_dronecan_vectors.py",
        "dronecan_version": version("dronecan"),
        "python": platform.python_version(),
        "seed": args.seed,
        "types": type_table(),
        "crc": crc,
        "f32_to_f16": to_f16,
        "f16_to_f32": from_f16,
        "transfers": transfers,
    }
    # one record per line: small diffs when regenerated with another version
    keys = ["types", "crc", "f32_to_f16", "f16_to_f32", "transfers"]
    with open(args.out, "w") as f:
        f.write("{\n")
        for k in ("generator", "dronecan_version", "python", "seed"):
            f.write("%s: %s,\n" % (json.dumps(k), json.dumps(doc[k])))
        for i, k in enumerate(keys):
            f.write("%s: [\n" % json.dumps(k))
            rows = [json.dumps(r, separators=(",", ":"), allow_nan=False) for r in doc[k]]
            f.write(",\n".join(rows))
            f.write("\n]%s\n" % ("," if i + 1 < len(keys) else ""))
        f.write("}\n")
    print("wrote %s: %d transfers, %d float16 conversions, %d CRCs"
          % (args.out, len(transfers), len(to_f16) + len(from_f16), len(crc)), file=sys.stderr)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reference vectors for the operator command format (lcm/command_t.lcm, command_ack_t.lcm,
docs/security.md), made without the project's code: Python's struct for the canonical bytes
and the LCM encoding, hmac + hashlib for HMAC-SHA-512-256 (libsodium's crypto_auth is
HMAC-SHA-512 truncated to 32 bytes), and LCM's fingerprint algorithm as lcm-gen computes it.

  tests/data/command_vectors.json   key, commands (fields, MAC input, MAC, datagram) and
                                    answers (fields, MAC input, MAC, datagram)
  tests/fuzz/corpus/command/        the datagrams, seeds for tests/fuzz/fuzz_command.cpp

tests/host/test_command_auth.cpp checks the C++ side against them. Standard library only;
deterministic. Run from anywhere:
    python3 tools/python/make_command_vectors.py
"""
import hashlib
import hmac
import json
import math
import os
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT_JSON = os.path.join(ROOT, "tests", "data", "command_vectors.json")
OUT_CORPUS = os.path.join(ROOT, "tests", "fuzz", "corpus", "command")

KEY = bytes(range(0x40, 0x60))  # 32 bytes
KEY_ID = 7
CHANNEL = "LQDG_COMMAND"
ACK_CHANNEL = "LQDG_COMMAND_ACK"


def _i64(v):
    v &= (1 << 64) - 1
    return v - (1 << 64) if v >= 1 << 63 else v


def _hash_update(v, c):
    # lcm-gen: v = ((v << 8) ^ (v >> 55)) + c on a signed 64-bit integer
    return _i64(((v << 8) ^ (v >> 55)) + c)


def _hash_string(v, s):
    v = _hash_update(v, len(s))
    for ch in s:
        v = _hash_update(v, ord(ch))
    return v


def lcm_fingerprint(members):
    """members: (name, type, dims) with dims a list of (is_variable, size text)."""
    v = 0x12345678
    for name, typ, dims in members:
        v = _hash_string(v, name)
        v = _hash_string(v, typ)  # every member here is a primitive type
        v = _hash_update(v, len(dims))
        for variable, size in dims:
            v = _hash_update(v, 1 if variable else 0)
            v = _hash_string(v, size)
    h = v & ((1 << 64) - 1)
    return ((h << 1) & ((1 << 64) - 1)) + ((h >> 63) & 1)  # the generated _computeHash


COMMAND_MEMBERS = [
    ("key_id", "int32_t", []), ("sender", "int32_t", []), ("counter", "int64_t", []),
    ("utime", "int64_t", []), ("request", "int8_t", []), ("controller", "int8_t", []),
    ("set_setpoint", "boolean", []), ("setpoint_rad", "double", [(False, "3")]),
    ("mac_size", "int16_t", []), ("mac", "byte", [(True, "mac_size")]),
]
ACK_MEMBERS = [
    ("t_us", "int64_t", []), ("key_id", "int32_t", []), ("sender", "int32_t", []),
    ("counter", "int64_t", []), ("accepted", "boolean", []), ("reason", "int16_t", []),
    ("reason_name", "string", []), ("detail", "string", []), ("state", "int8_t", []),
    ("mac_size", "int16_t", []), ("mac", "byte", [(True, "mac_size")]),
]


def channel_bytes(ch):
    b = ch.encode()
    return struct.pack(">B", len(b)) + b


def command_mac_input(c):
    return (b"lqdg-command-v1" + channel_bytes(c["channel"]) +
            struct.pack(">IIQqbbB", c["key_id"], c["sender"], c["counter"], c["utime"],
                        c["request"], c["controller"], c["set_setpoint"]) +
            b"".join(struct.pack(">Q", bits) for bits in c["setpoint_bits"]))


def command_datagram(c, mac):
    body = struct.pack(">iiqqbbb", c["key_id"], c["sender"], c["counter"], c["utime"],
                       c["request"], c["controller"], c["set_setpoint"])
    body += b"".join(struct.pack(">Q", bits) for bits in c["setpoint_bits"])
    body += struct.pack(">h", len(mac)) + mac
    return struct.pack(">Q", lcm_fingerprint(COMMAND_MEMBERS)) + body


def ack_mac_input(a):
    name, detail = a["reason_name"].encode(), a["detail"].encode()
    return (b"lqdg-command-ack-v1" + channel_bytes(a["channel"]) +
            struct.pack(">IIQqBhb", a["key_id"], a["sender"], a["counter"], a["t_us"],
                        1 if a["accepted"] else 0, a["reason"], a["state"]) +
            struct.pack(">H", len(name)) + name + struct.pack(">H", len(detail)) + detail)


def ack_datagram(a, mac):
    def lcm_string(s):
        b = s.encode() + b"\0"
        return struct.pack(">i", len(b)) + b
    body = struct.pack(">qiiqbh", a["t_us"], a["key_id"], a["sender"], a["counter"],
                       1 if a["accepted"] else 0, a["reason"])
    body += lcm_string(a["reason_name"]) + lcm_string(a["detail"])
    body += struct.pack(">bh", a["state"], len(mac)) + mac
    return struct.pack(">Q", lcm_fingerprint(ACK_MEMBERS)) + body


def bits(x):
    return struct.unpack(">Q", struct.pack(">d", x))[0]


def mac(data):
    return hmac.new(KEY, data, hashlib.sha512).digest()[:32]


def main():
    t0 = 1_700_000_000_000_000
    deg = math.pi / 180
    commands = [
        dict(name="heartbeat", request=0, controller=-1, set_setpoint=0, sp=[0.0, 0.0, 0.0]),
        dict(name="arm", request=1, controller=-1, set_setpoint=0, sp=[0.0, 0.0, 0.0]),
        dict(name="disarm", request=2, controller=-1, set_setpoint=0, sp=[0.0, 0.0, 0.0]),
        dict(name="reset", request=3, controller=-1, set_setpoint=0, sp=[0.0, 0.0, 0.0]),
        dict(name="setpoint", request=0, controller=-1, set_setpoint=1,
             sp=[5 * deg, -3 * deg, 170 * deg]),
        dict(name="controller_lqr", request=0, controller=2, set_setpoint=0, sp=[0.0, -0.0, 0.0]),
        dict(name="setpoint_1e300", request=0, controller=-1, set_setpoint=1, sp=[1e300, 0.0, 0.0]),
        dict(name="setpoint_nan", request=0, controller=-1, set_setpoint=1,
             sp=[0.0, float("nan"), 0.0]),
        dict(name="controller_7", request=0, controller=7, set_setpoint=0, sp=[0.0, 0.0, 0.0]),
    ]
    out_cmds = []
    os.makedirs(OUT_CORPUS, exist_ok=True)
    for i, c in enumerate(commands):
        f = dict(channel=CHANNEL, key_id=KEY_ID, sender=0x1234567 + i, counter=t0 + 1000 * i,
                 utime=t0 + 1000 * i + 17, request=c["request"], controller=c["controller"],
                 set_setpoint=c["set_setpoint"], setpoint_bits=[bits(x) for x in c["sp"]])
        m_in = command_mac_input(f)
        tag = mac(m_in)
        dgram = command_datagram(f, tag)
        out_cmds.append(dict(name=c["name"], fields=f, mac_input_hex=m_in.hex(), mac_hex=tag.hex(),
                             datagram_hex=dgram.hex(),
                             unsigned_datagram_hex=command_datagram(f, b"").hex()))
        with open(os.path.join(OUT_CORPUS, c["name"] + ".bin"), "wb") as fh:
            fh.write(dgram)
    # A truncated and an unsigned one as seeds too.
    with open(os.path.join(OUT_CORPUS, "truncated.bin"), "wb") as fh:
        fh.write(bytes.fromhex(out_cmds[1]["datagram_hex"])[:40])
    with open(os.path.join(OUT_CORPUS, "unsigned.bin"), "wb") as fh:
        fh.write(bytes.fromhex(out_cmds[1]["unsigned_datagram_hex"]))

    acks = [
        dict(t_us=t0 + 5000, key_id=KEY_ID, sender=0x1234568, counter=t0 + 1000, accepted=True,
             reason=101, reason_name="arm_command", detail="", state=1),
        dict(t_us=t0 + 6000, key_id=KEY_ID, sender=0x1234567, counter=t0, accepted=False,
             reason=15, reason_name="setpoint_out_of_range",
             detail="the roll setpoint 1000 deg is outside +-30 deg", state=0),
    ]
    out_acks = []
    for a in acks:
        a["channel"] = ACK_CHANNEL
        m_in = ack_mac_input(a)
        tag = mac(m_in)
        out_acks.append(dict(fields=a, mac_input_hex=m_in.hex(), mac_hex=tag.hex(),
                             datagram_hex=ack_datagram(a, tag).hex()))
    doc = dict(
        comment="made by tools/python/make_command_vectors.py (struct, hmac, hashlib); "
                "HMAC-SHA-512-256 = HMAC-SHA-512 truncated to 32 bytes",
        key_hex=KEY.hex(), key_id=KEY_ID,
        command_fingerprint=f"{lcm_fingerprint(COMMAND_MEMBERS):016x}",
        ack_fingerprint=f"{lcm_fingerprint(ACK_MEMBERS):016x}",
        commands=out_cmds, acks=out_acks)
    with open(OUT_JSON, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    print(f"wrote {OUT_JSON} ({len(out_cmds)} commands, {len(out_acks)} answers) and "
          f"{len(out_cmds) + 2} seeds in {OUT_CORPUS}")


if __name__ == "__main__":
    main()

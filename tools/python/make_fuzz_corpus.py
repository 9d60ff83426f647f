#!/usr/bin/env python3
"""Seed corpora for the libFuzzer targets in tests/fuzz/, made from the reference frames in
tests/data/dronecan_vectors.json (PyPI `dronecan`, tools/python/make_dronecan_vectors.py).

  tests/fuzz/corpus/dronecan_rx/  binary records for fuzz_dronecan_rx.cpp:
                                  dt(1) id(4, little-endian) len(1) data(len)
  tests/fuzz/corpus/candump/      candump -L text for fuzz_candump.cpp
  tests/fuzz/corpus/design_json/  lqdg-design problems for fuzz_design_json.cpp: the CLI tests'
                                  problems (tests/cli/*.json) and a few refusals
  tests/fuzz/corpus/toml/         TOML for fuzz_toml.cpp: the shipped configurations
                                  (config/*.toml), scenarios (sil/scenarios/*.toml) and the CLI
                                  tests' configuration

The frames' CAN IDs are re-addressed to the nodes the fuzz target's controller expects (AHRS at
20, ESCs at 30..33, the controller at 10); the CRC covers the payload only, so the transfers
stay valid. Standard library only; deterministic. Run from anywhere:
    python3 tools/python/make_fuzz_corpus.py
"""
import json
import os
import random
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VECTORS = os.path.join(ROOT, "tests", "data", "dronecan_vectors.json")
OUT = os.path.join(ROOT, "tests", "fuzz", "corpus")


def readdress(fid, src, dst=None):
    fid = (fid & ~0x7F) | src
    if dst is not None:
        fid = (fid & ~(0x7F << 8)) | (dst << 8)
    return fid


def pick(transfers, type_name, n, multi=None):
    out = []
    for t in transfers:
        if t["type"] != type_name:
            continue
        if multi is not None and (len(t["frames"]) > 1) != multi:
            continue
        out.append(t)
        if len(out) == n:
            break
    return out


def frames_of(t, src, dst=None):
    return [(readdress(fid, src, dst), bytes.fromhex(h)) for fid, h in t["frames"]]


def record(dt, fid, data):
    return bytes([dt]) + struct.pack("<I", fid) + bytes([len(data)]) + data


def write(path, blob):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(blob)


def candump(frames, t0=1797104428.0, step=0.0005):
    lines = []
    for i, (fid, data) in enumerate(frames):
        lines.append("(%.6f) can0 %08X#%s" % (t0 + i * step, fid, data.hex().upper()))
    return ("\n".join(lines) + "\n").encode()


def main():
    with open(VECTORS) as f:
        transfers = json.load(f)["transfers"]
    rng = random.Random(4)
    sol = pick(transfers, "uavcan.equipment.ahrs.Solution", 3, multi=True)
    sts = pick(transfers, "uavcan.equipment.esc.Status", 4)
    ns = pick(transfers, "uavcan.protocol.NodeStatus", 4)
    req = pick(transfers, "uavcan.protocol.GetNodeInfo.Request", 1)
    rsp = pick(transfers, "uavcan.protocol.GetNodeInfo.Response", 2)
    raw = pick(transfers, "uavcan.equipment.esc.RawCommand", 3)

    seeds = {}
    # one of each, in order, from the expected nodes
    seq = []
    seq += frames_of(sol[0], 20)
    for i, t in enumerate(sts):
        seq += frames_of(t, 30 + i)
    for i, t in enumerate(ns):
        seq += frames_of(t, 30 + i)
    seq += frames_of(req[0], 100, dst=10)
    seq += frames_of(raw[0], 11)
    seeds["one_of_each"] = seq
    # two AHRS solutions interleaved frame by frame (nodes 20 and 21), then a third
    a, b = frames_of(sol[1], 20), frames_of(sol[2], 21)
    inter = []
    for i in range(max(len(a), len(b))):
        inter += a[i:i + 1] + b[i:i + 1]
    seeds["interleaved_solutions"] = inter + frames_of(sol[0], 20)
    # a GetNodeInfo response (18 frames) and a corrupted Solution
    bad = frames_of(sol[0], 20)
    fid, data = bad[1]
    bad[1] = (fid, bytes([data[0] ^ 0x10]) + data[1:])
    seeds["response_and_bad_crc"] = frames_of(rsp[0], 50, dst=10) + bad
    # reordered and duplicated frames
    f = frames_of(sol[1], 20)
    seeds["reordered_duplicated"] = [f[0], f[2], f[1], f[1]] + f[3:] + f[:1]

    for name, frames in seeds.items():
        blob = b"".join(record(rng.randrange(1, 12), fid, data) for fid, data in frames)
        write(os.path.join(OUT, "dronecan_rx", name), blob)
        write(os.path.join(OUT, "candump", name + ".log"), candump(frames))
    # silence long enough for the timeouts (dt 255 -> 6.5 s) between two transfers
    blob = b"".join(record(2, fid, d) for fid, d in frames_of(sol[0], 20)[:-1])
    blob += record(255, *frames_of(sol[0], 20)[-1]) + record(255, *frames_of(ns[0], 30)[0])
    write(os.path.join(OUT, "dronecan_rx", "timeouts"), blob)
    # candump's other formats and lines it must refuse
    odd = (
        "  can0  1404060A   [8]  E8 0F 40 7B 82 E8 0F C3\n"
        "(1797104428.403154)  can0  1404060A   [8]  E8 0F 40 7B 82 E8 0F C3   '..@{....'\n"
        "(1797104428.403154) can0 1404060A#E80F407B82E80FC3 R\n"
        "(1.0) can0 123#0011\n(1.0) can0 1404060A#R\n(1.0) can0 1404060A##1E80F\n"
        "(1.0) can0 20000000#0000000000000000\n# comment\n\n"
        "(1.0) can0 1404060A#E80F407B82E80FC3AA\nnot a candump line at all\n"
    )
    write(os.path.join(OUT, "candump", "formats.log"), odd.encode())

    # The readers of text inputs start from the files the project ships and tests with.
    copies = {
        "design_json": [os.path.join("tests", "cli", f) for f in sorted(
            os.listdir(os.path.join(ROOT, "tests", "cli"))) if f.endswith(".json")],
        "toml": [os.path.join("config", f) for f in sorted(os.listdir(os.path.join(ROOT, "config")))
                 if f.endswith(".toml")]
        + [os.path.join("sil", "scenarios", f) for f in sorted(
            os.listdir(os.path.join(ROOT, "sil", "scenarios"))) if f.endswith(".toml")]
        + [os.path.join("tests", "cli", "paper_4state.toml")],
    }
    for corpus, files in copies.items():
        for rel in files:
            with open(os.path.join(ROOT, rel), "rb") as f:
                write(os.path.join(OUT, corpus, rel.replace(os.sep, "_")), f.read())
    refusals = {
        "deep_list.json": '{"kind": "lqr", "time": "continuous", "A": ' + "[" * 40 + "]" * 40
                          + ', "B": [[1]], "Q": [[1]], "R": [[1]]}',
        "duplicate_key.json": '{"kind": "lqr", "kind": "game"}',
        "long_row.json": '{"kind": "lqr", "time": "discrete", "A": [[' + ", ".join(["0"] * 70)
                         + ']]}',
    }
    for name, text in refusals.items():
        write(os.path.join(OUT, "design_json", name), text.encode())


if __name__ == "__main__":
    main()

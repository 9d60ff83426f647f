#!/usr/bin/env python3
"""A realistic candump -L log of the rig's bus, for lqdg-candump's throughput benchmark
(tools/scripts/bench-candump.sh).

The traffic of the running rig at its 2 ms loop (docs/dronecan.md): every 2 ms an
ahrs.Solution from the AHRS (node 20, 5 frames) and a RawCommand from the controller (node 10,
1 frame); every 20 ms an esc.Status from each of the four ESCs (nodes 30..33, 3 frames each);
every second a NodeStatus from each of the six nodes. The transfers are the reference
transfers of tests/data/dronecan_vectors.json (PyPI `dronecan`), re-addressed to those nodes,
with the transfer IDs counting up per (type, node) as a real node's do (the transfer CRC covers
the payload only, so the transfers stay valid). About 4,300 lines per simulated second.
Standard library only; deterministic.

    python3 tools/python/make_candump_bench_log.py SECONDS > rig.log
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VECTORS = os.path.join(ROOT, "tests", "data", "dronecan_vectors.json")


def readdress(fid, src):
    return (fid & ~0x7F) | src


def pick(transfers, type_name, nframes, n, ok=lambda t: True):
    out = [t for t in transfers
           if t["type"] == type_name and len(t["frames"]) == nframes and ok(t)]
    return out[:n]


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    with open(VECTORS) as f:
        transfers = json.load(f)["transfers"]
    sol = pick(transfers, "uavcan.equipment.ahrs.Solution", 5, 8)
    raw = pick(transfers, "uavcan.equipment.esc.RawCommand", 1, 8,
               lambda t: len(t["input"]["cmd"]) == 4)  # four ESCs
    sts = pick(transfers, "uavcan.equipment.esc.Status", 3, 8)
    ns = pick(transfers, "uavcan.protocol.NodeStatus", 1, 8)
    tids = {}
    out = sys.stdout
    t0 = 1797104428.0
    clock = [0]  # microseconds since t0

    def emit(t, src):
        key = (t["type"], src)
        tid = tids.get(key, 0)
        tids[key] = (tid + 1) % 32
        lines = []
        for fid, h in t["frames"]:
            data = bytearray.fromhex(h)
            data[-1] = (data[-1] & 0xE0) | tid
            clock[0] += 130  # one frame on a 1 Mbit/s bus
            us = clock[0]
            lines.append("(%d.%06d) can0 %08X#%s\n" % (int(t0) + us // 1000000, us % 1000000,
                                                     readdress(fid, src), data.hex().upper()))
        out.write("".join(lines))

    ticks = int(round(seconds / 0.002))
    for k in range(ticks):
        clock[0] = max(clock[0], k * 2000)
        emit(sol[k % len(sol)], 20)
        emit(raw[k % len(raw)], 10)
        if k % 10 == 0:
            for i in range(4):
                emit(sts[(k // 10 + i) % len(sts)], 30 + i)
        if k % 500 == 0:
            for j, node in enumerate((10, 20, 30, 31, 32, 33)):
                emit(ns[j % len(ns)], node)


if __name__ == "__main__":
    main()

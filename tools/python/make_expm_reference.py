#!/usr/bin/env python3
"""Generate tests/data/expm_reference.json: matrix exponentials for tests/design/test_expm.cpp.

The C++ side (include/lqdg/design/expm.hpp) picks the Padé degree m in {3, 5, 7, 9, 13} and the
scaling 2^-s from the 1-norm of M (Higham 2005; float: m in {3, 5, 7}), and works on the top
rows of a block matrix [[F, G], [0, 0]] only. The cases here are meant to reach every one of
those branches, in both precisions, against an independent implementation: SciPy's
scipy.linalg.expm (Al-Mohy & Higham 2009, a different degree/scaling rule and the full
matrix).

Cases
-----
square  a random n x n matrix M (n = 1, 2, 3, 5, 12) scaled to a chosen 1-norm: just below and just
        above every double and float threshold theta_m, and norms that need scaling (up to
        60); some are random Gaussian, some non-normal (strictly upper triangular part
        amplified). Stored: "M" and "expm" = expm(M).
zoh     x' = A x + B u + E d over dt: M = [[A, B, E], [0, 0, 0]] dt with n = 1, 2, 3, 6, 12 states,
        1..4 inputs, 0..4 disturbances, and the three rig axes' 3-state models at the loop
        periods. Stored: "A", "B", "E", "dt" and "top" = the top n rows of expm(M)
        (= [Ad, Bd, Ed]).

"norm1" records ||M||_1 for each case. Determinism: each case draws from its own numpy
Generator seeded with SeedSequence([seed, case_number]); numbers are written with Python's
repr (the shortest string that round-trips the double).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import scipy
import scipy.linalg as sla

GENERATOR = "tools/python/make_expm_reference.py"
DEFAULT_SEED = 20261224

# Higham (2005) Table 2.3 (double) and the same bound at u = 2^-24 (float).
THETA_DOUBLE = [1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                2.097847961257068e0, 5.371920351148152e0]
THETA_FLOAT = [4.258730016922831e-1, 1.880152677804762e0, 3.925724783138660e0]

# Rig (docs/references.md §2): roll, pitch, yaw inertias; 3-state model [rate, angle, int].
RIG_INERTIA = {"roll": 0.02839, "pitch": 0.03066, "yaw": 0.0439}
RIG_DTS = [0.001, 0.002, 0.004]


def rows(M):
    return [[float(x) for x in r] for r in np.atleast_2d(M)]


def norm1(M):
    return float(np.abs(M).sum(axis=0).max()) if M.size else 0.0


def square_case(rng, n, target, nonnormal):
    M = rng.standard_normal((n, n))
    if nonnormal and n > 1:
        M = np.triu(M, 1) * 20.0 + np.diag(rng.standard_normal(n))
    M *= target / norm1(M)
    return M


def square_cases(seed):
    targets = []
    for t in THETA_DOUBLE + THETA_FLOAT:
        targets += [t * (1 - 1e-6), t * (1 + 1e-6)]
    targets += [1e-6, 1e-3, 0.1, 0.6, 1.2, 3.0, 8.0, 20.0, 60.0]
    out = []
    idx = 0
    for n in (1, 2, 3, 5, 12):
        for target in targets:
            for nonnormal in (False, True):
                if n == 1 and nonnormal:
                    continue
                rng = np.random.default_rng(np.random.SeedSequence([seed, idx]))
                idx += 1
                M = square_case(rng, n, target, nonnormal)
                out.append({"name": f"square n={n} norm={target:.6g}{' nonnormal' if nonnormal else ''}",
                            "kind": "square", "M": rows(M), "norm1": norm1(M),
                            "expm": rows(sla.expm(M))})
    return out, idx


def zoh_case(name, A, B, E, dt):
    n, m, d = A.shape[0], B.shape[1], E.shape[1]
    M = np.zeros((n + m + d, n + m + d))
    M[:n, :n] = A * dt
    M[:n, n:n + m] = B * dt
    M[:n, n + m:] = E * dt
    top = sla.expm(M)[:n, :]
    return {"name": name, "kind": "zoh", "A": rows(A), "B": rows(B),
            "E": rows(E) if d else [[] for _ in range(n)], "dt": dt, "norm1": norm1(M),
            "top": rows(top)}


def zoh_cases(seed, first):
    out = []
    for axis, inertia in RIG_INERTIA.items():
        A = np.array([[0.0, 0, 0], [1, 0, 0], [0, -1, 0]])
        B = np.array([[1 / inertia], [0], [0]])
        for dt in RIG_DTS:
            out.append(zoh_case(f"rig {axis} dt={dt}", A, B, B.copy(), dt))
    idx = first
    for n in (1, 2, 3, 6, 12):
        for m, d in ((1, 0), (1, 1), (2, 3), (4, 4)):
            for dt in (0.002, 0.3):
                rng = np.random.default_rng(np.random.SeedSequence([seed, idx]))
                idx += 1
                A = rng.standard_normal((n, n)) * 3.0
                B = rng.standard_normal((n, m)) * 10.0
                E = rng.standard_normal((n, d)) * 10.0
                out.append(zoh_case(f"zoh n={n} m={m} d={d} dt={dt}", A, B, E, dt))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    args = ap.parse_args()
    square, used = square_cases(args.seed)
    cases = square + zoh_cases(args.seed, used)
    doc = {
        "generator": GENERATOR,
        "seed": args.seed,
        "versions": {"python": sys.version.split()[0], "numpy": np.__version__,
                     "scipy": scipy.__version__},
        "cases": cases,
    }
    with open(args.out, "w") as f:
        json.dump(doc, f, indent=None, separators=(",", ":"))
        f.write("\n")
    print(f"{args.out}: {len(cases)} cases", file=sys.stderr)


if __name__ == "__main__":
    main()

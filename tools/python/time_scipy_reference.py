#!/usr/bin/env python3
"""Time scipy.linalg.solve_discrete_are on the rig roll-axis game at dt = 2 ms.

The problem is the one stored as "rig_roll_game_dt0.002" in
tests/data/riccati_reference.json (built by make_riccati_reference.py): continuous
3-state augmented roll model, ZOH at dt = 0.002, Bt = [Bd Ed], Rt = diag(R, -Rd).

Prints one JSON object with the median (over --repeat runs of timeit) in microseconds
per call of:
  zoh_plus_dare  expm-based ZOH of (A, [B E]) followed by solve_discrete_are
  dare_only      solve_discrete_are on the already discretized problem
  zoh_only       the ZOH alone
BLAS is pinned to one thread (OPENBLAS_NUM_THREADS=1 etc.) unless already set.
Run it with the project's pinned environment: .venv/bin/python tools/python/time_scipy_reference.py
"""

import argparse
import json
import os
import platform
import statistics
import sys
import timeit

# The matrices are 3x3 to 5x5: a multi-threaded BLAS only adds synchronization cost, and
# on a loaded 2-core machine it made single calls 3-70x slower and the figures erratic.
# Pin BLAS to one thread unless the caller chose otherwise (must happen before numpy).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np
import scipy
import scipy.linalg as sla

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_riccati_reference as ref  # noqa: E402


def time_us(fn, repeat):
    """Median microseconds per call of fn over `repeat` timeit runs."""
    timer = timeit.Timer(fn)
    number, _ = timer.autorange()  # calls per run so that one run takes >= 0.2 s
    runs = timer.repeat(repeat=repeat, number=number)
    return statistics.median(runs) / number * 1e6, number


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="timeit repeats (median taken)")
    args = ap.parse_args(argv)

    prob = ref.rig_problem("roll", "game", 0.002)
    A, B, E, Q, R, Rd = (prob[k] for k in ("A", "B", "E", "Q", "R", "Rd"))
    dt = prob["dt"]
    Bt_c = np.hstack([B, E])
    _, Rt = ref.stacked(B, E, R, Rd)
    Ad, Btd = ref.zoh(A, Bt_c, dt)

    def zoh_plus_dare():
        Ad_, Bt_ = ref.zoh(A, Bt_c, dt)
        return sla.solve_discrete_are(Ad_, Bt_, Q, Rt)

    def dare_only():
        return sla.solve_discrete_are(Ad, Btd, Q, Rt)

    def zoh_only():
        return ref.zoh(A, Bt_c, dt)

    # sanity: this is the stored, accepted case
    _, failures = ref.evaluate(prob)
    assert not failures, failures

    results = {}
    numbers = {}
    for name, fn in (("zoh_plus_dare", zoh_plus_dare), ("dare_only", dare_only),
                     ("zoh_only", zoh_only)):
        us, number = time_us(fn, args.repeat)
        results[name] = round(us, 2)
        numbers[name] = number

    print(json.dumps({
        "problem": prob["name"],
        "us_per_call_median": results,
        "calls_per_run": numbers,
        "repeat": args.repeat,
        "blas_threads": os.environ["OPENBLAS_NUM_THREADS"],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Start-up cost of the numba engine in a new process, with numba's on-disk cache warm and empty.

Every number comes from a fresh interpreter (subprocess), run several times; the table
gives the median. "first batch" is the first ``simulate_batch(..., engine="numba")`` of
the process (numba's import, its target initialisation and the load of the cached
kernel, or the compile when the cache is empty); "second batch" is the same call again.
The extra cost of the first batch is their difference. Also shown: ``import fricsym``
and the first small batch with ``engine="auto"`` (numpy: it never loads numba).

Run:  python benchmarks/bench_cold_start.py [--runs N]
Not part of the test suite.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import fricsym as fs
t1 = time.perf_counter()
s = fs.SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)
x0 = np.linspace(1.05, 8.15, 64) * s.f0
fs.simulate_batch(s, x0, n_samples=600, engine="auto")
t2 = time.perf_counter()
small_loaded_numba = "numba" in sys.modules
import numba
t3 = time.perf_counter()
fs.simulate_batch(s, x0, n_samples=600, engine="numba")
t4 = time.perf_counter()
fs.simulate_batch(s, x0, n_samples=600, engine="numba")
t5 = time.perf_counter()
print(json.dumps(dict(import_fricsym=t1 - t0, small_auto_batch=t2 - t1, small_loaded_numba=small_loaded_numba,
                      import_numba=t3 - t2, first_after_import=t4 - t3, second=t5 - t4,
                      scipy_loaded="scipy.linalg" in sys.modules)))
"""


def child(env):
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = child(env)  # empty cache: compiles and writes the cache
        warm = [child(env) for _ in range(args.runs)]
    med = {key: statistics.median(r[key] for r in warm) for key in warm[0] if isinstance(warm[0][key], float)}
    extra_warm = med["import_numba"] + med["first_after_import"] - med["second"]
    extra_cold = cold["import_numba"] + cold["first_after_import"] - cold["second"]
    print("| what (fresh process, median of %d) | time [s] |" % args.runs)
    print("|---|---:|")
    print(f"| `import fricsym` | {med['import_fricsym']:.3f} |")
    print(f"| first small batch, engine='auto' (numpy; loads numba: {warm[0]['small_loaded_numba']}) | "
          f"{med['small_auto_batch']:.3f} |")
    print(f"| `import numba` | {med['import_numba']:.3f} |")
    print(f"| first numba batch after `import numba`, warm cache (target init + cache load) | "
          f"{med['first_after_import']:.3f} |")
    print(f"| second numba batch | {med['second']:.4f} |")
    print(f"| **extra cost of the first numba batch, warm cache** (import + init + load) | **{extra_warm:.3f}** |")
    print(f"| extra cost of the first numba batch, empty cache (import + compile) | {extra_cold:.3f} |")
    print(f"| scipy.linalg imported by numba's initialisation | {warm[0]['scipy_loaded']} |")


if __name__ == "__main__":
    main()

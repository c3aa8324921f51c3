"""How many runs the numba lane loop advances side by side: ``lanes.LANES`` and ``lanes.JUMP_LANES``.

Each lane count is compiled in a fresh process with its own (temporary) numba cache, so that
no kernel of another count is loaded, and timed there against the plain C loop of
``bench_jumps.py`` (the ratio is what compares across processes):

* step path (``LANES``): the p = 0.1 workload of ``bench_jumps.py`` (2e4 starts from 1.05 f0
  to 8.15 f0, 600 samples, ``jumps=False``), best of 40 rounds;
* jump path (``JUMP_LANES``): the disk at 1 kHz (2e4 starts from 1.05 f0 to 120 f0, 30000
  samples, ``jumps=True``), best of 5 rounds.

The results are the same bits for every lane count (checked here against the first count).

Run:  python benchmarks/bench_lanes.py [--output benchmarks/RESULTS_lanes.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

from _timing import LINES, emit  # noqa: E402 (run as a script from benchmarks/)

HERE = pathlib.Path(__file__).resolve().parent

CHILD = r"""
import hashlib, json, math, sys
import numpy as np
import fricsym as fs
from fricsym.engines import lanes
name, count = sys.argv[1], int(sys.argv[2])
setattr(lanes, name, count)  # read when the kernel is compiled (a frozen global)
from bench_jumps import c_loop, disk, timed
simulate_c, _ = c_loop()
if name == "LANES":
    sys_ = fs.SampledOscillator(1.0, 10.0, 1000.0, 0.01)
    x0, n, jumps, rounds = np.linspace(1.05, 8.15, 20000) * sys_.f0, 600, False, 40
else:
    sys_ = disk(1e-3)
    x0, n, jumps, rounds = np.linspace(1.05, 120.0, 20000) * sys_.f0, 30000, True, 5
run = lambda: fs.simulate_batch(sys_, x0, n_samples=n, engine="numba", jumps=jumps)
result = run()  # compile outside the timing
t_c = t_e = math.inf
for _ in range(rounds):
    t_c = min(t_c, timed(lambda: simulate_c(sys_, x0, n))[0])
    t_e = min(t_e, timed(run)[0])
digest = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in
                                 (result.x, result.v, result.integral, result.stop_index, result.diverge_index)))
print(json.dumps({"c": t_c, "engine": t_e, "digest": digest.hexdigest()}))
"""


def measure(name, count):
    with tempfile.TemporaryDirectory(prefix="fricsym-lanes-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run(
            [sys.executable, "-c", CHILD, name, str(count)],
            cwd=HERE,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=None)
    args = parser.parse_args(argv)
    emit("# Lane counts of the numba engine")
    emit()
    emit(
        f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at start. Each row: a fresh process, "
        "its own numba cache; C loop and engine timed in turns there."
    )
    emit()
    for name, counts, workload in (
        ("LANES", (2, 4, 8, 16), "p = 0.1, step path"),
        ("JUMP_LANES", (8, 16, 32), "disk at 1 kHz, jumps"),
    ):
        emit(f"### `{name}` ({workload})")
        emit()
        emit("| lanes | engine [ms] | C loop [ms] | vs C loop (higher = faster) | same bits |")
        emit("|---:|---:|---:|---:|---|")
        first = None
        for count in counts:
            m = measure(name, count)
            first = first or m["digest"]
            emit(
                f"| {count} | {m['engine'] * 1e3:.3g} | {m['c'] * 1e3:.3g} | {m['c'] / m['engine']:.3g} | "
                f"{m['digest'] == first} |"
            )
        emit()
    if args.output:
        with open(args.output, "w", encoding="utf-8") as out:
            out.write("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()

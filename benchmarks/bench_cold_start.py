"""Start-up cost of the numba engine in a new process, with numba's on-disk cache warm and empty.

Every number comes from a fresh interpreter (subprocess) with its own ``NUMBA_CACHE_DIR``:
one process with the cache empty (it compiles and writes the cache), then ``--runs``
processes with it warm; the tables give the median (and the minimum) of those. The
phases of a process, in order: ``import fricsym``; a small ``simulate_batch`` with
``engine="auto"`` (numpy: it never loads numba); ``import numba``; loading fricsym's numba
engine module (its lazy dispatchers); the first ``simulate_batch(..., engine="numba")``
(the load of the cached kernel, or the compile when the cache is empty); the same call
again; then a batch of the delayed loop (another kernel variant: one more cache load or
compile). The extra cost of the first numba batch is the sum of the three numba phases
minus the second batch. Wall time and the process's CPU time are both given: the machine
may be shared, and CPU time is what the process itself spent. Python's bytecode is cached
as after an install (the empty-cache process writes it).

*current* is this tree, *baseline* the revision ``--baseline`` (before the kernel's cache
was loaded without numba's full target set-up), both copied to a temporary folder and
measured in the same run. One more warm process of the current tree runs under
``python -X importtime`` to show what ``import numba`` itself consists of.

Run:  python benchmarks/bench_cold_start.py [--runs N] [--baseline REV] [--output benchmarks/RESULTS_cold_start.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _timing import LINES, emit, extract_package

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
marks = [(time.perf_counter(), time.process_time())]
def mark():
    marks.append((time.perf_counter(), time.process_time()))
import numpy as np
import fricsym as fs
mark()
s = fs.SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)
x0 = np.linspace(1.05, 8.15, 64) * s.f0
fs.simulate_batch(s, x0, n_samples=600, engine="auto")
mark()
small_loaded_numba = "numba" in sys.modules
import numba
mark()
from fricsym.engines import choose
choose.load_numba_engine()
mark()
fs.simulate_batch(s, x0, n_samples=600, engine="numba")
mark()
fs.simulate_batch(s, x0, n_samples=600, engine="numba")
mark()
fs.simulate_batch(s.with_(delay=1), x0, n_samples=600, engine="numba")
mark()
names = ("import_fricsym", "small_auto_batch", "import_numba", "engine_module", "first", "second", "other_variant")
out = {}
for i, name in enumerate(names):
    out[name] = marks[i + 1][0] - marks[i][0]
    out[name + "_cpu"] = marks[i + 1][1] - marks[i][1]
out.update(small_loaded_numba=small_loaded_numba,
           loaded=[m for m in ("scipy.linalg", "cffi", "numba.np.arraymath") if m in sys.modules])
print(json.dumps(out))
"""

PHASES = ("import_numba", "engine_module", "first")

PARTS = r"""
import json, time
import numpy as np
import fricsym as fs
s = fs.SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)
x0 = np.linspace(1.05, 8.15, 64) * s.f0
marks = [time.process_time()]
import numba
marks.append(time.process_time())
from numba.core import entrypoints
entrypoints.init_all()
marks.append(time.process_time())
from fricsym.engines import choose
choose.load_numba_engine()
marks.append(time.process_time())
from numba.core.registry import cpu_target
from numba.core.runtime import rtsys
rtsys.initialize(cpu_target.target_context)
marks.append(time.process_time())
import numba.np.arrayobj
marks.append(time.process_time())
import numpy.ma
marks.append(time.process_time())
fs.simulate_batch(s, x0, n_samples=600, engine="numba")
marks.append(time.process_time())
print(json.dumps([b - a for a, b in zip(marks, marks[1:])]))
"""

PART_NAMES = (
    "`import numba`",
    "numba's scan of the installed packages' entry points (at its first dispatcher)",
    "fricsym's engine module (24 lazy dispatchers of the core, the source hash)",
    "numba's runtime (NRT) initialisation: the kernel's arrays need it",
    "`numba.np.arrayobj`, imported to rebuild the environments of the kernel's np.empty/zeros/full/ones",
    "`numpy.ma`, imported by numba's typeof of an ndarray argument",
    "the rest of the first batch: reading the cache files, linking the machine code, the call",
)


def _env(tree: Path, cache: Path) -> dict:
    """This environment with ``tree`` on the path, ``cache`` as numba's cache and bytecode written."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    env.update(PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache))
    return env


def child(tree: Path, cache: Path, importtime=False):
    env = _env(tree, cache)
    command = [sys.executable] + (["-X", "importtime"] if importtime else []) + ["-c", CHILD]
    out = subprocess.run(command, check=True, capture_output=True, text=True, env=env, cwd=tree)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    for suffix in ("", "_cpu"):
        result["extra" + suffix] = sum(result[p + suffix] for p in PHASES) - result["second" + suffix]
    return (result, out.stderr) if importtime else result


def parts_child(tree: Path, cache: Path):
    env = _env(tree, cache)
    out = subprocess.run([sys.executable, "-c", PARTS], check=True, capture_output=True, text=True, env=env, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def prepare_trees(baseline: str, folder: Path) -> dict[str, Path]:
    """Copies of this tree's and the baseline's ``fricsym`` (numba caches by source path: separate caches)."""
    current = folder / "current"
    shutil.copytree(ROOT / "fricsym", current / "fricsym", ignore=shutil.ignore_patterns("__pycache__"))
    return {"current": current, "baseline": extract_package(baseline, folder / "baseline")}


def import_children(stderr: str, top: str = "numba", count: int = 8):
    """(name, cumulative ms) of the direct imports of ``top`` under ``-X importtime``, largest first,
    and the cumulative ms of ``top`` itself."""
    rows = []
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|")
        if not cumulative.strip().isdigit():
            continue
        rows.append((len(name) - len(name.lstrip()) - 1, name.strip(), int(cumulative) / 1e3))
    index = max(i for i, row in enumerate(rows) if row[1] == top)
    level, total = rows[index][0], rows[index][2]
    children = []
    for depth, name, ms in reversed(rows[:index]):
        if depth <= level:
            break
        if depth == level + 2:  # importtime indents two spaces per level
            children.append((name, ms))
    nested = {name: ms for depth, name, ms in rows[:index] if depth > level}
    return total, sorted(children, key=lambda c: -c[1])[:count], nested


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="warm-cache processes per tree (median)")
    parser.add_argument("--baseline", default="9ea0638", help="git revision to compare with")
    parser.add_argument("--output", type=Path, default=None, help="write the Markdown report here")
    args = parser.parse_args(argv)
    import numba
    import numpy

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    emit("# numba start-up in a fresh process")
    emit()
    emit(
        f"{platform.processor() or platform.machine()}; {os.cpu_count()} cores; load average {load:.1f} at start. "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}."
    )
    emit()
    emit(
        f"Command: `python benchmarks/bench_cold_start.py --runs {args.runs}`. *current*: this tree; *baseline*: "
        f"revision `{args.baseline}`. Warm cache: median (min) of {args.runs} fresh processes; empty cache: one "
        "process. The workload: 64 runs of 600 samples (the plain loop, p = 0.1)."
    )
    emit()
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        trees = prepare_trees(args.baseline, Path(folder))
        for name, tree in trees.items():
            cache = Path(folder) / f"cache_{name}"
            cold = child(tree, cache)  # empty cache: compiles and writes it
            results[name] = (cold, [child(tree, cache) for _ in range(args.runs)])
        _, stderr = child(trees["current"], Path(folder) / "cache_current", importtime=True)
        parts = [parts_child(trees["current"], Path(folder) / "cache_current") for _ in range(args.runs)]

    def med(runs, key):
        values = [r[key] for r in runs]
        return f"{statistics.median(values):.3f} ({min(values):.3f})"

    rows = [
        ("`import fricsym`", "import_fricsym"),
        ("first small batch, engine='auto' (numpy)", "small_auto_batch"),
        ("`import numba`", "import_numba"),
        ("fricsym's numba engine module (lazy dispatchers)", "engine_module"),
        ("first numba batch (cache load, call)", "first"),
        ("second numba batch", "second"),
        ("then a batch of another kernel variant (delay = 1: its cache load, call)", "other_variant"),
        ("**extra cost of the first numba batch** (the three numba phases - second)", "extra"),
    ]
    emit("## Warm on-disk cache")
    emit()
    emit("| phase (fresh process) | current: wall [s] | current: CPU [s] | baseline: wall [s] | baseline: CPU [s] |")
    emit("|---|---:|---:|---:|---:|")
    for label, key in rows:
        cells = [med(results[t][1], key + suffix) for t in ("current", "baseline") for suffix in ("", "_cpu")]
        emit(f"| {label} | " + " | ".join(cells) + " |")
    emit()
    for name in ("current", "baseline"):
        warm = results[name][1]
        emit(
            f"{name}: a small auto batch loaded numba: {warm[0]['small_loaded_numba']}; modules loaded by the "
            f"first numba batch: {', '.join(warm[0]['loaded']) or 'none of scipy.linalg, cffi, numba.np.arraymath'}."
        )
    extra = {t: statistics.median(r["extra"] for r in results[t][1]) for t in results}
    extra_cpu = {t: statistics.median(r["extra_cpu"] for r in results[t][1]) for t in results}
    emit()
    emit(
        f"Extra cost of the first numba batch, baseline / current: {extra['baseline'] / extra['current']:.1f}x "
        f"(wall), {extra_cpu['baseline'] / extra_cpu['current']:.1f}x (CPU)."
    )
    emit()
    emit("## Empty cache (the very first run: compile)")
    emit()
    emit("| tree | extra cost of the first numba batch: wall [s] | CPU [s] |")
    emit("|---|---:|---:|")
    for name in ("current", "baseline"):
        cold = results[name][0]
        emit(f"| {name} | {cold['extra']:.1f} | {cold['extra_cpu']:.1f} |")
    emit()
    emit("## Where the extra cost of the first numba batch goes (current, warm cache)")
    emit()
    emit(f"The same first batch, its steps done one by one; CPU time, median of {args.runs} fresh processes.")
    emit()
    emit("| step | CPU [ms] |")
    emit("|---|---:|")
    for i, label in enumerate(PART_NAMES):
        emit(f"| {label} | {statistics.median(p[i] for p in parts) * 1e3:.0f} |")
    emit(f"| total | {statistics.median(sum(p) for p in parts) * 1e3:.0f} |")
    emit()
    total, children, nested = import_children(stderr)
    emit("## What `import numba` consists of (current, warm, one process under `-X importtime`)")
    emit()
    emit(
        f"`import numba` took {total:.0f} ms under `-X importtime` (which inflates it); its largest direct "
        "imports, cumulative:"
    )
    emit()
    emit("| module | ms |")
    emit("|---|---:|")
    for name, ms in children:
        emit(f"| `{name}` | {ms:.0f} |")
    emit()
    optional = [(name, nested[name]) for name in ("coverage", "importlib.metadata", "scipy") if name in nested]
    emit(
        "Inside it, imported only because they are installed or needed by numba's own checks: "
        + ", ".join(f"`{name}` {ms:.0f} ms" for name, ms in optional)
        + "."
    )
    if args.output:
        args.output.write_text("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()

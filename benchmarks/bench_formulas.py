"""Cost of the derived formulas in a fresh process: import, first call, ``.expr``.

Every number is measured inside a new Python process (``time.perf_counter`` around the
statement), so nothing is cached in memory. Scenarios:

* ``import fricsym``, then ``fricsym.formulas`` (numpy, the generated module, the chapter
  modules);
* the first call of each formula alone, in its own process, after ``import fricsym.formulas``
  (goal: <= 50 ms each);
* the ten formulas of issue 13 plus ``parameters.disk_model()`` together, timed from just after
  ``import fricsym`` (so the lazy import of ``fricsym.formulas`` is included; goal: < 0.5 s);
* every public formula once, the same way (goal: < 2 s);
* ``.latex()``, ``.latex(expanded=True)`` and ``.expr`` of ``W`` (the last imports sympy);
* whether sympy was imported by the numeric calls;
* the formulas that iterate (the phase-resolved recursions), ms per call once loaded, on this
  tree and on ``--iterative-baseline`` (default ``main``; goal: <= 10 ms per call).

Each scenario runs on two trees: this one and a baseline (the commit given by ``--baseline``,
default the last commit before the generated module, exported with ``git archive``), which
derives every formula with sympy at its first call. A "fresh install" variant runs from a
copy without ``__pycache__`` and with bytecode writing off, so every module is compiled from
source as in the first process after ``pip install -e .``.

Run:  python benchmarks/bench_formulas.py [--output benchmarks/RESULTS_formulas.md] [--baseline REV]
      [--iterative-baseline REV] [--only-iterative]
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

from _timing import extract_package

ROOT = Path(__file__).resolve().parents[1]

#: the ten formulas of issue 13 with the arguments used there, then disk_model()
TEN = [
    ("W", (0.3, 0.01)),
    ("w", (1e-3, 0.01)),
    ("dominant_angle", (0.3,)),
    ("half_cycle_growth", (0.3,)),
    ("effective_viscous_damping", (1e-3, 10.0, 0.5)),
    ("critical_initial_position", (0.3, 1e-3)),
    ("critical_initial_position_delayed", (0.3, 1e-3)),
    ("critical_initial_position_damped", (0.3, 1e-3, 0.05)),
    ("neimark_sacker_gain", (0.1,)),
    ("pd_delayed_gain_limit", (0.1,)),
]

#: valid arguments of the composites (the generated formulas take theirs from their domains)
COMPOSITE_ARGS = {
    "critical_initial_position": (0.3, 1e-3),
    "critical_initial_position_delayed": (0.3, 1e-3),
    "delayed_dominant_root": (0.3,),
    "number_of_half_cycles_to_stop": (0.005, 0.3, 1e-3),
    "special_subset_gain": (3,),
    "continuous_equivalent_peak": (1.0, 0.5, 0.05, 6.0, 0.1),
    "continuous_half_cycles_to_stop": (1.0, 0.05, 0.1),
    "continuous_peak_map": (1.0, 0.05, 0.1),
    "critical_initial_position_equivalent": (0.3, 1e-3),
    "W_damped": (0.3, 0.05, 0.01),
    "w_damped": (1e-3, 0.05, 0.01),
    "critical_initial_position_damped": (0.3, 1e-3, 0.05),
    "flip_gain": (0.5,),
    "neimark_sacker_gain": (0.1,),
    "stability_limit_gain": (0.5,),
    "partial_period_response": (0.5, 0.2),
    "pd_delayed_gain_limit": (0.1,),
    "pd_stable": (0.5, 1.0),
    "reversal_fraction": (0.2, -0.5),
    "reversal_jump_factor": (2.0, 0.2, 0.3),
}

#: the iterative formulas and their arguments (p, psi[, delta]) over their stated ranges
ITERATIVE = [
    ("critical_initial_position_delayed", (p, p), {"method": "phase_resolved"})
    for p in (1e-8, 1e-5, 1e-4, 1.01e-4, 1e-3, 0.01, 0.1, 1.0, 2.0, 2.6, 4.0, 6.0)
] + [
    ("critical_initial_position_damped", (p, p, delta), {})
    for p, delta in ((1e-3, 0.0), (0.01, 0.0), (0.1, 0.0), (1.0, 0.0), (1.0, 0.3), (4.0, 0.0), (4.0, 0.7))
]

CHILD = r"""
import json, sys, time
job = json.loads(sys.argv[1])
t0 = time.perf_counter()
import fricsym as fs
t1 = time.perf_counter()
out = {"import_fricsym": t1 - t0}
if job["kind"] == "import":
    import numpy
    t2 = time.perf_counter()
    F = fs.formulas
    out["import_numpy"] = t2 - t1
    out["import_formulas"] = time.perf_counter() - t2
elif job["kind"] == "first_call":
    F = fs.formulas
    t2 = time.perf_counter()
    out["import_formulas"] = t2 - t1
    getattr(F, job["name"])(*job["args"])
    t3 = time.perf_counter()
    getattr(F, job["name"])(*job["args"])
    out["call"], out["second_call"] = t3 - t2, time.perf_counter() - t3
elif job["kind"] == "batch":
    F = fs.formulas
    for name, args in job["calls"]:
        getattr(F, name)(*args)
    if job["disk_model"]:
        fs.parameters.disk_model(1e-3)
    out["total"] = time.perf_counter() - t1
elif job["kind"] == "symbolic":
    F = fs.formulas
    t2 = time.perf_counter()
    short = F.W.latex()
    t3 = time.perf_counter()
    full = F.W.latex(expanded=True) if job["expanded_option"] else F.W.latex()
    t4 = time.perf_counter()
    F.W.expr
    t5 = time.perf_counter()
    F.critical_initial_position.methods["peak_map"].expr
    t6 = time.perf_counter()
    rebuild = []
    for name in sorted(F._GENERATED):
        f = F.formula(name)
        t = time.perf_counter()
        f.expr
        rebuild.append(time.perf_counter() - t)
    rebuild.sort()
    out.update(latex=t3 - t2, latex_expanded=t4 - t3, expr_first=t5 - t4, expr_second=t6 - t5,
               expr_median=rebuild[len(rebuild) // 2], expr_max=rebuild[-1], expr_count=len(rebuild))
elif job["kind"] == "iterative":
    F = fs.formulas
    name, args, kwargs = job["call"]
    try:
        getattr(F, name)(*args, **kwargs)  # loads what the call needs
        costs = []
        for _ in range(job["repeats"]):
            t = time.perf_counter()
            getattr(F, name)(*args, **kwargs)
            costs.append(time.perf_counter() - t)
        out["call"] = min(costs)
    except ValueError as exc:
        out["error"] = str(exc)[:40]
out["sympy_loaded"] = "sympy" in sys.modules
print(json.dumps(out))
"""


def run(tree: Path, job: dict, fresh_install: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    env["PYTHONPATH"] = str(tree)
    if fresh_install:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    done = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(job)], env=env, cwd=tree, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"child failed for {job}:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def best(tree, job, fresh_install, repeats):
    """Best of ``repeats`` fresh processes (the machine is shared; the minimum is the cost)."""
    results = [run(tree, job, fresh_install) for _ in range(repeats)]
    return {
        key: min(r[key] for r in results) if isinstance(results[0][key], float) else results[0][key]
        for key in results[0]
    }


def prepare_trees(baseline: str, folder: Path) -> dict[str, Path]:
    """This tree (without __pycache__, so 'fresh install' compiles from source) and the baseline."""
    trees = {}
    for name in ("current", "current_fresh"):  # current_fresh never gets bytecode
        shutil.copytree(ROOT / "fricsym", folder / name / "fricsym", ignore=shutil.ignore_patterns("__pycache__"))
        trees[name] = folder / name
    trees["baseline"] = extract_package(baseline, folder / "baseline")
    return trees


def public_calls(tree: Path) -> list:
    """(name, args) of every public formula of this tree's fricsym.formulas, valid arguments."""
    code = r"""
import json, fricsym.formulas as F
rows = []
for name in F.names():
    f = getattr(F, name)
    if hasattr(f, "_domains"):
        rows.append([name, [0.5 * (d[1] + d[2]) if d[0] == "open" else 0.05 for d in (f._domains[a] for a in f.args)]])
    else:
        rows.append([name, None])
print(json.dumps(rows))
"""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    rows = json.loads(
        subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    )
    return [(name, args if args is not None else list(COMPOSITE_ARGS[name])) for name, args in rows]


def iterative_section(emit, args, folder: Path):
    """ms per call of the iterative formulas, this tree against ``args.iterative_baseline``."""
    trees = {"current": ROOT, "baseline": extract_package(args.iterative_baseline, folder / "iterative_baseline")}
    emit(f"## The iterative formulas: ms per call once loaded (this tree and `{args.iterative_baseline}`)")
    emit()
    emit("Best of 3 calls after a first one, in a fresh process per call and tree; goal: <= 10 ms.")
    emit()
    emit(f"| call | current [ms] | `{args.iterative_baseline}` [ms] | ratio |")
    emit("|---|---:|---:|---:|")
    for name, call_args, kwargs in ITERATIVE:
        cells = []
        for tree in ("current", "baseline"):
            out = run(trees[tree], {"kind": "iterative", "call": [name, list(call_args), kwargs], "repeats": 3}, False)
            cells.append(out.get("call"))
            cells.append(out.get("error"))
        now, now_error, before, before_error = cells
        text = [
            f"{v * 1e3:.2f}" if v is not None else f"ValueError ({e})"
            for v, e in ((now, now_error), (before, before_error))
        ]
        ratio = f"{before / now:.0f}x" if now and before else "—"
        label = (
            f"`{name}({', '.join(f'{a:g}' for a in call_args)}{', ' if kwargs else ''}"
            f"{', '.join(f'{k}={v!r}' for k, v in kwargs.items())})`"
        )
        emit(f"| {label} | {text[0]} | {text[1]} | {ratio} |")
    emit()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=None, help="write the Markdown report here")
    parser.add_argument("--baseline", default="321664e", help="git revision that derives at first call")
    parser.add_argument("--repeats", type=int, default=3, help="fresh processes per measurement (best of)")
    parser.add_argument("--iterative-baseline", default="main", help="git revision for the iterative formulas")
    parser.add_argument("--only-iterative", action="store_true", help="measure the iterative formulas only")
    args = parser.parse_args(argv)
    lines = []

    def emit(text=""):
        print(text, flush=True)
        lines.append(text)

    import numpy
    import sympy

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    emit("# Formula start-up benchmarks")
    emit()
    emit(
        f"{platform.processor() or platform.machine()}; {os.cpu_count()} cores; load average {load:.1f} at start. "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, sympy {sympy.__version__}."
    )
    emit()
    if args.only_iterative:
        emit("Command: `python benchmarks/bench_formulas.py --only-iterative`.")
        emit()
        with tempfile.TemporaryDirectory() as folder:
            iterative_section(emit, args, Path(folder))
        if args.output is not None:
            args.output.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return
    emit(
        f"Command: `python benchmarks/bench_formulas.py`. Every time is measured inside a fresh process, "
        f"best of {args.repeats}; *baseline* is revision `{args.baseline}` (derives with sympy at the first call), "
        "*current* this tree (the committed generated module). *Fresh install*: compiled from source, "
        "no `__pycache__` (the first process after `pip install -e .`); *warm*: bytecode cached."
    )
    emit()
    with tempfile.TemporaryDirectory() as folder:
        trees = prepare_trees(args.baseline, Path(folder))
        calls = public_calls(trees["current"])
        # the warm runs need bytecode: one import of everything in each tree writes it
        for name in ("current", "baseline"):
            run(trees[name], {"kind": "batch", "calls": calls, "disk_model": True}, fresh_install=False)
        variants = [
            ("current, fresh install", "current_fresh", True),
            ("current, warm", "current", False),
            ("baseline, warm", "baseline", False),
        ]

        emit("## Import, the ten formulas + disk_model(), every public formula")
        emit()
        emit(
            "Ten formulas and all formulas: timed from just after `import fricsym`, so the import of "
            "`fricsym.formulas` (and of numpy) is included."
        )
        emit()
        emit(
            "| tree | `import fricsym` [ms] | then `import numpy` [ms] | then `fricsym.formulas` [ms] "
            f"| ten formulas + disk_model() [s] | all {len(calls)} public formulas [s] | sympy imported |"
        )
        emit("|---|---:|---:|---:|---:|---:|---|")
        totals = {}
        for label, tree, fresh in variants:
            imp = best(trees[tree], {"kind": "import"}, fresh, args.repeats)
            ten = best(trees[tree], {"kind": "batch", "calls": TEN, "disk_model": True}, fresh, args.repeats)
            every = best(trees[tree], {"kind": "batch", "calls": calls, "disk_model": False}, fresh, args.repeats)
            totals[label] = (ten["total"], every["total"])
            emit(
                f"| {label} | {imp['import_fricsym'] * 1e3:.1f} | {imp['import_numpy'] * 1e3:.1f} "
                f"| {imp['import_formulas'] * 1e3:.1f} | "
                f"{ten['total']:.3f} | {every['total']:.3f} | {ten['sympy_loaded'] or every['sympy_loaded']} |"
            )
        emit()
        for label in ("current, fresh install", "current, warm"):
            emit(
                f"Baseline / {label}: ten + disk_model() {totals['baseline, warm'][0] / totals[label][0]:.0f}x, "
                f"all formulas {totals['baseline, warm'][1] / totals[label][1]:.0f}x faster."
            )
        emit()

        emit("## First call of each formula alone, after `import fricsym.formulas`")
        emit()
        emit(
            "One fresh process per formula; the cost of the first call itself (goal: <= 50 ms), and of "
            "a second call of the slowest one (what the computation costs once everything is loaded)."
        )
        emit()
        emit("| tree | formulas | median [ms] | max [ms] | slowest | its second call [ms] |")
        emit("|---|---:|---:|---:|---|---:|")
        for label, tree, fresh in variants[:2] + [("baseline, warm (the ten only)", "baseline", False)]:
            chosen = TEN if tree == "baseline" else calls
            timings = {
                name: best(
                    trees[tree],
                    {"kind": "first_call", "name": name, "args": list(a)},
                    fresh,
                    1 if tree == "baseline" else args.repeats,
                )
                for name, a in chosen
            }
            costs = {name: t["call"] for name, t in timings.items()}
            slowest = max(costs, key=costs.get)
            emit(
                f"| {label} | {len(costs)} | {statistics.median(costs.values()) * 1e3:.2f} | "
                f"{costs[slowest] * 1e3:.2f} | `{slowest}` | {timings[slowest]['second_call'] * 1e3:.2f} |"
            )
        emit()

        emit("## Symbolic side of `W` (current tree, warm)")
        emit()
        sym = best(trees["current"], {"kind": "symbolic", "expanded_option": False}, False, args.repeats)
        emit(
            "| `.latex()` [ms] | `.latex()` again [ms] | first `.expr` (imports sympy) [ms] "
            f"| `.expr` of a second formula [ms] | then `.expr` of all {sym['expr_count']}: median [ms] | max [ms] |"
        )
        emit("|---:|---:|---:|---:|---:|---:|")
        emit(
            f"| {sym['latex'] * 1e3:.3f} | {sym['latex_expanded'] * 1e3:.3f} | {sym['expr_first'] * 1e3:.0f} "
            f"| {sym['expr_second'] * 1e3:.1f} | {sym['expr_median'] * 1e3:.2f} | {sym['expr_max'] * 1e3:.1f} |"
        )
        emit()
        emit(
            "`.latex()` needs no sympy (sympy wrote both strings at generation time); `.expr` imports sympy "
            "and rebuilds the expression from its stored `srepr`, without deriving (the first few pay for "
            "sympy's own lazy set-up)."
        )
        emit()
        iterative_section(emit, args, Path(folder))
    if args.output is not None:
        args.output.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()

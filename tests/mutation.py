"""Mutation check: does the suite catch small, real regressions of the package's source?

Run from the repository root (not collected by pytest: the file name does not start with
``test_``)::

    python tests/mutation.py                          # every mutant of fricsym/core/period.py
    python tests/mutation.py --module engines --sample 40
    python tests/mutation.py --module ch3 --sample 30 --seed 1
    python tests/mutation.py --list                   # the mutants, without running them
    python tests/mutation.py --forked --only "STICK_RTOL|sticks"   # the mutants whose key matches

Each mutant changes one node of the module's syntax tree:

* ``compare``: flips a comparison, < <-> <=, > <-> >=, == <-> !=;
* ``constant``: a numeric literal c becomes c + 1, and c * 2 (c - 1 for c = 0); for c = 1 the
  two are the same mutant, made once;
* ``branch``: the body of an ``if`` becomes ``pass``, or its test becomes True, or False
  (the same for a conditional expression ``a if t else b``);
* ``arith``: swaps + and - (binary, and the augmented += and -=).

For every mutant the whole checkout (``fricsym``, ``tests``, ``conftest.py``,
``pyproject.toml``) is copied into a temporary directory, the mutated source is written
there, and a fast focused subset of the suite runs against the copy (``PYTHONPATH`` and the
working directory point at the copy; the checkout's files are never touched). A mutant is
*killed* when a test fails (or the run exceeds its time limit: a mutant that loops forever is
caught too); it *survives* when every test passes. The numba engine compiles the same core
functions, so the subsets run the numpy paths only (``-m "not requires_numba"``, and
``NUMBA_DISABLE_JIT=1`` in case a test reaches numba anyway): no compiled kernel of the
unmutated source is reused for a mutant.

``EQUIVALENT`` lists the mutants that cannot change what the module computes, each with the
reason; they are reported apart and do not count as survivors. A mutant's key is
``function: kind: original -> mutated #n`` (n counts identical keys in the function), so
the list does not depend on line numbers.
"""

from __future__ import annotations

import argparse
import ast
import copy
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: module -> (source file, the focused tests that exercise it)
TARGETS = {
    "period": (
        "fricsym/core/period.py",
        ["tests/test_period_step_mutants.py", "tests/test_period_step.py", "tests/test_oracle.py"],
    ),
    "engines": (
        "fricsym/engines/numpy_engine.py",
        ["tests/test_simulation_exact.py", "tests/test_period_step.py", "tests/test_simulation_batch.py"],
    ),
    "ch3": ("fricsym/formulas/ch3.py", ["tests/test_ch3_formulas.py"]),
    "ch5": ("fricsym/formulas/ch5.py", ["tests/test_ch5.py"]),
}

_EVENT_ROW = (
    "the v and c entries of a velocity-zero record row are never read: a Trajectory takes kind, t and x "
    "of the event rows, and the dense output reads only the piece rows"
)

_BOUNDARY = (
    "a switch between two forms of (g, g', G) both within the pinned ulps: only the boundary value itself "
    "takes the other form"
)

_HORIZON = (
    "the horizon slack: a zero past the horizon (the interval's end plus the snap) is beyond the interval "
    "whether it is returned or replaced by inf"
)
_SAME_VALUE = (
    "two closed forms of one value (the first zero), within the pinned 2 ulps of "
    "tests/test_period_step.py::test_first_velocity_zero_to_a_few_ulps on the mutant"
)

_CONSTANT_TARGET = "r_start + 0.0 t == r_start for every finite t (up to the sign of a zero, which y - r does not see)"

_UNREAD_HELD = (
    "a plain loop (delay 0, no latency, measured velocity) then keeps x_j, v_j as its held sample, which "
    "it never reads: velocity_estimate, the delayed force and rests_for_good read it only in those variants"
)

#: mutants that cannot change behaviour, with the reason (keys as printed by ``--list``)
EQUIVALENT = {
    # -- fricsym/core/period.py
    "flow_coefficients: branch: if alpha == 0.0 and w2 == 0.0 -> if False #1": (
        "b = k = 0 then takes the Taylor series, whose terms beyond the first vanish for alpha = w2 = 0: "
        "it returns the same tau, 1.0, 0.5 tau^2 bit for bit"
    ),
    "flow_coefficients: branch: if alpha == 0.0 and w2 == 0.0: <body> -> if ...: pass #1": (
        "without the shortcut's return, b = k = 0 falls through to the Taylor series: the same bits "
        "(as for the shortcut's test made False)"
    ),
    "flow_coefficients: constant: 0.0 -> -1.0 #1": (
        "alpha == -1.0 never holds (alpha = b/(2m) >= 0): b = k = 0 then takes the Taylor series, "
        "bit for bit the same as the shortcut (as for the shortcut's test made False)"
    ),
    "flow_coefficients: constant: 0.0 -> -1.0 #2": "w2 == -1.0 never holds (w2 = k/m >= 0): as for alpha == -1.0",
    # the switches between two forms of (g, g', G) that are both within the pinned accuracy
    # (tests/test_period_step.py::test_flow_coefficients_to_a_few_ulps_of_the_natural_scales): a flipped
    # comparison moves only its boundary value itself to the other form
    "flow_coefficients: compare: a_tau <= 1.0 -> a_tau < 1.0 #1": _BOUNDARY,
    "flow_coefficients: compare: w2 * tau * tau <= 1.0 -> w2 * tau * tau < 1.0 #1": _BOUNDARY,
    "flow_coefficients: compare: h <= 0.5 -> h < 0.5 #1": _BOUNDARY,
    "flow_coefficients: compare: beta * tau < 0.5 -> beta * tau <= 0.5 #1": _BOUNDARY,
    "flow_coefficients: arith: SERIES_TERMS + 2 -> SERIES_TERMS - 2 #1": (
        "four terms fewer: the first dropped term is below 2^24/24! = 2.7e-17 of the natural scale, within "
        "the pinned ulps (the test above passes on the mutant)"
    ),
    "flow_coefficients: constant: 2 -> 3 #2": "one more series term: as SERIES_TERMS 26 -> 27",
    "flow_coefficients: constant: 2 -> 4 #2": "two more series terms: as SERIES_TERMS 26 -> 27",
    "first_velocity_zero: compare: v0 > 0.0 -> v0 >= 0.0 #1": "v0 == 0.0 has returned inf above: v0 is never 0 here",
    "first_velocity_zero: arith: alpha + beta -> alpha - beta #1": (
        "alpha - beta = alpha - sqrt(alpha^2 - w2) > 0 wherever w2 > 0, as alpha + beta; at w2 = 0 the skipped "
        "branch gives r1 = -0.0 instead of 0.0, and c + (-0.0) v0 == c + 0.0 v0 (a zero sum is 0 either way)"
    ),
    "first_velocity_zero: constant: 0.0 -> -1.0 #5": (
        "max(alpha^2 - beta2, -1.0): alpha^2 - beta2 = w2 >= 0 up to one rounding (beta2 is passed factorised), "
        "so the floor only matters for a result of -1 ulp, which moves r1 = -w2/(alpha + beta) by an ulp of alpha"
    ),
    # the horizon test only skips a division for a zero certainly beyond the horizon; step_interval treats
    # such a zero (returned or inf) alike, since its horizon is the interval's end plus the snap
    "first_velocity_zero: compare: abs(v0) > abs(denominator) * horizon * (1.0 + 1e-11) -> abs(v0) >= abs("
    "denominator) * horizon * (1.0 + 1e-11) #1": _HORIZON,
    "first_velocity_zero: constant: 1e-11 -> 2e-11 #1": _HORIZON,
    # the log form and log1p(y)/(2 beta) agree to rounding from y = 1e15 on (log1p(y) = log(y) there); the
    # log form is needed only where rho overflows (tests/test_period_step.py, the overflow cases)
    "first_velocity_zero: compare: y > 1000000000000000.0 -> y >= 1000000000000000.0 #1": _SAME_VALUE,
    "first_velocity_zero: constant: 1000000000000000.0 -> 1000000000000001.0 #1": _SAME_VALUE,
    "first_velocity_zero: constant: 1000000000000000.0 -> 2000000000000000.0 #1": _SAME_VALUE,
    # log1p(y)/(2 beta) and rho log1p(y)/y are the same value for y > 0 (y = 2 beta rho): the split only
    # keeps the division by y away from y = 0, which the y != 0 test guards (its mutants are killed)
    "first_velocity_zero: branch: if y > 1.0: <body> -> if ...: pass #1": _SAME_VALUE,
    "first_velocity_zero: branch: if y > 1.0 -> if False #1": _SAME_VALUE,
    "first_velocity_zero: compare: y > 1.0 -> y >= 1.0 #1": _SAME_VALUE,
    "first_velocity_zero: constant: 1.0 -> 2.0 #2": _SAME_VALUE,
    "first_velocity_zero: compare: v0 > 0.0 -> v0 >= 0.0 #2": "v0 == 0.0 has returned above: v0 is never 0 here",
    "first_velocity_zero: compare: q > 0.0 -> q >= 0.0 #1": "q == 0.0 has returned above: q is never 0 here",
    "step_interval: compare: t_zero >= remaining - snap -> t_zero > remaining - snap #1": (
        "a zero exactly SNAP_RTOL t_s before the end: placed on the end (original) or taken there with a "
        "last piece of 1e-12 t_s from rest (mutant); both end at rest at the same x to rounding"
    ),
    "step_interval: branch: if elapsed == 0.0 -> if False #1": (
        "the precomputed (g, g', G) at the duration are flow_coefficients at the duration: recomputing them "
        "for remaining == duration gives the same bits"
    ),
    "step_interval: constant: 0.0 -> -1.0 #7": "elapsed >= 0 is never -1.0: the coefficients are recomputed, "
    "the same bits (as the test made False)",
    "advance_sample: compare: tau > 0.0 -> tau >= 0.0 #2": _UNREAD_HELD,
    "advance_sample: branch: if delay != 0 or tau > 0.0 or vc.difference != 0.0 -> if True #1": _UNREAD_HELD,
    # delay is 0 or 1, tau >= 0 and the difference flag 0.0 or 1.0: each of these tests is always true,
    # so that a plain loop stores the held sample it never reads (as above)
    "advance_sample: constant: 0 -> -1 #2": _UNREAD_HELD,
    "advance_sample: constant: 0.0 -> -1.0 #2": _UNREAD_HELD,
    "advance_sample: constant: 0.0 -> -1.0 #3": _UNREAD_HELD,
    "step_interval: compare: t_zero <= remaining + snap -> t_zero < remaining + snap #1": (
        "a zero exactly SNAP_RTOL t_s past the end: snapped onto it (original) or left 1e-12 t_s beyond with "
        "a speed of rounding size (mutant); the next period's first piece reaches the same zero"
    ),
    "step_interval: branch: if stuck -> if True #1": (
        "s = 0 after every zero: the next piece tests the stick again and, when it does not stick, takes "
        "s = sign(f_u - k x), the value the else branch gives"
    ),
    "reference_at: branch: if r_velocity == 0.0: <body> -> if ...: pass #1": _CONSTANT_TARGET,
    "reference_at: branch: if r_velocity == 0.0 -> if False #1": _CONSTANT_TARGET,
    "control_law: constant: 0.0 -> -1.0 #1": "k_i >= 0 (SampledOscillator validates it): k_i != -1.0 holds "
    "wherever k_i != 0.0 does, and at k_i = 0 the term subtracts 0 * I",
    "control_law: branch: if k_i != 0.0 -> if True #1": (
        "at k_i = 0 the term subtracts 0 * I: the same f for every finite I (I sums samples |y| below the "
        "escape bound), except that -0.0 may become +0.0, a sign no caller reads (sign(+-0) = 0, sticks "
        "takes |f - k x|)"
    ),
    "control_law: branch: if compensation != 0.0 -> if True #1": (
        "at f_hat_C = 0 the term adds 0 * sgn(v_hat): the same f, up to the sign of a zero force, which "
        "no caller reads (as for the integral term)"
    ),
    "control_law: constant: 0.0 -> -1.0 #2": "f_hat_C >= 0 (SampledOscillator validates it): "
    "f_hat_C != -1.0 holds wherever f_hat_C != 0.0 does, and at 0 the term adds 0 * sgn(v_hat)",
    "step_interval: constant: 0.0 -> 1.0 #9": _EVENT_ROW,
    "step_interval: constant: 0.0 -> -1.0 #9": _EVENT_ROW,
    "step_interval: constant: 0.0 -> 1.0 #10": _EVENT_ROW,
    "step_interval: constant: 0.0 -> -1.0 #10": _EVENT_ROW,
    "step_interval: constant: 0.0 -> 1.0 #12": _EVENT_ROW,
    "step_interval: constant: 0.0 -> -1.0 #12": _EVENT_ROW,
    "step_interval: constant: 0.0 -> 1.0 #13": _EVENT_ROW,
    "step_interval: constant: 0.0 -> -1.0 #13": _EVENT_ROW,
    "first_velocity_zero: compare: denominator > 0.0 -> denominator >= 0.0 #1": (
        "denominator == 0.0 has returned inf just before: here the denominator is never 0"
    ),
    "<module>: constant: 26 -> 27 #1": (
        "SERIES_TERMS (equivalent within rounding): the series runs only where alpha tau <= 1 and "
        "w2 tau^2 <= 1, and term n of the sums (g/tau, g', G/tau^2, of scale 1) is at most n 2^n/n!, "
        "below 4e-19 from n = 27 on: more terms move a result by less than the few ulps of its natural "
        "scale (tau, 1, tau^2) that flow_coefficients documents (bit-identical at 20000 random points)"
    ),
    "<module>: constant: 26 -> 52 #1": "SERIES_TERMS: as for 26 -> 27 (terms 27 to 53 are all below 4e-19)",
    "<module>: constant: 0.0 -> -1.0 #1": (
        "REC_PIECE: the record kinds are labels, compared only by name (fricsym/simulation/exact.py); "
        "-1 is still distinct from REC_EVENT and REC_EVENT_STUCK"
    ),
    "<module>: constant: 2.0 -> 3.0 #1": "REC_EVENT_STUCK: a label compared by name, still distinct (as REC_PIECE)",
    "<module>: constant: 2.0 -> 4.0 #1": "REC_EVENT_STUCK: a label compared by name, still distinct (as REC_PIECE)",
}

COMPARE_FLIPS = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
}
ARITH_SWAPS = {ast.Add: ast.Sub, ast.Sub: ast.Add}


@dataclass
class Mutant:
    key: str
    line: int
    path: tuple  # field path from the module node to the mutated node
    kind: str
    change: object  # what to do at the node (see ``_apply``)


def _numeric(node):
    return isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool)


def _is_docstring(parent, node):
    return (
        isinstance(parent, (ast.Module, ast.FunctionDef, ast.ClassDef))
        and parent.body
        and parent.body[0] is node
        and isinstance(node, ast.Expr)
        and isinstance(node.value, ast.Constant)
    )


def _walk(node, path=(), func="<module>"):
    """Yield (node, path, enclosing function) for every node, skipping docstrings, __all__ and annotations."""
    yield node, path, func
    if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
        func = node.name if func == "<module>" else f"{func}.{node.name}"
    for field, value in ast.iter_fields(node):
        if field in ("annotation", "returns", "decorator_list"):
            continue
        items = value if isinstance(value, list) else [value]
        for index, child in enumerate(items):
            if not isinstance(child, ast.AST) or _is_docstring(node, child):
                continue
            if isinstance(child, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in child.targets
            ):
                continue
            step = (field, index) if isinstance(value, list) else (field, None)
            yield from _walk(child, path + (step,), func)


def mutants(tree):
    """Every mutant of ``tree`` (a parsed module), in source order."""
    found, seen = [], {}

    def add(func, kind, before, after, node, path, change):
        base = f"{func}: {kind}: {before} -> {after}"
        seen[base] = seen.get(base, 0) + 1
        found.append(Mutant(f"{base} #{seen[base]}", getattr(node, "lineno", 0), path, kind, change))

    for node, path, func in _walk(tree):
        text = ast.unparse(node) if isinstance(node, (ast.expr, ast.stmt)) else ""
        if isinstance(node, ast.Compare):
            for i, op in enumerate(node.ops):
                if type(op) in COMPARE_FLIPS:
                    new = copy.deepcopy(node)
                    new.ops[i] = COMPARE_FLIPS[type(op)]()
                    add(func, "compare", text, ast.unparse(new), node, path, ("replace", new))
        elif _numeric(node):
            c = node.value
            for value in dict.fromkeys((c + 1, c * 2 if c != 0 else c - 1)):  # c = 1: one mutant, not two
                add(func, "constant", repr(c), repr(value), node, path, ("replace", ast.Constant(value)))
        elif isinstance(node, ast.If):
            test = ast.unparse(node.test)
            add(func, "branch", f"if {test}: <body>", "if ...: pass", node, path, ("body_pass", None))
            for value in (True, False):
                add(func, "branch", f"if {test}", f"if {value}", node, path, ("test", value))
        elif isinstance(node, ast.IfExp):
            for value in (True, False):
                new = copy.deepcopy(node)
                new.test = ast.Constant(value)
                add(func, "branch", text, ast.unparse(new), node, path, ("replace", new))
        elif isinstance(node, ast.BinOp) and type(node.op) in ARITH_SWAPS:
            new = copy.deepcopy(node)
            new.op = ARITH_SWAPS[type(node.op)]()
            add(func, "arith", text, ast.unparse(new), node, path, ("replace", new))
        elif isinstance(node, ast.AugAssign) and type(node.op) in ARITH_SWAPS:
            new = copy.deepcopy(node)
            new.op = ARITH_SWAPS[type(node.op)]()
            add(func, "arith", text, ast.unparse(new), node, path, ("replace", new))
    return found


def _apply(tree, mutant):
    """A mutated copy of ``tree``."""
    tree = copy.deepcopy(tree)
    parent, node = None, tree
    for field, index in mutant.path:
        parent, last = node, (field, index)
        node = getattr(node, field) if index is None else getattr(node, field)[index]
    action, payload = mutant.change
    if action == "body_pass":
        node.body = [ast.Pass()]
        return ast.fix_missing_locations(tree)
    if action == "test":
        node.test = ast.Constant(payload)
        return ast.fix_missing_locations(tree)
    field, index = last
    replacement = copy.deepcopy(payload)
    if index is None:
        setattr(parent, field, replacement)
    else:
        getattr(parent, field)[index] = replacement
    return ast.fix_missing_locations(tree)


def _copy_checkout(dest):
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", "*.nbi", "*.nbc")
    shutil.copytree(ROOT / "fricsym", dest / "fricsym", ignore=ignore)
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=ignore)
    for name in ("conftest.py", "pyproject.toml"):
        shutil.copy2(ROOT / name, dest / name)


def _run_tests(dest, tests, timeout):
    env = dict(os.environ, PYTHONPATH=str(dest), NUMBA_DISABLE_JIT="1", PYTHONDONTWRITEBYTECODE="1")
    command = [
        sys.executable,
        "-m",
        "pytest",
        *tests,
        "-x",
        "-q",
        "-p",
        "no:randomly",
        "-m",
        "not requires_numba",
        "-o",
        "addopts=-p no:cacheprovider",
    ]
    try:
        result = subprocess.run(command, cwd=dest, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout"
    if result.returncode == 0:
        return "passed"
    if result.returncode == 1:
        return "failed"
    return f"error {result.returncode}: {result.stdout[-400:]}{result.stderr[-400:]}"


def _module_name(source_path):
    return source_path[:-3].replace("/", ".")


def _run_forked(source_path, mutated_tree, tests, timeout):
    """Run ``tests`` in a forked child in which the module holds the mutant (nothing is written).

    The parent has imported the package and the test modules once; the child executes the
    mutated source in the module's namespace and rebinds every name other modules imported
    from it (``from ..core.period import step_interval``), so that every caller runs the mutant.
    Classes keep their identity (no mutant changes a class body's behaviour: annotations and
    docstrings are not mutated); a changed constant replaces the old one where another module
    imported it or bound it as a default argument.
    """
    import pytest

    pid = os.fork()
    if pid == 0:  # the child
        status = 3
        try:
            module = sys.modules[_module_name(source_path)]
            old = dict(vars(module))
            code = compile(mutated_tree, f"<mutant of {source_path}>", "exec")
            exec(code, vars(module))
            for name, value in old.items():
                if isinstance(value, type):
                    setattr(module, name, value)
            swaps = {
                id(value): getattr(module, name)
                for name, value in old.items()
                if not isinstance(value, type) and getattr(module, name) is not value and not name.startswith("__")
            }
            for other in list(sys.modules.values()):
                namespace = getattr(other, "__dict__", None)
                if not isinstance(namespace, dict):
                    continue
                for name, value in list(namespace.items()):
                    if other is not module and id(value) in swaps:
                        namespace[name] = swaps[id(value)]
                    for function in [value] + list(vars(value).values()) if isinstance(value, type) else [value]:
                        defaults = getattr(function, "__defaults__", None)  # a constant bound as a default
                        if isinstance(defaults, tuple) and any(id(d) in swaps for d in defaults):
                            function.__defaults__ = tuple(swaps.get(id(d), d) for d in defaults)
                        kwdefaults = getattr(function, "__kwdefaults__", None)
                        if isinstance(kwdefaults, dict) and any(id(d) in swaps for d in kwdefaults.values()):
                            function.__kwdefaults__ = {k: swaps.get(id(d), d) for k, d in kwdefaults.items()}
            sys.stdout = sys.stderr = open(os.devnull, "w")
            status = int(
                pytest.main(
                    [
                        *tests,
                        "-x",
                        "-q",
                        "-p",
                        "no:randomly",
                        "-m",
                        "not requires_numba",
                        "-o",
                        "addopts=-p no:cacheprovider",
                    ]
                )
            )
        except BaseException:  # a mutant that breaks the import or the collection is caught
            status = 4
        finally:
            os._exit(status)
    deadline = time.monotonic() + timeout
    while True:
        done, code = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(code)
            return "passed" if code == 0 else "failed"
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            return "timeout"
        time.sleep(0.02)


def _mutant_timeout(minimum, baseline_seconds):
    """Seconds a mutant may run: at least ``minimum``, and 5 times the unmutated run.

    On a loaded machine the unmutated run itself can take minutes; a fixed limit would then
    count slow but passing mutants as killed.
    """
    timeout = max(minimum, 5.0 * baseline_seconds)
    print(f"unmutated run: {baseline_seconds:.0f} s; a mutant is killed by timeout after {timeout:.0f} s", flush=True)
    return timeout


def _run_copies(args, source_path, tests, tree, chosen, results):
    """Every mutant in a copy of the checkout, the tests in a fresh interpreter (the default)."""
    with tempfile.TemporaryDirectory(prefix="fricsym-mutation-") as tmp:
        copies = []
        for worker in range(args.jobs):
            dest = Path(tmp) / f"copy{worker}"
            _copy_checkout(dest)
            copies.append(dest)
        check = subprocess.run(
            [sys.executable, "-c", "import fricsym; print(fricsym.__file__)"],
            cwd=copies[0],
            env=dict(os.environ, PYTHONPATH=str(copies[0])),
            capture_output=True,
            text=True,
        )
        assert check.stdout.strip().startswith(str(copies[0])), f"the copy is not the package imported: {check.stdout}"
        (copies[0] / source_path).write_text(ast.unparse(tree))  # the unmutated, unparsed source must pass first
        started = time.monotonic()
        baseline = _run_tests(copies[0], tests, args.timeout * 3)
        assert baseline == "passed", f"the focused tests fail on the unmutated copy: {baseline}"
        timeout = _mutant_timeout(args.timeout, time.monotonic() - started)
        queue = list(enumerate(chosen, 1))
        lock = threading.Lock()

        def work(dest):
            while True:
                with lock:
                    if not queue:
                        return
                    n, m = queue.pop(0)
                (dest / source_path).write_text(ast.unparse(_apply(tree, m)))
                status = _run_tests(dest, tests, timeout)
                flag = {"passed": "SURVIVED", "failed": "killed", "timeout": "killed (timeout)"}.get(status, status)
                if m.key in EQUIVALENT:
                    flag += " [listed equivalent]"
                with lock:
                    results[m.key] = status
                    print(f"[{n}/{len(chosen)}] line {m.line}: {m.key}: {flag}", flush=True)

        threads = [threading.Thread(target=work, args=(dest,)) for dest in copies]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()


def _main_forked(args, source_path, tests, tree, chosen):
    """Every mutant in a forked child of this process (``--forked``): no start-up cost per mutant."""
    import importlib

    import pytest

    os.environ["NUMBA_DISABLE_JIT"] = "1"
    sys.path.insert(0, str(ROOT / "tests"))
    importlib.import_module(_module_name(source_path))
    for name in (
        "fricsym",
        "fricsym.simulation",
        "fricsym.analysis",
        "fricsym.formulas",
        "hypothesis",
        "scipy.linalg",
        "scipy.optimize",
        "matplotlib.pyplot",
        "oracle",
    ):  # imported once, in the parent
        importlib.import_module(name)
    del pytest  # imported here too: the children only collect and run
    started = time.monotonic()
    baseline = _run_forked(source_path, tree, tests, args.timeout * 3)
    assert baseline == "passed", f"the focused tests fail on the unmutated source: {baseline}"
    timeout = _mutant_timeout(args.timeout, time.monotonic() - started)
    results = {}
    for n, m in enumerate(chosen, 1):
        status = _run_forked(source_path, _apply(tree, m), tests, timeout)
        results[m.key] = status
        flag = {"passed": "SURVIVED", "failed": "killed", "timeout": "killed (timeout)"}[status]
        print(
            f"[{n}/{len(chosen)}] line {m.line}: {m.key}: {flag}"
            + (" [listed equivalent]" if m.key in EQUIVALENT else ""),
            flush=True,
        )
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--module", choices=sorted(TARGETS), default="period")
    parser.add_argument("--sample", type=int, default=0, help="run a random sample of this many mutants (0: all)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sample")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per mutant before it counts as killed")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at the same time (one copy each)")
    parser.add_argument(
        "--forked",
        action="store_true",
        help="run each mutant in a fork of this process instead of a copy of the checkout (faster)",
    )
    parser.add_argument("--only", default="", help="run only the mutants whose key matches this regular expression")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    args = parser.parse_args(argv)
    source_path, tests = TARGETS[args.module]
    tree = ast.parse((ROOT / source_path).read_text())
    every = mutants(tree)
    pool = [m for m in every if re.search(args.only, m.key)] if args.only else every
    chosen = pool if not args.sample else random.Random(args.seed).sample(pool, min(args.sample, len(pool)))
    chosen.sort(key=lambda m: m.line)
    if args.list:
        for m in chosen:
            print(f"{m.line:4d}  {m.key}{'   [equivalent]' if m.key in EQUIVALENT else ''}")
        print(f"{len(chosen)} of {len(every)} mutants")
        return 0
    tests = [t for t in tests if (ROOT / t).exists()]
    results = {}
    start = time.perf_counter()
    if args.forked:
        os.chdir(ROOT)
        results = _main_forked(args, source_path, tests, tree, chosen)
    else:
        _run_copies(args, source_path, tests, tree, chosen, results)
    survivors = [m for m in chosen if results[m.key] == "passed" and m.key not in EQUIVALENT]
    equivalent = [m for m in chosen if results[m.key] == "passed" and m.key in EQUIVALENT]
    errors = [(m, results[m.key]) for m in chosen if results[m.key].startswith("error")]
    counted = len([m for m in chosen if m.key not in EQUIVALENT])
    print(
        f"\n{source_path}: {len(chosen)} mutants ({len(every)} in all), {len(equivalent)} equivalent (listed), "
        f"{len(survivors)} survived of {counted}: survival rate {len(survivors) / max(counted, 1):.1%} "
        f"({time.perf_counter() - start:.0f} s)"
    )
    for m in survivors:
        print(f"  survivor: line {m.line}: {m.key}")
    for m in chosen:
        if results[m.key] == "timeout":
            print(f"  killed by timeout (check it is not just a slow machine): line {m.line}: {m.key}")
    for m, status in errors:
        print(f"  error: line {m.line}: {m.key}: {status}")
    listed_killed = [m for m in chosen if m.key in EQUIVALENT and m not in equivalent]
    for m in listed_killed:
        print(f"  listed as equivalent but killed (remove it from EQUIVALENT): {m.key}")
    return 1 if survivors or listed_killed else 0


if __name__ == "__main__":
    sys.exit(main())

"""The compiled engine: ``numba.njit`` applied to the scalar core and the lane loop, unchanged.

Imported only when the numba engine is used (``choose.load_numba_engine``), so that the
package works without numba and ``import fricsym`` does not pay for it.

How the same functions are compiled: numba resolves a function's global names when it
compiles it, so each plain-Python function of ``fricsym.core.period`` and
``fricsym.engines.lanes`` is rebuilt from its own code object with a copy of its module's
globals in which the other kernels are replaced by their compiled dispatchers, and the
copy is passed to ``njit``. The plain-Python originals stay untouched (``simulate`` runs
them), and both paths execute the same source lines.

Specialisation without copies: numba takes module globals as compile-time constants, so
the copies of ``run_lanes`` freeze, per variant, ``lanes.FIXED_DELAY``, ``FIXED_DECIDE``,
``FIXED_PARABOLIC`` (b = k = 0) and ``FIXED_VARIANTS`` (which of latency, integral action,
quantiser are present), so that the compiler drops the branches of the other cases. The core
functions are inlined into ``run_lanes`` (``inline="always"``), so that the literal
``record=False`` it passes to ``core.period.advance_sample`` removes the record path from
the machine code (the batch engine never records; that made it 2.5x faster). The core's
own namespace is copied only to point its calls at the compiled dispatchers.

Start-up: only ``run_lanes`` variants are called from Python, each with one fixed type
signature (float64 arrays, int64, ``PeriodConstants`` and ``VariantConstants``, named tuples
of 10 and 14 floats, a bool), compiled on first use
with ``cache=True``: one cache lookup and load per variant used, no type-dependent
recompilation; the core's dispatchers are only compiled when a variant is. The cache files
are named with a hash of the core's and the lanes' sources, because numba checks only the
timestamp of a function's own file and would otherwise load a kernel compiled against an
older core. A cached variant is loaded without numba's full target set-up (``_KernelCache``),
so what remains of the first call is numba's own import (see
``benchmarks/bench_cold_start.py``). A variant's compile, on a cache miss, runs with numba's
inliner copying each inlined function's blocks with one memo (``_one_scope_copies``): the first
variant of a process 12-19 s instead of 28-41 s (``benchmarks/RESULTS_compile.md``). numba stores the
machine code next to the source in ``__pycache__`` when that is writable, otherwise in the
user-wide cache directory (or ``NUMBA_CACHE_DIR``). Under ``NUMBA_DISABLE_JIT=1`` the kernels are
the Python functions themselves. No sympy here.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import hashlib
import types

import numpy as np
from numba import njit
from numba.core import inline_closurecall, ir, typeinfer
from numba.core import types as nt
from numba.core.caching import FunctionCache
from numba.core.compiler_lock import global_compiler_lock
from numba.core.errors import NumbaError
from numba.core.runtime import rtsys

from ..core import _generated_jump, jump, period
from . import lanes

__all__ = ["run", "run_until_decided", "run_lanes_variant", "kernel_loaded", "kernels", "LANES", "MAX_PIECES"]

LANES = lanes.LANES
MAX_PIECES = period.MAX_PIECES

_OPTIONS = dict(nogil=True, error_model="numpy")

_CORE = (
    "sign",
    "sticks",
    "_phi1",
    "flow_coefficients",
    "first_velocity_zero",
    "_record",
    "step_interval",
    "quantise",
    "reference_at",
    "velocity_estimate",
    "control_law",
    "controller_forces",
    "rests_for_good",
    "splits_period",
    "advance_sample",
    "escaped",
)

_f8 = nt.float64
_vec = nt.Array(_f8, 1, "C")
_ivec = nt.Array(nt.int64, 1, "C")
_RUN_LANES_SIGNATURE = nt.int64(
    _vec,
    _vec,
    _vec,
    _vec,
    _vec,
    _vec,
    _vec,
    _vec,
    _ivec,
    nt.int64,
    nt.NamedUniTuple(_f8, 10, period.PeriodConstants),
    nt.NamedUniTuple(_f8, 14, period.VariantConstants),
    nt.boolean,
    _ivec,
    _ivec,
    nt.Array(_f8, 2, "C"),
)
_NO_EIGENVECTOR = np.zeros((1, 4))  # ``u`` of the kernels without the escape test (not read)


_INLINE = "always"
_NOT_INLINED = ("flow_coefficients", "_phi1")  # large and off the hot path (zeros inside a period): compile time


def _jit(function, sigs=None, inline="never"):
    """njit with the on-disk cache; in memory only when no cache location is writable."""
    options = dict(_OPTIONS, inline=inline)
    try:
        return njit(sigs, cache=True, **options)(function) if sigs else njit(cache=True, **options)(function)
    except (RuntimeError, NumbaError):  # neither the source tree nor a user cache dir writable
        return njit(sigs, cache=False, **options)(function) if sigs else njit(cache=False, **options)(function)


class _KernelCache(FunctionCache):
    """numba's on-disk cache of one ``run_lanes`` variant, loaded without numba's full target set-up.

    numba refreshes its CPU target before every cache load: it imports and registers all its
    implementations (the scipy.linalg that its BLAS check imports, cffi's C parser, ...),
    most of the first call of a process (``benchmarks/bench_cold_start.py``). A cached kernel
    needs none of that, only its machine code and numba's runtime (NRT: the kernel allocates
    its lanes), so only the runtime is initialised here. A miss compiles as before: numba's
    compiler refreshes the target itself, and so does any later compile in the process.
    """

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)


class _OneScopeCopy:
    """The ``copy`` module as numba's inliner sees it while ``_one_scope_copies`` is active: the blocks
    of one function's IR are deep-copied with one memo, so that they share one copy of its scope.

    Why: to inline a call (``inline="always"``), numba copies the callee's IR block by block
    (``inline_closurecall.InlineWorker.inline_ir``), each block with ``copy.deepcopy`` and a memo of
    its own; every variable refers to the function's scope, so each block copy copies the whole
    scope again: a cost of blocks x variables per inlined call. ``run_lanes`` inlines the core at
    68 call sites; that copying was 65 % of a kernel's compile (profiled: 26 of 40 s). One memo
    per function copy gives the copy numba made before copying block by block, a deep copy of the
    whole IR (the blocks of a function share one scope object, and so do their copies): the same
    IR, the same machine code.
    """

    memo: dict | None = None

    def __getattr__(self, name):
        return getattr(copy, name)

    def deepcopy(self, x, memo=None):
        if memo is None and self.memo is not None and isinstance(x, ir.Block):
            return copy.deepcopy(x, self.memo)
        return copy.deepcopy(x, memo)


@contextlib.contextmanager
def _one_scope_copies():
    """Compile with ``_OneScopeCopy`` as the inliner's ``copy`` (numba's own objects restored after).

    numba's inliner starts each copy of a function's IR with ``FunctionIR.copy``, which here also
    starts a fresh memo, so that two copies never share an object. Taken under numba's compiler
    lock, so that no other compile in the process sees the change.
    """
    shim = _OneScopeCopy()
    plain_copy = ir.FunctionIR.copy

    def copy_starting_a_memo(function_ir):
        shim.memo = {}
        return plain_copy(function_ir)

    with global_compiler_lock:
        inline_closurecall.copy, ir.FunctionIR.copy = shim, copy_starting_a_memo
        try:
            yield
        finally:
            inline_closurecall.copy, ir.FunctionIR.copy = copy, plain_copy


def _jit_kernel(function, signature):
    """``_jit(function, [signature])``, compiled now (``_one_scope_copies``), with the kernel's cache loaded
    by ``_KernelCache``."""
    dispatcher = _jit(function)
    if not hasattr(dispatcher, "compile"):  # NUMBA_DISABLE_JIT=1: njit returned the Python function itself
        return dispatcher
    if type(dispatcher._cache) is FunctionCache and hasattr(FunctionCache, "_load_overload"):  # the disk cache
        dispatcher._cache = _KernelCache(dispatcher.py_func)
    # as numba's decorator does for explicit signatures
    with typeinfer.register_dispatcher(dispatcher), _one_scope_copies():
        dispatcher.compile(signature)
    dispatcher.disable_compile()
    return dispatcher


def _rebind(function, namespace, tag):
    """A copy of ``function`` (same code object, same source lines) that looks its globals up in ``namespace``.

    ``tag`` goes into the qualified name, which names numba's cache files: numba checks
    only the timestamp of a function's own file, so the tag carries a hash of the core's
    and the lanes' sources (a changed core is recompiled, never loaded stale) and the
    variant's frozen constants.
    """
    copy = types.FunctionType(
        function.__code__, namespace, function.__name__, function.__defaults__, function.__closure__
    )
    copy.__qualname__ = f"{function.__qualname__}_{tag}"
    copy.__module__ = function.__module__
    copy.__doc__ = function.__doc__
    return copy


def _source_hash() -> str:
    digest = hashlib.sha256()
    for module in (period, lanes, jump, _generated_jump):
        with open(module.__file__, "rb") as source:
            digest.update(source.read())
    digest.update(repr((_OPTIONS, _INLINE, _NOT_INLINED)).encode())
    return digest.hexdigest()[:16]


def _compile_core(tag, inline_all=False):
    """The core functions compiled (lazily); ``inline_all`` inlines ``_NOT_INLINED`` as well."""
    namespace = dict(vars(period))
    compiled = {}
    for name in _CORE:  # dispatchers compile lazily: the namespace may be filled afterwards
        inline = "never" if name in _NOT_INLINED and not inline_all else _INLINE
        compiled[name] = _jit(_rebind(getattr(period, name), namespace, tag), inline=inline)
    namespace.update(compiled)
    return compiled


def _compile_jump(tag):
    """The half-cycle jump (``core.jump``) and its generated kernels, compiled like the core."""
    generated_namespace = dict(vars(_generated_jump))
    compiled = {
        name: _jit(_rebind(getattr(_generated_jump, name), generated_namespace, tag), inline=_INLINE)
        for name in _JUMP_KERNELS
    }
    jump_namespace = dict(vars(jump))
    jump_namespace.update(compiled)
    compiled["sliding_jump"] = _jit(_rebind(jump.sliding_jump, jump_namespace, tag))
    return compiled


_JUMP_KERNELS = ("jump_state", "samples_to_reversal", "velocity_envelope", "half_cycle_samples", "position_sum")

_TAG = _source_hash()
kernels = _compile_core(_TAG)
kernels.update(_compile_jump(_TAG))
"""The compiled core functions by name (inlined into ``run_lanes``; for tests)."""

_LANE_HELPERS = ("speed_bound",)
_lane_helpers = {
    name: _jit(_rebind(getattr(lanes, name), dict(vars(lanes)), _TAG), inline=_INLINE) for name in _LANE_HELPERS
}
"""The lanes' own helpers of ``run_lanes``, compiled (and inlined) like the core."""

_parabolic_kernels = _compile_core(f"{_TAG}_inlined", inline_all=True)
"""The core once more with ``flow_coefficients`` inlined, for the b = k = 0 kernels: there its
arguments alpha = omega_0^2 = 0 are literals and it folds to (tau, 1, tau^2/2) in place of a
call that spills every register at each velocity zero (same operations: the same bits)."""


@functools.cache
def run_lanes_variant(
    delay: int, decide: bool, parabolic: bool = False, variants: int = 0, jumps: bool = False, escape: bool = False
):
    """``lanes.run_lanes`` compiled with ``delay``, ``decide`` (and b = k = 0, the set of loop
    variants present, ``lanes.variant_flags``, the half-cycle jumps and the escape-region test
    of ``lanes.FIXED_ESCAPE``) frozen, on first use.

    Each variant is the same source compiled with other constants (see ``lanes.FIXED_*``);
    it is loaded from numba's disk cache when there.
    """
    namespace = dict(vars(lanes))
    namespace.update(kernels)
    namespace.update(_lane_helpers)
    if parabolic:
        namespace.update(_parabolic_kernels)
    namespace.update(
        FIXED_DELAY=int(delay),
        FIXED_DECIDE=int(bool(decide)),
        FIXED_PARABOLIC=int(bool(parabolic)),
        FIXED_VARIANTS=int(variants),
        FIXED_JUMP=int(bool(jumps)),
        FIXED_ESCAPE=int(bool(escape)),
    )
    tag = (
        f"{_TAG}_d{int(delay)}{'s' if decide else 'a'}{'p' if parabolic else 'g'}"
        f"{f'v{int(variants)}' if variants else ''}{'j' if jumps else ''}{'e' if escape else ''}"
    )
    return _jit_kernel(_rebind(lanes.run_lanes, namespace, tag), _RUN_LANES_SIGNATURE)


_LOADED = set()  # run_lanes_variant keys of the kernels ``run`` has loaded (for kernel_loaded)


def _variant(delay, pc, vc, k_p, k_d, decide, jumps, escape=False):
    """(delay, vc, key): the delay and variant constants a job runs with, and the ``run_lanes_variant``
    arguments of its kernel."""
    parabolic = pc.k == 0.0 and pc.alpha == 0.0 and pc.w2 == 0.0 and pc.beta2 == 0.0  # b = k = 0
    if delay == 0 and vc.latency >= pc.t_s:  # a latency of a whole period is the unit delay: its kernel
        delay, vc = 1, vc._replace(latency=0.0)
    variants = lanes.variant_flags(delay, pc, vc)
    jumps = bool(jumps) and jump.jumps_apply(int(delay), pc, vc)  # vc after the latency-as-delay swap
    if jumps and np.size(k_p) == 1 and np.size(k_d) == 1:  # one gain: if it never jumps, the plain variant
        m = pc.m
        jumps = (
            _generated_jump.half_cycle_samples(
                pc.g, pc.big_g, pc.alpha, float(np.ravel(k_p)[0]) / m, float(np.ravel(k_d)[0]) / m
            )
            >= jump.MIN_HALF_CYCLE_SAMPLES
        )
    return delay, vc, (int(delay), bool(decide), bool(parabolic), int(variants), bool(jumps), bool(escape))


def kernel_loaded(delay, pc, vc, k_p, k_d, decide, jumps=False) -> bool:
    """True when the kernel of this job (arguments as ``run``) is in this process already: running
    it costs neither a load from numba's disk cache nor a compile."""
    return _variant(delay, pc, vc, k_p, k_d, decide, jumps)[2] in _LOADED


def _kernel_for(delay, decide, pc, vc, k_p, k_d, jumps, escape):
    """(kernel, delay, vc): the compiled variant for this model class (``run_lanes_variant``)."""
    delay, vc, key = _variant(delay, pc, vc, k_p, k_d, decide, jumps, escape)
    kernel = run_lanes_variant(*key)
    _LOADED.add(key)
    return kernel, delay, vc


def _floats(constants, values):
    """``values`` as the named tuple ``constants`` of Python floats (the kernels' one signature)."""
    return constants(*(float(c) for c in values))


def _vector(values, dtype=float):
    return np.ascontiguousarray(values, dtype=dtype).reshape(-1)


def run(
    x,
    v,
    x_held,
    v_held,
    integral,
    k_p,
    k_d,
    bound,
    n_samples,
    delay,
    pc,
    vc,
    decide,
    stop_index,
    diverge_index,
    jumps=False,
):
    """Run ``lanes.run_lanes`` compiled for (delay, decide, model class), with the argument types of
    its one signature.

    ``jumps``: skip sliding stretches in closed form where that is exact (``core.jump``: the
    plain loop without delay and without a physical spring); elsewhere the flag changes nothing.
    """
    kernel, delay, vc = _kernel_for(delay, decide, pc, vc, k_p, k_d, jumps, False)
    return kernel(
        x,
        v,
        x_held,
        v_held,
        integral,
        _vector(k_p),
        _vector(k_d),
        _vector(bound),
        np.array([n_samples], dtype=np.int64),
        int(delay),
        _floats(period.PeriodConstants, pc),
        _floats(period.VariantConstants, vc),
        bool(decide),
        stop_index,
        diverge_index,
        _NO_EIGENVECTOR,
    )


def run_until_decided(
    x,
    v,
    x_held,
    v_held,
    k_p,
    k_d,
    u,
    radius,
    centre,
    growth,
    n_samples,
    delay,
    pc,
    vc,
    stop_index,
    diverge_index,
    jumps=True,
):
    """Run every run until it rests for good (``stop_index``), enters the escape region
    |u^T z_j| > R (``diverge_index``; tested at every sample, j = 0 included) or has done
    n_samples[i] periods: ``lanes.run_lanes`` with ``lanes.FIXED_ESCAPE``.

    ``u``: complex left eigenvectors, shape (n, dim); ``radius``: R; ``centre``: a bound Y of
    |u^T e_s|/|1 - lambda| and ``growth``: ln|lambda| (``lanes.ESCAPE_JUMP_MARGIN``; read
    only with jumps); ``n_samples``: int; each per run. States are updated in place. Returns
    the number of failed runs, as ``run``.
    """
    kernel, delay, vc = _kernel_for(delay, True, pc, vc, k_p, k_d, jumps, True)
    u = np.ascontiguousarray(np.atleast_2d(np.asarray(u, dtype=complex))).view(np.float64)
    u = np.ascontiguousarray(
        np.column_stack([u, np.broadcast_to(centre, u.shape[:1]), np.broadcast_to(growth, u.shape[:1])])
    )
    return kernel(
        x,
        v,
        x_held,
        v_held,
        np.zeros_like(x),
        _vector(k_p),
        _vector(k_d),
        _vector(radius),
        _vector(n_samples, np.int64),
        int(delay),
        _floats(period.PeriodConstants, pc),
        _floats(period.VariantConstants, vc),
        True,
        stop_index,
        diverge_index,
        u,
    )

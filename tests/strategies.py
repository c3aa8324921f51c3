"""The suite's hypothesis strategies (import as ``from strategies import ...``).

``systems`` draws a ``SampledOscillator`` from the thesis' dimensionless groups; each argument
is the strategy of one group, so that a test narrows a range without a strategy of its own.
"""

from __future__ import annotations

from hypothesis import strategies as st

from fricsym.simulation import SampledOscillator


def log_uniform(low_exp, high_exp):
    """Floats 10**e with e uniform in [low_exp, high_exp]."""
    return st.floats(low_exp, high_exp).map(lambda e: 10.0**e)


#: p = k_p t_s^2/m over the range where the loop oscillates (4 samples per half cycle at p = 4)
GAINS = st.floats(0.01, 3.0)
#: p over every regime up to p = 16 (no oscillation beyond): tiny, moderate, few samples per half cycle
ALL_GAINS = st.one_of(st.floats(1e-4, 0.05), st.floats(0.05, 4.0), st.floats(4.0, 15.9))
#: f0 = f_C/k_p [m]
FRICTION = st.floats(1e-3, 1.0)
#: delta = b t_s/m
DAMPING = st.one_of(st.just(0.0), st.floats(1e-9, 2.0))
#: kappa = k t_s^2/m: none, soft, and stiff (many oscillations of the spring per period)
STIFFNESS = st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(50.0, 900.0))
#: d = k_d t_s/m
DERIVATIVE = st.one_of(st.just(0.0), st.floats(0.0, 1.5))
SAMPLING_TIMES = st.floats(1e-4, 1.0)
MASSES = st.floats(1e-4, 1e3)
DELAYS = st.sampled_from([0, 1])


@st.composite
def systems(
    draw,
    *,
    p=GAINS,
    f0=FRICTION,
    delta=DAMPING,
    kappa=STIFFNESS,
    d=DERIVATIVE,
    delay=DELAYS,
    t_s=SAMPLING_TIMES,
    m=MASSES,
    variants=False,
    tracking=False,
):
    """A ``SampledOscillator`` from p, f0 (psi = p f0), delta, kappa, d, delay, t_s, m.

    ``variants=True`` adds, each in about half of the draws: stiction f_S in (f_C, 2 f_C],
    integral action p_i = k_i t_s^3/m up to 0.1, a latency in (0, t_s] (delay 0 only) and a
    quantum in [0.1, 0.7] f0. ``tracking=True`` adds, each in about half of the draws, a friction
    compensation in (0, 1.5] f_C and the differenced velocity estimate.
    """
    p_ = draw(p)
    sys = SampledOscillator.from_dimensionless(
        p_, p_ * draw(f0), draw(t_s), m=draw(m), delta=draw(delta), kappa=draw(kappa), d=draw(d), delay=draw(delay)
    )
    changes = {}
    candidates = (("compensation", "difference") if tracking else ()) + (
        ("stiction", "integral", "latency", "quantum") if variants else ()
    )
    for name in candidates:
        if _applies(sys, name) and draw(st.booleans()):
            changes.update(_variant(draw, sys, name))
    return sys.with_(**changes)


def _applies(sys, name):
    """A latency needs delay 0 (with the unit delay it is tau = t_s); a quantum needs f0 > 0."""
    return (name != "latency" or sys.delay == 0) and (name != "quantum" or sys.f0 > 0)


def _variant(draw, sys, name):
    """The field(s) of one loop variant of ``sys``, with the magnitude ``systems`` documents."""
    if name == "compensation":
        return {"compensation": sys.f_C * draw(st.floats(0.0, 1.5, exclude_min=True))}
    if name == "difference":
        return {"velocity": "difference"}
    if name == "stiction":
        return {"f_S": sys.f_C * draw(st.floats(1.0, 2.0, exclude_min=True))}
    if name == "integral":
        return {"k_i": sys.m / sys.t_s**3 * draw(st.floats(0.0, 0.1, exclude_min=True))}
    if name == "latency":
        return {"latency": sys.t_s * draw(st.floats(0.0, 1.0, exclude_min=True))}
    if name == "quantum":
        return {"quantum": sys.f0 * draw(st.floats(0.1, 0.7))}
    raise ValueError(f"unknown variant {name!r}")


@st.composite
def systems_with(draw, names, **groups):
    """``systems(**groups)`` with exactly the variants ``names`` (of compensation, difference,
    stiction, integral, latency, quantum) switched on, each with its documented magnitude."""
    sys = draw(systems(**groups))
    changes = {}
    for name in names:
        assert _applies(sys, name), (name, sys)
        changes.update(_variant(draw, sys, name))
    return sys.with_(**changes)


@st.composite
def references(draw, sys):
    """A reference for ``sys``: None, a constant target or a ``Ramp`` (start and speed in units of f0
    and f0/t_s)."""
    from fricsym import Ramp

    kind = draw(st.sampled_from(["none", "constant", "ramp"]))
    if kind == "none":
        return None
    start = draw(st.floats(-10.0, 10.0)) * sys.f0
    if kind == "constant":
        return start
    return Ramp(start, draw(st.floats(-3.0, 3.0)) * sys.f0 / sys.t_s)

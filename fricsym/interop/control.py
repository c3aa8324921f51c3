"""The frictionless sampled loop as a python-control discrete-time ``StateSpace``.

``SampledOscillator.to_control()`` (this module's :func:`to_control`) hands the loop of a
system to python-control, where engineers design and analyse sampled loops (poles,
margins, responses). The model is the thesis' loop without friction (Eq. 2.27 extended by
damping b, stiffness k, derivative gain k_d and the unit delay of Eq. 2.21), sampled exactly
with the zero-order hold::

    z_{j+1} = A z_j + B f_j,      y_j = (x_j, v_j),      dt = t_s,

* input ``f`` [N]: a force held over the sampling period (a feed-forward, a disturbance). A
  Coulomb friction force of fixed direction s is such an input, f = -f_C s: then
  B f = -w s and the system is the affine map of thesis Eq. (2.34) between reversals;
* state without delay z = (x, v) [m, m/s], and A is W of thesis Eq. (2.35) (W_b of Ch. 5
  with damping, the PD map of §3.1 with k_d);
* state with the unit delay z = (x_j, v_j, x_{j-1}, v_{j-1}), the state of
  ``fricsym.simulate(..., x_prev=, v_prev=)``: the held control force acts on the previous
  sample.

The matrices come from the one loop builder that the stability analysis uses
(``fricsym.core.loop``), so a loop structure added there (integral action, latency) appears
here with it; the state names are the single place to extend.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..core.loop import loop_matrices, one_period_flow, state_names

if TYPE_CHECKING:  # the optional extra (imported by to_control itself) and a higher layer
    from control import StateSpace

    from ..simulation import SampledOscillator

__all__ = ["to_control"]

# system attributes whose loop structure this bridge does not build yet (added with the loop builder)
_NOT_YET = {"k_i": "integral gain k_i", "latency": "latency"}


def to_control(system: SampledOscillator) -> StateSpace:
    """The frictionless loop of ``system`` as a discrete-time ``control.StateSpace``.

    Parameters
    ----------
    system : SampledOscillator
        Any system; its friction f_C is not part of the linear loop (enter it through the
        force input, f = -f_C s, for a fixed direction s).

    Returns
    -------
    control.StateSpace
        dt = t_s [s]; input ``f`` [N] (a force held over the period); outputs ``x`` [m]
        and ``v`` [m/s]; states ``fricsym.core.loop.state_names``. For delay 0, A equals W of thesis
        Eq. (2.35) and B f_C equals w (tested to 1e-12).

    Raises
    ------
    ImportError
        If python-control is not installed (``pip install fricsym[control]``).
    NotImplementedError
        For loop structures the bridge cannot express yet (named in the message).
    """
    try:
        import control
    except ImportError as exc:  # optional extra
        raise ImportError("to_control() needs python-control: pip install fricsym[control]") from exc
    for attribute, meaning in _NOT_YET.items():
        if getattr(system, attribute, 0):
            raise NotImplementedError(
                f"to_control: {attribute} (the {meaning}) is not supported yet; "
                f"got {attribute}={getattr(system, attribute)!r}"
            )
    A = loop_matrices(system, system.delay, np.array([system.k_p]), np.array([system.k_d]))[0][0]
    held = one_period_flow(system)[1]  # response of (x, v) to a force held over t_s
    n = A.shape[0]
    B = np.zeros((n, 1))
    B[:2, 0] = held
    C = np.eye(2, n)
    return control.StateSpace(
        A,
        B,
        C,
        np.zeros((2, 1)),
        system.t_s,
        inputs=["f"],
        outputs=["x", "v"],
        states=list(state_names(system.delay)),
        name="fricsym_loop",
    )

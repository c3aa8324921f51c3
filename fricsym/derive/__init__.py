"""The derive layer: pure sympy, one module per thesis chapter or section.

Every module here derives its results from the equations of motion (``dsolve``,
``integrate``, ``solve``, limits) instead of typing the final expressions in, and
publishes the results that become numeric functions as :class:`FormulaSpec` objects in
a module-level tuple ``FORMULAS``. ``python -m fricsym generate`` turns each of them into a
vectorised function through the one lambdify layer (``fricsym._lambdify``) and commits the
code to ``fricsym.formulas._generated``; numeric use never imports this package.

Nothing is derived at import: each ``derive_*``/``build`` function is cached on first use.

Modules
-------
ch2_dc_motor            §2.1  DC motor, load, PWM/encoder gain conversion, Eqs. (2.1)–(2.20)
ch2_sliding_oscillator  §2.2  continuous sliding oscillator, Eqs. (2.23)–(2.26)
ch2_piecewise_map       §2.3  piecewise analytical solution and the map W, w, Eqs. (2.28)–(2.35)
ch3_*, ch4_*, ch5_*     Chapters 3–5 (reconstructed; "derived here for §x.y")
ch6_*, beyond_jump      beyond the thesis: latency, integral action, quantisation, the reversal jump
ch7_tracking            beyond the thesis: ramp tracking, stick-slip, friction compensation
"""

from .spec import SYMBOLS, Domain, FormulaSpec, latex_names, sym, symbol_info

__all__ = ["SYMBOLS", "Domain", "FormulaSpec", "latex_names", "sym", "symbol_info"]

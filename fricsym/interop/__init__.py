"""Bridges to other libraries (optional extras; nothing here is imported by ``import fricsym``).

* :mod:`fricsym.interop.control` — the frictionless sampled loop as a python-control
  ``StateSpace`` (``pip install fricsym[control]``).
"""

__all__ = ["control"]  # submodules, imported on demand (their extras are optional)

"""Cross-checks against physics engines that fricsym did not write (optional extras).

* ``fricsym.peers.mujoco`` — the sampled oscillator as a MuJoCo model (a slide or hinge
  joint with ``frictionloss``), its sampled controller run from Python, and the critical
  initial position found in MuJoCo by bisection. Needs the ``mujoco`` extra
  (``pip install fricsym[mujoco]``); importing the module does not import MuJoCo.

Nothing is imported here: ``import fricsym.peers`` stays free of every engine.
"""

__all__ = ["mujoco"]  # submodules, imported on demand (their extras are optional)

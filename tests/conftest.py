import importlib.util
import os
import zlib

import matplotlib
import numpy as np
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# The suite is deterministic by default (the same examples every run, no example database),
# so that a red run means a change broke something. FRICSYM_HYPOTHESIS=explore draws new
# examples each run and keeps the failures it finds, for hunting edge cases locally. The
# profiles alone set the number of examples: tests carry no max_examples of their own.
settings.register_profile("deterministic", derandomize=True, database=None, max_examples=50, deadline=None)
settings.register_profile("explore", max_examples=500, deadline=None)
_MODE = os.environ.get("FRICSYM_HYPOTHESIS", "deterministic")
settings.load_profile(_MODE)

# Tests whose examples cost more or less than the default take one of these profiles,
# ``@settings(settings.get_profile("costly"))``: the examples per mode (deterministic, explore).
# They are the only other place that sets max_examples (test_suite_hygiene checks it).
EXAMPLE_BUDGETS = {
    "slowest": (15, 150),  # solve_ivp reference runs (each example integrates every event)
    "costly": (25, 250),  # long or stiff runs, bisections
    "moderate": (40, 400),  # runs of a few hundred samples on both engines
    "light": (60, 600),  # single periods, formulas
    "cheap": (120, 1200),  # a period of one system
    "trivial": (300, 3000),  # a closed form
}
for _name, _examples in EXAMPLE_BUDGETS.items():
    settings.register_profile(_name, settings.get_profile(_MODE), max_examples=_examples[_MODE == "explore"])

HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def pytest_runtest_setup(item):
    # numba is an optional extra: without it the tests that need it skip instead of failing
    if item.get_closest_marker("requires_numba") is not None and not HAVE_NUMBA:
        pytest.skip("numba is not installed (optional extra)")


@pytest.fixture(params=["numpy", pytest.param("numba", marks=pytest.mark.requires_numba)])
def engine(request):
    """Each engine of simulate_batch in turn; the numba case skips when numba is absent."""
    return request.param


@pytest.fixture
def rng(request):
    """A fresh generator per test, seeded by the test's name: its draws do not depend on which
    tests ran before it (no module-level generator)."""
    return np.random.default_rng(zlib.crc32(request.node.name.encode()))

import importlib.util
import os

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# The suite is deterministic by default (the same examples every run, no example database),
# so that a red run means a change broke something. FRICSYM_HYPOTHESIS=explore draws new
# examples each run and keeps the failures it finds, for hunting edge cases locally. The
# profiles alone set the number of examples: tests carry no max_examples of their own.
settings.register_profile("deterministic", derandomize=True, database=None, max_examples=50, deadline=None)
settings.register_profile("explore", max_examples=500, deadline=None)
settings.load_profile(os.environ.get("FRICSYM_HYPOTHESIS", "deterministic"))

HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def pytest_runtest_setup(item):
    # numba is an optional extra: without it the tests that need it skip instead of failing
    if item.get_closest_marker("requires_numba") is not None and not HAVE_NUMBA:
        pytest.skip("numba is not installed (optional extra)")


@pytest.fixture(params=["numpy", pytest.param("numba", marks=pytest.mark.requires_numba)])
def engine(request):
    """Each engine of simulate_batch in turn; the numba case skips when numba is absent."""
    return request.param

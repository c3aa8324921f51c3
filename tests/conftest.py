import os

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

# The suite is deterministic by default (the same examples every run, no example database),
# so that a red run means a change broke something. FRICSYM_HYPOTHESIS=explore draws new
# examples each run and keeps the failures it finds, for hunting edge cases locally.
settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore", max_examples=500)
settings.load_profile(os.environ.get("FRICSYM_HYPOTHESIS", "deterministic"))

"""decade_above: the printed order of magnitude of a notebook's round-off error."""

import math

import numpy as np
import pytest

from fricsym.notebook import decade_above


@pytest.mark.parametrize(
    "value, decade",
    [
        (4.4e-16, 1e-15),
        (8.9e-16, 1e-15),
        (1.2e-15, 1e-14),
        (3.6e-13, 1e-12),
        (-2.5e-9, 1e-8),
        (1e-3, 1e-3),
        (0.5, 1.0),
        (7.0, 10.0),
        (0.0, 1e-15),
        (1e-300, 1e-15),
        (np.float32(3e-7), 1e-6),
    ],
)
def test_decade_above(value, decade):
    result = decade_above(value)
    assert result == pytest.approx(decade, rel=1e-12)
    assert result >= abs(float(value)) and f"{result:.0e}" == f"{decade:.0e}"


def test_decade_above_rejects_what_is_not_an_error_value():
    with pytest.raises(ValueError, match="finite"):
        decade_above(math.nan)
    with pytest.raises(ValueError, match="finite"):
        decade_above(-math.inf)
    for bad in ("1e-16", True, None):
        with pytest.raises(TypeError, match="value must be a real number"):
            decade_above(bad)

"""Array errors name the offending entry's index, so a user finds it in a long array."""

import numpy as np
import pytest

import fricsym as fs


@pytest.mark.parametrize(
    "p, index",
    [
        (np.array([0.1, np.nan]), "at index 1 of an array of shape (2,)"),
        (np.array([[0.1, 0.2], [np.inf, 1.0]]), "at index (1, 0) of an array of shape (2, 2)"),
        (np.array([0.1, 0.2, -0.3]), "at index 2 of an array of shape (3,)"),
    ],
)
def test_a_bad_array_entry_is_named_by_its_index(p, index):
    with pytest.raises(ValueError, match="^p must") as info:
        fs.formulas.W(p, 0.01)
    assert index in str(info.value)


def test_a_bad_initial_position_in_a_batch_is_named_by_its_index():
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    x0 = np.linspace(0.1, 1.0, 5)
    x0[3] = np.nan
    with pytest.raises(ValueError, match=r"x0 .*at index 3 of an array of shape \(5,\)"):
        fs.simulate_batch(disk, x0, n_samples=10)

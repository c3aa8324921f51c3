"""fricsym.notebook.show_table / markdown_table and fricsym.plotting.friction_law_curve."""

import numpy as np
import pytest
from IPython.core.formatters import DisplayFormatter

from fricsym import notebook
from fricsym.friction import Coulomb, Karnopp, Stiction, Viscous
from fricsym.plotting import friction_law_curve


def test_markdown_table_rounds_and_formats_each_kind_of_entry():
    text = notebook.markdown_table(
        [("a", 1, np.int64(7), True, np.bool_(False), 0.123456, np.float64(2.5e-7))],
        ["s", "i", "np.i", "b", "np.b", "x", "y"],
        floatfmt=".3g",
    )
    header, rule, row = text.split("\n")
    assert header == "| s | i | np.i | b | np.b | x | y |"
    assert rule == "|---|---|---|---|---|---|---|"
    assert row == "| a | 1 | 7 | yes | no | 0.123 | 2.5e-07 |"


def test_pipes_inside_entries_are_escaped_so_the_columns_stay():
    text = notebook.markdown_table([("|x|", 1.0)], ["|φ| [rad]", "v"])
    assert text.splitlines()[0] == r"| \|φ\| [rad] | v |"
    assert text.splitlines()[2] == r"| \|x\| | 1 |"


def test_a_row_of_the_wrong_length_names_it():
    with pytest.raises(ValueError, match=r"rows\[1\] must have 2 entries"):
        notebook.markdown_table([(1, 2), (3,)], ["a", "b"])
    with pytest.raises(ValueError, match="headers"):
        notebook.markdown_table([], [])


def test_show_table_displays_markdown_whose_plain_text_is_the_same_markdown(monkeypatch):
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj))
    assert notebook.show_table([(1.23456, "ok")], ["x", "state"], floatfmt=".2f") is None
    (obj,) = shown
    data, _ = DisplayFormatter().format(obj)
    expected = "| x | state |\n|---|---|\n| 1.23 | ok |"
    assert data["text/markdown"] == expected
    assert data["text/plain"] == expected


def test_friction_law_curve_draws_the_curve_and_the_set_valued_segment():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = np.linspace(-0.5, 0.5, 101)
    fig, ax = plt.subplots()
    friction_law_curve(Stiction(1e-3, 1.25e-3), v, ax=ax)
    curve, segment = ax.get_lines()
    np.testing.assert_allclose(curve.get_ydata(), 1e3 * Stiction(1e-3, 1.25e-3).steady_state_force(v))
    np.testing.assert_allclose(segment.get_xdata(), [0, 0])
    np.testing.assert_allclose(segment.get_ydata(), [-1.25, 1.25])
    for law in (Viscous(1e-3), Karnopp(1e-3, 1.25e-3, 0.01)):  # no segment: single-valued, or a band
        ax.clear()
        friction_law_curve(law, v, ax=ax)
        assert len(ax.get_lines()) == 1
    ax.clear()
    friction_law_curve(Coulomb(1e-3), v, ax=ax, color="C3")
    assert ax.get_lines()[1].get_color() == ax.get_lines()[0].get_color()
    plt.close(fig)


def test_show_table_is_the_one_way_a_notebook_shows_a_table():
    import json
    import pathlib

    assert "show_table" in notebook.__all__ and not hasattr(notebook, "table")
    calls = []
    for path in sorted((pathlib.Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb")):
        for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
            source = "".join(cell["source"]) if cell["cell_type"] == "code" else ""
            calls += [path.stem for line in source.splitlines() if line.lstrip().startswith("table(")]
    assert calls == []

"""Figures as a reader sees them: each drawn once, with tick labels that do not overlap."""

import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fricsym.plotting import TickLabelsOverlap, check_ticks, log_ticks  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# the notebooks that check every figure's ticks and caption every figure (the others follow)
CHECKED = (
    "03_sampled_sliding_oscillator",
    "06_beyond_the_thesis",
    "09_sweeps_at_scale",
    "10_tracking_and_compensation",
)
FIGURE_REPR = re.compile(r"^<Figure size [\d.]+x[\d.]+ with \d+ Axes>$")


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


def doubled_figures(nb: dict) -> list[str]:
    """Where a notebook's stored outputs show a figure twice: a cell that returned its Figure
    (shown as the cell's value and drawn by the inline backend), two identical images in one
    cell, or a Figure shown as text beside an image."""
    found = []
    for index, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        images, figure_texts = [], 0
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            is_figure = FIGURE_REPR.match(_text(data.get("text/plain", "")).strip())
            if "image/png" in data:
                images.append(_text(data["image/png"]))
            elif is_figure:
                figure_texts += 1
            if is_figure and out["output_type"] == "execute_result":
                found.append(f"cell {index}: the cell's value is a Figure")
        if len(set(images)) < len(images):
            found.append(f"cell {index}: the same image twice")
        if figure_texts and images:
            found.append(f"cell {index}: a Figure as text beside an image")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_figure_is_shown_once(path):
    assert doubled_figures(json.loads(path.read_text(encoding="utf-8"))) == []


def _output(output_type, data):
    return {"output_type": output_type, "data": data, "metadata": {}}


def test_a_figure_shown_twice_is_found():
    png = {"image/png": "iVBORw0KGgo=", "text/plain": "<Figure size 630x324 with 1 Axes>"}
    twice = {
        "cells": [{"cell_type": "code", "outputs": [_output("execute_result", png), _output("display_data", png)]}]
    }
    assert doubled_figures(twice) == ["cell 0: the cell's value is a Figure", "cell 0: the same image twice"]
    as_text = {
        "cells": [
            {
                "cell_type": "code",
                "outputs": [
                    _output("execute_result", {"text/plain": "<Figure size 630x324 with 1 Axes>"}),
                    _output("display_data", png),
                ],
            }
        ]
    }
    assert doubled_figures(as_text) == [
        "cell 0: the cell's value is a Figure",
        "cell 0: a Figure as text beside an image",
    ]
    # two different figures of one cell, each once, are fine
    other = {**png, "image/png": "iVBORw0KGgoA"}
    once = {"cells": [{"cell_type": "code", "outputs": [_output("display_data", png), _output("display_data", other)]}]}
    assert doubled_figures(once) == []


def _atlas_like():
    fig, axes = plt.subplots(1, 5, figsize=(15, 3), sharey=True)
    p = np.geomspace(0.02, 0.5, 8)
    for ax in axes:
        ax.loglog(p, 1 / np.sqrt(p))
    return fig, axes


def test_check_ticks_finds_overlapping_tick_labels():
    # a log axis over 0.02-0.5: matplotlib labels the minor ticks too, and they run into each other
    fig, _ = _atlas_like()
    with pytest.raises(TickLabelsOverlap, match="the x tick labels .* overlap in 'axes 1 of 5'"):
        check_ticks(fig)
    plt.close(fig)


def test_check_ticks_passes_readable_ticks_and_log_ticks_makes_them():
    fig, axes = _atlas_like()
    for ax in axes:
        log_ticks(ax.xaxis)
    assert check_ticks(fig) is fig
    labels = [
        t.get_text()
        for t in axes[0].xaxis.get_majorticklabels()
        if axes[0].get_xlim()[0] <= t.get_position()[0] <= axes[0].get_xlim()[1]
    ]
    assert labels == ["0.02", "0.05", "0.1", "0.2", "0.5"]
    plt.close(fig)


def test_check_ticks_sees_a_crowded_linear_axis():
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1e6], [0, 1])
    ax.set_xticks(np.linspace(0, 1e6, 12))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:.1f}"))
    with pytest.raises(TickLabelsOverlap):
        check_ticks(fig)
    ax.set_xticks([0, 1e6])
    check_ticks(fig)
    plt.close(fig)


def test_check_ticks_rejects_bad_input():
    with pytest.raises(TypeError, match="fig: expected a matplotlib Figure"):
        check_ticks("figure.png")
    fig, _ = plt.subplots()
    with pytest.raises(ValueError, match="pad: .* >= 0"):
        check_ticks(fig, pad=-1)
    plt.close(fig)


@pytest.mark.parametrize("name", CHECKED)
def test_each_figure_has_its_ticks_checked_and_a_caption(name):
    cells = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text(encoding="utf-8"))["cells"]
    figures = [k for k, c in enumerate(cells) if c["cell_type"] == "code" and "save_figure(" in _text(c["source"])]
    assert figures
    for k in figures:
        source = _text(cells[k]["source"])
        assert "check_ticks(fig)" in source, f"cell {k}: no check_ticks(fig)"
        caption = cells[k + 1] if k + 1 < len(cells) else None
        assert caption is not None and caption["cell_type"] == "markdown", f"cell {k}: no caption below the figure"
        assert _text(caption["source"]).lstrip().startswith("*Figure."), f"cell {k}: the caption starts with '*Figure.'"

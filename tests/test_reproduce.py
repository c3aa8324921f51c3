"""The main job: executes notebooks, records checks and figures, fails loudly naming notebook and cell."""

import json
import re
import subprocess
import sys

import nbformat
import pytest

from fricsym.notebook import CheckFailed, check


def _notebook(path, sources):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(s) for s in sources]
    nbformat.write(nb, path)


def _run(tmp_path, *extra):
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "out"),
            "--fast",
            *extra,
        ],
        capture_output=True,
        text=True,
    )


def test_passing_and_failing_notebooks(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(
        tmp_path / "nbs" / "01_good.ipynb",
        [
            "import matplotlib.pyplot as plt\nfrom fricsym.notebook import check, save_figure, FAST",
            "check('one plus one', 'Eq. (0.1)', 1 + 1 == 2)\nassert FAST",
            "fig, ax = plt.subplots(); ax.plot([0, 1]); save_figure(fig, 'line'); plt.close(fig)",
        ],
    )
    _notebook(
        tmp_path / "nbs" / "02_bad.ipynb",
        [
            "from fricsym.notebook import check",
            "check('a wrong claim', 'Eq. (9.9)', 1 + 1 == 3)",
        ],
    )
    res = _run(tmp_path)
    assert res.returncode == 1
    assert "PASS  01_good: one plus one  [Eq. (0.1)]" in res.stdout
    assert "FAIL  02_bad: a wrong claim  [Eq. (9.9)]" in res.stdout
    assert "02_bad.ipynb, code cell 2/2" in res.stdout
    assert "2 checks: 1 checks FAILED." in res.stdout
    assert (tmp_path / "out" / "figures" / "01_good" / "line.png").stat().st_size > 0
    assert (tmp_path / "out" / "notebooks" / "02_bad.ipynb").exists()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [r["notebook"] for r in summary] == ["01_good", "02_bad"]
    assert summary[0]["error"] is None and summary[1]["error"].startswith("02_bad.ipynb, code cell 2/2")


def test_all_passing_exits_zero(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    res = _run(tmp_path, "--only", "01")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 checks: all passed" in res.stdout


def test_exception_in_notebook_is_reported(tmp_path):
    (tmp_path / "nbs").mkdir()
    nb = nbformat.v4.new_notebook()
    # a Markdown cell first: cells are counted as Jupyter counts them, code cells from 1
    nb.cells = [
        nbformat.v4.new_markdown_cell("# title"),
        nbformat.v4.new_code_cell("x = 1"),
        nbformat.v4.new_code_cell("raise RuntimeError('boom')"),
        nbformat.v4.new_code_cell("y = 2"),
    ]
    nbformat.write(nb, tmp_path / "nbs" / "03_raises.ipynb")
    res = _run(tmp_path)
    assert res.returncode == 1
    assert "03_raises.ipynb, code cell 2/3: RuntimeError: boom" in res.stdout
    assert "0 checks: 1 notebooks raised." in res.stdout


def test_check_raises_and_records(tmp_path, monkeypatch, capsys):
    log = tmp_path / "checks.jsonl"
    monkeypatch.setenv("FRICSYM_CHECKS_FILE", str(log))
    check("holds", "Eq. (1)", True, "x = 1")
    with pytest.raises(CheckFailed, match="does not hold"):
        check("does not hold", "Eq. (2)", False)
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert [r["passed"] for r in records] == [True, False]
    assert "PASS  holds  [Eq. (1)]  x = 1" in capsys.readouterr().out


def test_missing_notebook_folder_is_a_clear_error(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "fricsym", "reproduce", "--notebooks", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "--notebooks" in res.stderr


def test_only_matching_nothing_is_a_clear_error(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["x = 1"])
    res = _run(tmp_path, "--only", "99")
    assert res.returncode == 2 and "no notebooks whose name contains '99'" in res.stderr
    assert "Traceback" not in res.stderr


def test_summary_escapes_bars_and_shows_the_measured_detail(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(
        tmp_path / "nbs" / "01_bars.ipynb",
        [
            "from fricsym.notebook import check\n"
            "check('|F| < f_C in the band', 'Eq. (2.12)', True, 'max |F| = 0.46 f_C')",
        ],
    )
    res = _run(tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    table = [line for line in (tmp_path / "out" / "summary.md").read_text().splitlines() if line.startswith("|")]
    assert table[0] == "| notebook | check | thesis reference | measured | result |"
    row = table[2]
    assert row == r"| 01_bars | \|F\| < f_C in the band | Eq. (2.12) | max \|F\| = 0.46 f_C | PASS |"
    # five cells: every bar inside a cell is escaped
    assert len([c for c in row.replace(r"\|", "").split("|")]) == 7
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary[0]["fast"] is True and summary[0]["seconds"] > 0


def test_the_environment_reaches_the_kernel(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(
        tmp_path / "nbs" / "01_env.ipynb",
        [
            "import os\nfrom fricsym.notebook import check\n"
            "check('parent variable inherited', 'env', os.environ.get('FRICSYM_TEST_MARK') == 'seen')\n"
            "check('fast mode set', 'env', os.environ['FRICSYM_FAST'] == '1')",
        ],
    )
    import os

    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "out"),
            "--fast",
        ],
        capture_output=True,
        text=True,
        env={**os.environ, "FRICSYM_TEST_MARK": "seen"},
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert "2 checks: all passed" in res.stdout


def test_a_full_run_replaces_the_previous_one(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    _notebook(tmp_path / "nbs" / "02_other.ipynb", ["from fricsym.notebook import check\ncheck('z', 'y', True)"])
    assert _run(tmp_path).returncode == 0
    (tmp_path / "nbs" / "02_other.ipynb").unlink()
    res = _run(tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert sorted(p.name for p in (tmp_path / "out" / "notebooks").iterdir()) == ["01_good.ipynb"]
    # nothing of a run is left beside the output folder, no lock file either
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbs", "out"]


def test_only_updates_those_notebooks_inside_the_previous_run(tmp_path):
    (tmp_path / "nbs").mkdir()
    figure = (
        "import matplotlib.pyplot as plt\nfrom fricsym.notebook import save_figure\n"
        "fig, ax = plt.subplots(); save_figure(fig, 'f'); plt.close(fig)"
    )
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)", figure])
    _notebook(
        tmp_path / "nbs" / "02_other.ipynb", ["from fricsym.notebook import check\ncheck('z', 'y', True)", figure]
    )
    _notebook(tmp_path / "nbs" / "03_third.ipynb", ["from fricsym.notebook import check\ncheck('w', 'y', True)"])
    assert _run(tmp_path).returncode == 0
    out = tmp_path / "out"
    kept_before = {
        p: (out / p).read_bytes()
        for p in [
            "notebooks/01_good.ipynb",
            "checks/01_good.jsonl",
            "figures/01_good/f.png",
            "notebooks/03_third.ipynb",
        ]
    }
    _notebook(
        tmp_path / "nbs" / "02_other.ipynb", ["from fricsym.notebook import check\ncheck('z changed', 'y', True)"]
    )
    res = _run(tmp_path, "--only", "02")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 notebooks, 1 checks: all passed" in res.stdout
    assert "Kept from the earlier run in that folder: 01_good, 03_third" in res.stdout
    # the other notebooks' files are the earlier run's, byte for byte
    assert {p: (out / p).read_bytes() for p in kept_before} == kept_before
    assert sorted(p.name for p in (out / "notebooks").iterdir()) == [
        "01_good.ipynb",
        "02_other.ipynb",
        "03_third.ipynb",
    ]
    # 02's own earlier files are gone with its earlier run: its new run saved no figure
    assert not (out / "figures" / "02_other").exists() or not any((out / "figures" / "02_other").iterdir())
    summary = json.loads((out / "summary.json").read_text())
    assert [(r["notebook"], [c["name"] for c in r["checks"]]) for r in summary] == [
        ("01_good", ["x"]),
        ("02_other", ["z changed"]),
        ("03_third", ["w"]),
    ]
    table = (out / "summary.md").read_text()
    assert "| 01_good | x |" in table and "| 02_other | z changed |" in table and "| 03_third | w |" in table
    assert "3 notebooks, 3 checks: all passed" in table
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbs", "out"]


def test_a_folder_that_is_not_a_run_is_never_replaced(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["x = 1"])
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "thesis.pdf").write_text("mine")
    res = _run(tmp_path)
    assert res.returncode == 1 and "is not the output of an earlier run" in res.stderr
    assert (tmp_path / "out" / "thesis.pdf").read_text() == "mine"


class _Terminal:
    """A pseudo-terminal as a subprocess' stdout (the progress line is drawn on a terminal),
    drained by a thread; ``text`` is everything written so far."""

    def __init__(self):
        import os
        import pty
        import threading

        self.master, self.slave = pty.openpty()
        self._chunks = []
        self._thread = threading.Thread(target=self._drain, args=(os,), daemon=True)
        self._thread.start()

    def _drain(self, os):
        while True:
            try:
                chunk = os.read(self.master, 4096)
            except OSError:  # the slave side closed
                return
            if not chunk:
                return
            self._chunks.append(chunk)

    @property
    def text(self) -> str:
        return b"".join(self._chunks).decode(errors="replace")

    def close(self):
        import os

        os.close(self.slave)
        self._thread.join(timeout=10)
        os.close(self.master)


def _run_on_terminal(tmp_path, *extra):
    term = _Terminal()
    try:
        res = subprocess.run(
            [
                sys.executable,
                "-m",
                "fricsym",
                "reproduce",
                "--notebooks",
                str(tmp_path / "nbs"),
                "--out",
                str(tmp_path / "out"),
                "--fast",
                *extra,
            ],
            stdout=term.slave,
            stderr=subprocess.PIPE,
            text=True,
        )
    finally:
        term.close()
    return res.returncode, term.text, res.stderr


def test_progress_expects_the_duration_measured_in_the_last_run_here(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_two.ipynb", ["import time", "time.sleep(2.5)"])
    # a duration stored in the notebook (measured on another machine) is no estimate
    nb = nbformat.read(tmp_path / "nbs" / "01_two.ipynb", as_version=4)
    nb.metadata["fricsym"] = {"expected_seconds": {"fast": 330.0, "full": 330.0}}
    nbformat.write(nb, tmp_path / "nbs" / "01_two.ipynb")
    status, screen, stderr = _run_on_terminal(tmp_path)
    assert status == 0, screen + stderr
    assert "[1/1] 01_two.ipynb code cell 2/2, " in screen
    assert "expected" not in screen  # nothing measured here yet
    measured = json.loads((tmp_path / "out" / "durations.json").read_text())
    assert set(measured) == {"fast", "full"} and measured["full"] == {}
    seconds = measured["fast"]["01_two"]
    assert seconds >= 2.5
    status, screen, stderr = _run_on_terminal(tmp_path)
    assert status == 0, screen + stderr
    assert re.search(rf"code cell 2/2, \d+ s \(expected ~{seconds:.0f} s\)", screen), screen
    assert "330" not in screen
    # a run in the other mode keeps this mode's measurement
    fast_before = json.loads((tmp_path / "out" / "durations.json").read_text())["fast"]
    assert fast_before["01_two"] >= 2.5
    _notebook(tmp_path / "nbs" / "01_two.ipynb", ["x = 1"])
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    measured_after = json.loads((tmp_path / "out" / "durations.json").read_text())
    # the fast measurement is kept as it was; the full one is this run's (its summary), not the fast one
    (entry,) = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert entry["fast"] is False and entry["seconds"] > 0
    assert measured_after == {"fast": fast_before, "full": {"01_two": entry["seconds"]}}


def test_progress_lines_in_a_log(tmp_path):
    import io

    from fricsym.reproduce import reproduce

    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_two.ipynb", ["x = 1", "y = 2"])
    stream = io.StringIO()
    reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, progress_every=0)
    lines = stream.getvalue().splitlines()
    assert any(line.strip().startswith("[1/1] 01_two.ipynb code cell 2/2, ") for line in lines), lines
    assert not any("expected" in line for line in lines)
    stream = io.StringIO()
    reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, progress_every=0)
    assert "s (expected ~" in stream.getvalue()


def test_a_failed_run_leaves_no_lock(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_raises.ipynb", ["raise RuntimeError('boom')"])
    res = _run(tmp_path)
    assert res.returncode == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbs", "out"]
    # nor a refused one
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "mine.txt").write_text("mine")
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "other"),
            "--fast",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1 and "is not the output of an earlier run" in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbs", "other", "out"]


def test_ctrl_c_prints_one_line_exits_130_and_keeps_the_previous_run(tmp_path):
    import os
    import signal
    import time

    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    assert _run(tmp_path).returncode == 0
    before = (tmp_path / "out" / "summary.md").read_text()
    marker = tmp_path / "sleeping"
    _notebook(
        tmp_path / "nbs" / "02_slow.ipynb", ["import time", f"open({str(marker)!r}, 'w').close()\ntime.sleep(120)"]
    )
    term = _Terminal()
    # its own process group, which receives the SIGINT as a terminal's Ctrl-C would
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "out"),
            "--fast",
        ],
        stdout=term.slave,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert marker.exists(), term.text
        time.sleep(1.5)  # a redraw of the progress line
        # a second run into the same folder meanwhile: a clear error, nothing touched
        second = _run(tmp_path)
        assert second.returncode == 1 and "another reproduce run (pid" in second.stderr
        assert "Traceback" not in second.stderr
        os.killpg(run.pid, signal.SIGINT)
        stderr = run.communicate(timeout=60)[1]
    finally:
        if run.poll() is None:
            run.kill()
        term.close()
    assert run.returncode == 130
    # the progress line and the message name the cell alike
    assert "[2/2] 02_slow.ipynb code cell 2/2, " in term.text
    assert "Traceback" not in stderr and "Error" not in stderr
    assert stderr.strip().splitlines() == [
        f"interrupted: 02_slow.ipynb, code cell 2/2; {tmp_path / 'out'} keeps the previous run"
    ]
    assert (tmp_path / "out" / "summary.md").read_text() == before
    assert not (tmp_path / "out" / "notebooks" / "02_slow.ipynb").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nbs", "out", "sleeping"]


def test_update_notebooks_writes_kernelspec_and_no_duration(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["print(1 + 1)"])
    nb = nbformat.read(tmp_path / "nbs" / "01_good.ipynb", as_version=4)
    nb.metadata["fricsym"] = {"expected_seconds": {"full": 330.0}}
    nbformat.write(nb, tmp_path / "nbs" / "01_good.ipynb")
    res = _run(tmp_path, "--update-notebooks")
    assert res.returncode == 0, res.stdout + res.stderr
    nb = nbformat.read(tmp_path / "nbs" / "01_good.ipynb", as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    # a duration depends on the machine: the committed notebook carries none
    assert "fricsym" not in nb.metadata
    assert nb.cells[0].outputs[0]["text"] == "2\n"


def _waits_for(mine, other, seconds=60):
    """Cells that mark ``mine`` and check that ``other`` appears within ``seconds``: true only when
    both notebooks execute at the same time."""
    return [
        "import os, time\nfrom fricsym.notebook import check",
        f"open({str(mine)!r}, 'w').close()\ndeadline = time.monotonic() + {seconds}\n"
        f"while not os.path.exists({str(other)!r}) and time.monotonic() < deadline:\n    time.sleep(0.1)\n"
        f"check('the other notebook runs meanwhile', 'jobs', os.path.exists({str(other)!r}))",
    ]


def test_notebooks_execute_side_by_side(tmp_path):
    import io

    from fricsym.reproduce import reproduce

    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_a.ipynb", _waits_for(tmp_path / "a", tmp_path / "b"))
    _notebook(tmp_path / "nbs" / "02_b.ipynb", _waits_for(tmp_path / "b", tmp_path / "a"))
    _notebook(tmp_path / "nbs" / "03_c.ipynb", ["from fricsym.notebook import check\ncheck('c', 'y', True)"])
    stream = io.StringIO()
    results = reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, jobs=2)
    # the results and the summary in notebook order, whichever finished first
    assert [r.name for r in results] == ["01_a", "02_b", "03_c"]
    assert all(r.passed for r in results), stream.getvalue()
    assert "3 notebooks, 3 checks: all passed" in stream.getvalue()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [r["notebook"] for r in summary] == ["01_a", "02_b", "03_c"]
    for k, name in enumerate(["01_a", "02_b", "03_c"], 1):
        assert f"[{k}/3] {name}.ipynb ok (1 checks, 0 figures, " in stream.getvalue()


def test_one_job_executes_in_turn(tmp_path):
    import io

    from fricsym.reproduce import reproduce

    (tmp_path / "nbs").mkdir()
    # with one job the second notebook starts only after the first: the first waits for it in vain
    # (20 s: far longer than a kernel takes to start beside it), the second finds the first's mark
    _notebook(tmp_path / "nbs" / "01_a.ipynb", _waits_for(tmp_path / "a", tmp_path / "b", seconds=20))
    _notebook(tmp_path / "nbs" / "02_b.ipynb", _waits_for(tmp_path / "b", tmp_path / "a", seconds=20))
    stream = io.StringIO()
    first, second = reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, jobs=1)
    assert not first.passed and second.passed, stream.getvalue()
    assert "1 checks FAILED" in stream.getvalue()


def test_the_longest_notebook_starts_first():
    from fricsym.reproduce import TYPICAL_SECONDS, start_order

    names = ["00_index", "05_viscous_and_dry_friction", "06_beyond_the_thesis", "x_new", "y_new"]
    assert TYPICAL_SECONDS["06_beyond_the_thesis"] > TYPICAL_SECONDS["05_viscous_and_dry_friction"]
    assert start_order(names, {}) == [2, 1, 0, 3, 4]  # unmeasured, unknown ones last, in their order
    # a duration measured in the output folder comes before the typical one
    assert start_order(names, {"00_index": 5000.0, "y_new": 2000.0}) == [0, 4, 2, 1, 3]


def test_ctrl_c_names_every_notebook_it_interrupted(tmp_path):
    import os
    import signal
    import time

    (tmp_path / "nbs").mkdir()
    markers = [tmp_path / "a", tmp_path / "b"]
    for name, marker in zip(["01_a", "02_b"], markers, strict=True):
        _notebook(
            tmp_path / "nbs" / f"{name}.ipynb", ["import time", f"open({str(marker)!r}, 'w').close()\ntime.sleep(120)"]
        )
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "fricsym",
            "reproduce",
            "--notebooks",
            str(tmp_path / "nbs"),
            "--out",
            str(tmp_path / "out"),
        ]
        + ["--fast", "--jobs", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not all(m.exists() for m in markers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert all(m.exists() for m in markers)
        os.killpg(run.pid, signal.SIGINT)
        stderr = run.communicate(timeout=60)[1]
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130
    assert stderr.strip().splitlines() == [
        "interrupted: 01_a.ipynb, code cell 2/2 and 02_b.ipynb, code cell 2/2; "
        f"nothing was written to {tmp_path / 'out'}"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "nbs"]

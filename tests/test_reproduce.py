"""The main job: executes notebooks, records checks and figures, fails loudly naming notebook and cell."""
import json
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
    return subprocess.run([sys.executable, "-m", "fricsym", "reproduce", "--notebooks", str(tmp_path / "nbs"),
                           "--out", str(tmp_path / "out"), "--fast", *extra], capture_output=True, text=True)


def test_passing_and_failing_notebooks(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", [
        "import matplotlib.pyplot as plt\nfrom fricsym.notebook import check, save_figure, FAST",
        "check('one plus one', 'Eq. (0.1)', 1 + 1 == 2)\nassert FAST",
        "fig, ax = plt.subplots(); ax.plot([0, 1]); save_figure(fig, 'line'); plt.close(fig)",
    ])
    _notebook(tmp_path / "nbs" / "02_bad.ipynb", [
        "from fricsym.notebook import check",
        "check('a wrong claim', 'Eq. (9.9)', 1 + 1 == 3)",
    ])
    res = _run(tmp_path)
    assert res.returncode == 1
    assert "PASS  01_good: one plus one  [Eq. (0.1)]" in res.stdout
    assert "FAIL  02_bad: a wrong claim  [Eq. (9.9)]" in res.stdout
    assert "02_bad.ipynb, cell 1" in res.stdout
    assert "2 checks: 1 checks FAILED." in res.stdout
    assert (tmp_path / "out" / "figures" / "01_good" / "line.png").stat().st_size > 0
    assert (tmp_path / "out" / "notebooks" / "02_bad.ipynb").exists()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [r["notebook"] for r in summary] == ["01_good", "02_bad"]
    assert summary[0]["error"] is None and summary[1]["error"].startswith("02_bad.ipynb, cell 1")


def test_all_passing_exits_zero(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    res = _run(tmp_path, "--only", "01")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 checks: all passed" in res.stdout


def test_exception_in_notebook_is_reported(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "03_raises.ipynb", ["x = 1", "raise RuntimeError('boom')"])
    res = _run(tmp_path)
    assert res.returncode == 1
    assert "03_raises.ipynb, cell 1: RuntimeError: boom" in res.stdout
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
    res = subprocess.run([sys.executable, "-m", "fricsym", "reproduce", "--notebooks", str(tmp_path / "nope")],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "--notebooks" in res.stderr


def test_only_matching_nothing_is_a_clear_error(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["x = 1"])
    res = _run(tmp_path, "--only", "99")
    assert res.returncode == 2 and "no notebooks whose name contains '99'" in res.stderr
    assert "Traceback" not in res.stderr


def test_summary_escapes_bars_and_shows_the_measured_detail(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_bars.ipynb", [
        "from fricsym.notebook import check\ncheck('|F| < f_C in the band', 'Eq. (2.12)', True, 'max |F| = 0.46 f_C')",
    ])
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
    _notebook(tmp_path / "nbs" / "01_env.ipynb", [
        "import os\nfrom fricsym.notebook import check\n"
        "check('parent variable inherited', 'env', os.environ.get('FRICSYM_TEST_MARK') == 'seen')\n"
        "check('fast mode set', 'env', os.environ['FRICSYM_FAST'] == '1')",
    ])
    import os
    res = subprocess.run([sys.executable, "-m", "fricsym", "reproduce", "--notebooks", str(tmp_path / "nbs"),
                          "--out", str(tmp_path / "out"), "--fast"], capture_output=True, text=True,
                         env={**os.environ, "FRICSYM_TEST_MARK": "seen"})
    assert res.returncode == 0, res.stdout + res.stderr
    assert "2 checks: all passed" in res.stdout


def test_second_run_replaces_the_first(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    _notebook(tmp_path / "nbs" / "02_other.ipynb", ["from fricsym.notebook import check\ncheck('z', 'y', True)"])
    assert _run(tmp_path).returncode == 0
    assert (tmp_path / "out" / "notebooks" / "02_other.ipynb").exists()
    res = _run(tmp_path, "--only", "01")
    assert res.returncode == 0, res.stdout + res.stderr
    assert sorted(p.name for p in (tmp_path / "out" / "notebooks").iterdir()) == ["01_good.ipynb"]
    assert sorted((tmp_path / "out" / "checks").iterdir()) == [tmp_path / "out" / "checks" / "01_good.jsonl"]
    # nothing of a run is left beside the output folder
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".out.lock")) == ["nbs", "out"]


def test_a_folder_that_is_not_a_run_is_never_replaced(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["x = 1"])
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "thesis.pdf").write_text("mine")
    res = _run(tmp_path)
    assert res.returncode == 1 and "is not the output of an earlier run" in res.stderr
    assert (tmp_path / "out" / "thesis.pdf").read_text() == "mine"


def test_progress_shows_cell_elapsed_and_expected_duration(tmp_path):
    import io

    from fricsym.reproduce import reproduce

    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_two.ipynb", ["x = 1", "y = 2"])
    stream = io.StringIO()
    reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, progress_every=0)
    lines = stream.getvalue().splitlines()
    assert any(line.strip().startswith("[1/1] 01_two.ipynb cell 2/2, ") for line in lines), lines
    assert not any("expected" in line for line in lines)  # nothing to expect on a first run
    stream = io.StringIO()
    reproduce(tmp_path / "nbs", tmp_path / "out", fast=True, stream=stream, progress_every=0)
    assert "s (expected ~" in stream.getvalue()


def test_ctrl_c_prints_one_line_exits_130_and_keeps_the_previous_run(tmp_path):
    import os
    import signal
    import time

    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["from fricsym.notebook import check\ncheck('x', 'y', True)"])
    assert _run(tmp_path).returncode == 0
    before = (tmp_path / "out" / "summary.md").read_text()
    marker = tmp_path / "sleeping"
    _notebook(tmp_path / "nbs" / "02_slow.ipynb", ["import time", f"open({str(marker)!r}, 'w').close()\ntime.sleep(120)"])
    log = tmp_path / "stdout.txt"
    with open(log, "w") as out:
        # its own process group, which receives the SIGINT as a terminal's Ctrl-C would
        run = subprocess.Popen([sys.executable, "-m", "fricsym", "reproduce", "--notebooks", str(tmp_path / "nbs"),
                                "--out", str(tmp_path / "out"), "--fast"], stdout=out, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert marker.exists(), log.read_text()
        # a second run into the same folder meanwhile: a clear error, nothing touched
        second = _run(tmp_path)
        assert second.returncode == 1 and "another reproduce run (pid" in second.stderr
        assert "Traceback" not in second.stderr
        os.killpg(run.pid, signal.SIGINT)
        stderr = run.communicate(timeout=60)[1]
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130
    assert "Traceback" not in stderr and "Error" not in stderr
    assert stderr.strip().splitlines() == [
        f"interrupted: 02_slow.ipynb, cell 1 (code cell 2 of 2); {tmp_path / 'out'} keeps the previous run"]
    assert (tmp_path / "out" / "summary.md").read_text() == before
    assert not (tmp_path / "out" / "notebooks" / "02_slow.ipynb").exists()
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".out.lock")) == ["nbs", "out", "sleeping", "stdout.txt"]


def test_update_notebooks_writes_kernelspec_and_expected_duration(tmp_path):
    (tmp_path / "nbs").mkdir()
    _notebook(tmp_path / "nbs" / "01_good.ipynb", ["print(1 + 1)"])
    res = _run(tmp_path, "--update-notebooks")
    assert res.returncode == 0, res.stdout + res.stderr
    nb = nbformat.read(tmp_path / "nbs" / "01_good.ipynb", as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    assert nb.metadata["fricsym"]["expected_seconds"]["fast"] > 0
    assert nb.cells[0].outputs[0]["text"] == "2\n"

"""The command line as a shell user meets it: real subprocesses, real pipes."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_a_pipe_closed_early_ends_quietly():
    # the reader is gone before the command prints its first line: every write meets EPIPE
    run = subprocess.Popen(
        [sys.executable, "-m", "fricsym", "formulas"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    run.stdout.close()
    stderr = run.stderr.read().decode()
    run.wait(timeout=120)
    assert stderr == ""
    assert run.returncode == 141  # 128 + SIGPIPE, what a shell tool ends with


def test_formulas_into_head_ends_quietly():
    res = subprocess.run(
        f"{sys.executable} -m fricsym formulas | head -n 2",
        shell=True,
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert res.returncode == 0
    assert len(res.stdout.splitlines()) == 2 and res.stdout.startswith("formula (signature)")
    assert res.stderr == ""


def test_an_unclosed_pipe_is_untouched():
    res = subprocess.run([sys.executable, "-m", "fricsym", "formulas"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0 and res.stderr == ""
    assert len(res.stdout.splitlines()) > 10

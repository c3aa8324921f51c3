"""Helpers shared by the benchmarks: best-of-n wall times and the report they print and write."""

from __future__ import annotations

import math
import subprocess
import tarfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LINES: list[str] = []


def emit(text=""):
    """Print a report line and keep it for the results file."""
    print(text, flush=True)
    LINES.append(text)


def timed(function, repeat=1):
    """Best wall time of ``repeat`` calls [s] and the last result."""
    best, result = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def extract_package(revision: str, folder: Path) -> Path:
    """``fricsym`` as it is at git ``revision``, unpacked into ``folder`` (a baseline to time against)."""
    folder.mkdir(parents=True)
    archive = folder.with_suffix(".tar")
    subprocess.run(["git", "archive", "--format=tar", "-o", str(archive), revision, "fricsym"], cwd=ROOT, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    return folder

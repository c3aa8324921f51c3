"""The main job: execute every chapter notebook headless and summarise its checks.

``python -m fricsym reproduce --out build/reproduce`` runs each ``notebooks/*.ipynb`` in
order with a fresh kernel, writes the executed notebook to ``<out>/notebooks/``, the
figures it saves (``fricsym.notebook.save_figure``) to ``<out>/figures/<notebook>/``, and
prints one line per check the notebook asserted (``fricsym.notebook.check``): name,
thesis reference, pass/fail. A failing check or any notebook error makes the exit code
non-zero and names the notebook and the cell.

Faults. A run writes into a temporary folder beside ``<out>`` and moves it into place
only when every notebook has run, so ``<out>`` always holds one complete run (passed or
failed), never a mix of two, and an interrupted run leaves the previous one untouched.
Ctrl-C prints one line naming the notebook and cell that was interrupted and exits with
130 (:class:`RunInterrupted`). A second run into the same folder while one is going fails
at once with :class:`OutputLocked`.

While a notebook runs, a progress line shows the cell, the elapsed time and the chapter's
expected duration: the previous run's time in the same folder, else the duration stored in
the notebook's metadata (``fricsym.expected_seconds``) by the last ``--update-notebooks``.
"""
from __future__ import annotations

import asyncio
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["NotebookResult", "reproduce", "find_notebooks", "RunInterrupted", "OutputLocked"]

KERNELSPEC = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}


class RunInterrupted(SystemExit):
    """The run was interrupted (SIGINT); exit status 130, the previous output is kept."""

    def __init__(self, message: str):
        super().__init__(130)
        self.message = message


class OutputLocked(SystemExit):
    """Another run is writing into the same output folder."""

    def __init__(self, message: str):
        super().__init__(f"error: {message}")
        self.message = message


@dataclass
class NotebookResult:
    """Outcome of executing one notebook."""

    name: str
    checks: list = field(default_factory=list)
    error: str | None = None
    seconds: float = 0.0
    figures: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.error is None and all(c["passed"] for c in self.checks)


def find_notebooks(folder: Path, only: str | None = None) -> list[Path]:
    """Numbered chapter notebooks in ``folder``, in thesis order."""
    found = sorted(p for p in Path(folder).glob("*.ipynb") if not p.name.startswith("_"))
    if only:
        found = [p for p in found if only in p.name]
    return found


def _failing_cell(nb) -> tuple[int | None, str]:
    for index, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return index, f"{out.get('ename')}: {out.get('evalue')}"
    return None, ""


def _client_class():
    from nbclient import NotebookClient

    class InterruptibleClient(NotebookClient):
        """nbclient answers SIGINT by killing the kernel mid-cell (DeadKernelError, then an
        AssertionError in its own cleanup). Take SIGINT over once the kernel is starting:
        cancel the run, let nbclient shut the kernel down normally, and remember why."""

        interrupted_at = None  # cell index at the interruption, -1 during kernel start-up
        current_cell = -1

        async def async_start_new_kernel(self, **kwargs):
            task, loop = asyncio.current_task(), asyncio.get_running_loop()

            def on_sigint():
                if self.interrupted_at is None:
                    self.interrupted_at = self.current_cell
                    task.cancel()

            try:
                loop.add_signal_handler(signal.SIGINT, on_sigint)
            except (RuntimeError, NotImplementedError):  # not the main thread: no handler
                pass
            await super().async_start_new_kernel(**kwargs)

    return InterruptibleClient


class _Progress:
    """One live line per notebook: ``cell i/n, elapsed s (expected ~E s)``.

    On a terminal the line is redrawn every second; elsewhere (logs, CI) a line is printed
    at a cell start at most every ``every`` seconds, and never when ``every`` is None.
    """

    def __init__(self, stream, label: str, n_cells: int, expected: float | None, every: float | None):
        self.stream, self.label, self.n, self.expected = stream, label, n_cells, expected
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.every = every
        self.cell, self.start, self.last = 0, time.perf_counter(), -float("inf")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True) if self.tty else None

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        expected = f" (expected ~{self.expected:.0f} s)" if self.expected else ""
        where = f"cell {self.cell}/{self.n}" if self.cell else "starting the kernel"
        return f"{self.label} {where}, {elapsed:.0f} s{expected}"

    def _tick(self):
        while not self._stop.wait(1.0):
            self._draw()

    def _draw(self):
        self.stream.write("\r\033[K" + self.line())
        self.stream.flush()

    def __enter__(self):
        if self._thread:
            self._draw()
            self._thread.start()
        return self

    def on_cell(self, position: int):
        self.cell = position
        if self.tty:
            self._draw()
        elif self.every is not None and time.perf_counter() - self.last >= self.every:
            self.last = time.perf_counter()
            print("    " + self.line(), file=self.stream, flush=True)

    def __exit__(self, *exc):
        if self._thread:
            self._stop.set()
            self._thread.join()
            self.stream.write("\r\033[K")
            self.stream.flush()


def _write_notebook(nb, path: Path) -> None:
    """Write a notebook atomically (a Ctrl-C never leaves half a file)."""
    import nbformat

    tmp = path.with_name(f".{path.name}.tmp")
    nbformat.write(nb, tmp)
    os.replace(tmp, path)


def _execute(path: Path, out_dir: Path, *, fast: bool, timeout: int, update: bool = False,
             progress: _Progress | None = None) -> NotebookResult:
    import nbformat
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    result = NotebookResult(path.stem)
    checks_file = out_dir / "checks" / f"{path.stem}.jsonl"
    figure_dir = out_dir / "figures" / path.stem
    checks_file.parent.mkdir(parents=True, exist_ok=True)
    figure_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ,
           "FRICSYM_FAST": "1" if fast else "0",
           "FRICSYM_CHECKS_FILE": str(checks_file.resolve()),
           "FRICSYM_FIGURE_DIR": str(figure_dir.resolve()),
           "MPLBACKEND": "module://matplotlib_inline.backend_inline",
           "PYDEVD_DISABLE_FILE_VALIDATION": "1"}
    nb = nbformat.read(path, as_version=4)
    code_cells = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    position = {index: k for k, index in enumerate(code_cells, 1)}

    client_class = _client_class()
    client = None

    def on_cell_start(cell, cell_index, **_):
        if cell.cell_type != "code":  # nbclient calls this hook for Markdown cells too
            return
        client.current_cell = cell_index
        if progress is not None:
            progress.on_cell(position.get(cell_index, 0))

    # no per-cell timestamps: committed notebooks must be deterministic
    client = client_class(nb, timeout=timeout, kernel_name="python3", record_timing=False,
                          resources={"metadata": {"path": str(path.parent.resolve())}},
                          on_cell_start=on_cell_start)
    start = time.perf_counter()
    try:
        # the kernel's own stderr only carries its start-up chatter; cell errors arrive as outputs
        client.execute(env=env, stderr=subprocess.DEVNULL)
    except (CellExecutionError, CellTimeoutError, DeadKernelError, asyncio.CancelledError, KeyboardInterrupt) as exc:
        if client.interrupted_at is not None or isinstance(exc, (asyncio.CancelledError, KeyboardInterrupt)):
            at = client.interrupted_at if client.interrupted_at is not None else client.current_cell
            where = f"cell {at} (code cell {position.get(at, 0)} of {len(code_cells)})" if at >= 0 else "kernel start-up"
            raise RunInterrupted(f"interrupted: {path.name}, {where}") from None
        cell, message = _failing_cell(nb)
        where = f"cell {cell}" if cell is not None else "kernel"
        result.error = f"{path.name}, {where}: {message or type(exc).__name__}"
    result.seconds = time.perf_counter() - start
    (out_dir / "notebooks").mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, out_dir / "notebooks" / path.name)
    if update and result.error is None:
        nb.metadata["kernelspec"] = dict(KERNELSPEC)
        expected = nb.metadata.setdefault("fricsym", {}).setdefault("expected_seconds", {})
        expected["fast" if fast else "full"] = float(f"{max(result.seconds, 1.0):.2g}")
        _write_notebook(nb, path)
    if checks_file.exists():
        result.checks = [json.loads(line) for line in checks_file.read_text().splitlines() if line.strip()]
    result.figures = sorted(p.name for p in figure_dir.glob("*.png"))
    return result


def _expected_seconds(path: Path, previous: dict, fast: bool) -> float | None:
    """The previous run's time in this output folder (same mode), else the notebook's metadata."""
    if path.stem in previous:
        return previous[path.stem]
    try:
        meta = json.loads(path.read_text(encoding="utf-8")).get("metadata", {})
        return meta.get("fricsym", {}).get("expected_seconds", {}).get("fast" if fast else "full")
    except (OSError, ValueError):
        return None


def _previous_seconds(out_dir: Path, fast: bool) -> dict:
    try:
        runs = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
        return {r["notebook"]: r["seconds"] for r in runs
                if isinstance(r, dict) and r.get("fast") == fast and r.get("seconds") and not r.get("error")}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _lock(out_dir: Path):
    """Hold an exclusive lock for ``out_dir`` (released when the process ends, however it ends)."""
    lock_path = out_dir.parent / f".{out_dir.name}.lock"
    handle = open(lock_path, "a+")  # noqa: SIM115 - held for the whole run, closed by _unlock
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise OutputLocked(f"another reproduce run ({holder}) is writing into {out_dir}; "
                           f"wait for it or choose another --out") from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()}")
    handle.flush()
    return handle


def _replaceable(out_dir: Path) -> bool:
    """Only an empty folder or an earlier run's output is ever replaced."""
    return not out_dir.exists() or not any(out_dir.iterdir()) or (out_dir / "summary.json").exists()


def _move_into_place(staging: Path, out_dir: Path) -> None:
    if out_dir.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
        os.replace(out_dir, old / out_dir.name)
        os.replace(staging, out_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(staging, out_dir)


def reproduce(notebooks: Path, out_dir: Path, *, fast: bool = False, only: str | None = None,
              timeout: int = 1800, update: bool = False, stream=sys.stdout,
              progress_every: float | None = 30.0) -> list[NotebookResult]:
    """Execute the notebooks, write results under ``out_dir`` and print progress + summary.

    ``update=True`` also writes each successfully executed notebook back in place (how
    the committed outputs are made; use it in full mode), with its kernelspec and its
    measured duration as the expected one. ``progress_every`` is the interval of progress
    lines when ``stream`` is not a terminal (None: none).

    Raises
    ------
    RunInterrupted
        On SIGINT (Ctrl-C), after printing one line; ``out_dir`` keeps the previous run.
    OutputLocked
        If another run is writing into ``out_dir``.
    FileNotFoundError
        If no notebook matches.
    """
    out_dir = Path(out_dir).absolute()
    paths = find_notebooks(notebooks, only)
    if not paths:
        which = f" whose name contains {only!r}" if only else ""
        raise FileNotFoundError(f"no notebooks{which} found in {notebooks}")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    lock = _lock(out_dir)
    staging = None
    try:
        if not _replaceable(out_dir):
            raise OutputLocked(f"{out_dir} exists and is not the output of an earlier run; choose another --out")
        previous = _previous_seconds(out_dir, fast)
        kept = f"{out_dir} keeps the previous run" if out_dir.exists() else f"nothing was written to {out_dir}"
        staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
        try:
            results = _run_all(paths, staging, previous, fast=fast, timeout=timeout, update=update,
                               stream=stream, progress_every=progress_every)
            _write_summary(results, staging, stream, fast=fast, shown=out_dir)
        except KeyboardInterrupt:
            # Ctrl-C outside a kernel (between notebooks, while writing the summary)
            raise RunInterrupted(f"interrupted: the run into {out_dir}") from None
        _move_into_place(staging, out_dir)
        staging = None
        return results
    except RunInterrupted as exc:
        print(f"\n{exc.message}; {kept}", file=sys.stderr, flush=True)
        raise
    finally:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        lock.close()


def _run_all(paths, staging, previous, *, fast, timeout, update, stream, progress_every) -> list[NotebookResult]:
    results = []
    for k, path in enumerate(paths, 1):
        label = f"[{k}/{len(paths)}] {path.name}"
        expected = _expected_seconds(path, previous, fast)
        n_code = sum(c.get("cell_type") == "code" for c in json.loads(path.read_text(encoding="utf-8"))["cells"])
        with _Progress(stream, label, n_code, expected, progress_every) as bar:
            res = _execute(path, staging, fast=fast, timeout=timeout, update=update, progress=bar)
        status = "ok" if res.passed else "FAILED"
        print(f"{label} {status} ({len(res.checks)} checks, {len(res.figures)} figures, {res.seconds:.0f} s)",
              file=stream, flush=True)
        if res.error:
            print(f"    error: {res.error}", file=stream)
        results.append(res)
    return results

def _cell(text) -> str:
    """A Markdown table cell: bars escaped, line breaks flattened."""
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def _write_summary(results, out_dir: Path, stream, *, fast: bool = False, shown: Path | None = None) -> None:
    lines = ["# fricsym reproduce — summary", "", "| notebook | check | thesis reference | measured | result |",
             "|---|---|---|---|---|"]
    print("\nChecks:", file=stream)
    for res in results:
        for c in res.checks:
            mark = "PASS" if c["passed"] else "FAIL"
            print(f"  {mark}  {res.name}: {c['name']}  [{c['reference']}]", file=stream)
            lines.append(f"| {_cell(res.name)} | {_cell(c['name'])} | {_cell(c['reference'])} | "
                         f"{_cell(c.get('detail', ''))} | {mark} |")
        if res.error:
            print(f"  FAIL  {res.name}: notebook error — {res.error}", file=stream)
            lines.append(f"| {_cell(res.name)} | notebook executed without error | — | — | FAIL: {_cell(res.error)} |")
    n_checks = sum(len(r.checks) for r in results)
    failed_checks = sum(not c["passed"] for r in results for c in r.checks)
    # a failing check also stops its notebook; count only the notebooks that raised otherwise
    raised = sum(r.error is not None and "CheckFailed" not in r.error for r in results)
    problems = [f"{failed_checks} checks FAILED"] * bool(failed_checks) + [f"{raised} notebooks raised"] * bool(raised)
    verdict = "all passed" if not problems else ", ".join(problems)
    print(f"\n{len(results)} notebooks, {n_checks} checks: {verdict}. Output in {shown or out_dir}", file=stream)
    (out_dir / "summary.md").write_text("\n".join(lines) + f"\n\n{verdict}\n", encoding="utf-8")
    (out_dir / "summary.json").write_text(json.dumps(
        [{"notebook": r.name, "error": r.error, "checks": r.checks, "figures": r.figures,
          "seconds": round(r.seconds, 1), "fast": fast} for r in results],
        indent=1), encoding="utf-8")

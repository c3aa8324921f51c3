"""The main job: execute every chapter notebook headless and summarise its checks.

``python -m fricsym reproduce --out build/reproduce`` runs each ``notebooks/*.ipynb`` with
a fresh kernel, as many side by side as there are usable cores (``--jobs``; the longest
first, by the durations measured in that folder, else ``TYPICAL_SECONDS``), writes the
executed notebook to ``<out>/notebooks/``, the figures it saves
(``fricsym.notebook.save_figure``) to ``<out>/figures/<notebook>/``, and prints one line per
check the notebook asserted (``fricsym.notebook.check``): name, thesis reference, pass/fail,
in notebook order whichever finished first. A failing check or any notebook error makes the
exit code non-zero and names the notebook and the cell.

``--only TEXT`` runs the notebooks whose name contains TEXT. Into a folder that holds an
earlier run, their results replace those of the same notebooks and every other notebook's
results are kept, so ``<out>`` stays one complete run.

Cells are numbered as Jupyter numbers a run from the top, ``In [k]``: the k-th code cell of
n, ``code cell k/n``, the same in the progress line, an error and an interruption.

Faults. A run writes into a temporary folder beside ``<out>`` and moves it into place
only when every notebook has run, so ``<out>`` always holds one complete run (passed or
failed), never a mix of two, and an interrupted run leaves the previous one untouched.
Ctrl-C prints one line naming each notebook and cell that was interrupted and exits with
130 (:class:`RunInterrupted`). A second run into the same folder while one is going fails
at once with :class:`OutputLocked`; the lock file beside ``<out>`` is removed when the run
ends, passed, failed or interrupted.

While the notebooks run, a progress line shows each one's cell, the elapsed time and the
chapter's expected duration: the time the notebook took when it last passed in this output folder in
the same mode (``<out>/durations.json``, measured on this machine), else no estimate.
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
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, TextIO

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
    fast: bool | None = None  # the mode it ran in (None: unknown, an entry of an older summary)

    @property
    def passed(self) -> bool:
        return self.error is None and all(c["passed"] for c in self.checks)


def find_notebooks(folder: Path, only: str | None = None) -> list[Path]:
    """Numbered chapter notebooks in ``folder``, in thesis order."""
    found = sorted(p for p in Path(folder).glob("*.ipynb") if not p.name.startswith("_"))
    if only:
        found = [p for p in found if only in p.name]
    return found


def _failing_cell(nb: Any) -> tuple[int | None, str]:
    for index, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return index, f"{out.get('ename')}: {out.get('evalue')}"
    return None, ""


def _client_class() -> type:
    from nbclient import NotebookClient

    class InterruptibleClient(NotebookClient):
        """nbclient answers SIGINT by killing the kernel mid-cell (DeadKernelError, then an
        AssertionError in its own cleanup), and removes the loop's SIGINT handler whenever a
        notebook ends. Take SIGINT over once the kernel is starting, after nbclient set its own:
        the run's handler (``on_sigint``) cancels the run and lets nbclient shut the kernels down
        normally."""

        current_cell = -1  # index of the cell executing, -1 during kernel start-up
        on_sigint: Callable[[], None] | None = None

        async def async_start_new_kernel(self, **kwargs: Any) -> None:
            _take_sigint(self.on_sigint)
            await super().async_start_new_kernel(**kwargs)

    return InterruptibleClient


def _take_sigint(handler: Callable[[], None] | None) -> None:
    """Make ``handler`` the running loop's SIGINT handler (nothing outside the main thread)."""
    if handler is None:
        return
    try:
        asyncio.get_running_loop().add_signal_handler(signal.SIGINT, handler)
    except (RuntimeError, NotImplementedError):  # not the main thread: no handler
        pass


def _code_cell(position: int, n_code: int) -> str:
    """The one way a cell is named: ``code cell k/n``, k counted from 1 like Jupyter's ``In [k]``."""
    return f"code cell {position}/{n_code}"


class _Row:
    """The progress of one running notebook: ``[k/n] name code cell i/m, elapsed s (expected ~E s)``."""

    def __init__(self, label: str, n_cells: int, expected: float | None):
        self.label, self.n, self.expected = label, n_cells, expected
        self.cell, self.start, self.last = 0, time.perf_counter(), -float("inf")

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        expected = f" (expected ~{self.expected:.0f} s)" if self.expected else ""
        where = _code_cell(self.cell, self.n) if self.cell else "starting the kernel"
        return f"{self.label} {where}, {elapsed:.0f} s{expected}"


class _Progress:
    """The live progress of the notebooks running now, one :class:`_Row` each.

    On a terminal one line holds every running notebook's row and is redrawn every second;
    elsewhere (logs, CI) a notebook's row is printed at a cell start at most every ``every``
    seconds, and never when ``every`` is None. A notebook's result line is printed when it ends.
    """

    def __init__(self, stream: TextIO, every: float | None):
        self.stream, self.every = stream, every
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.rows: list[_Row] = []
        self._lock = threading.Lock()  # the redraw thread and the run both write
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True) if self.tty else None

    def _width(self) -> int:
        try:
            return os.get_terminal_size(self.stream.fileno()).columns
        except (AttributeError, OSError, ValueError):
            return 0

    def line(self) -> str:
        text = "  |  ".join(row.line() for row in self.rows)
        width = self._width()
        return text[: width - 1] if width > 1 else text  # a wrapped line would not be redrawn in place

    def _tick(self) -> None:
        while not self._stop.wait(1.0):
            with self._lock:
                self._draw()

    def _draw(self) -> None:
        self.stream.write("\r\033[K" + self.line())
        self.stream.flush()

    def __enter__(self) -> _Progress:
        if self._thread:
            self._thread.start()
        return self

    def add(self, row: _Row) -> None:
        with self._lock:
            self.rows.append(row)
            if self.tty:
                self._draw()

    def on_cell(self, row: _Row, position: int) -> None:
        with self._lock:
            row.cell = position
            if self.tty:
                self._draw()
            elif self.every is not None and time.perf_counter() - row.last >= self.every:
                row.last = time.perf_counter()
                print("    " + row.line(), file=self.stream, flush=True)

    def finish(self, row: _Row, lines: list[str]) -> None:
        """Remove ``row`` and print ``lines`` (the notebook's result) on a line of their own."""
        with self._lock:
            self.rows.remove(row)
            if self.tty:
                self.stream.write("\r\033[K")
            print("\n".join(lines), file=self.stream, flush=True)
            if self.tty and self.rows:
                self._draw()

    def __exit__(self, *exc: object) -> None:
        if self._thread:
            self._stop.set()
            self._thread.join()
            self.stream.write("\r\033[K")
            self.stream.flush()


def _write_notebook(nb: Any, path: Path) -> None:
    """Write a notebook atomically (a Ctrl-C never leaves half a file)."""
    import nbformat

    tmp = path.with_name(f".{path.name}.tmp")
    nbformat.write(nb, tmp)
    os.replace(tmp, path)


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity), the default number of notebooks run at once."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform
        return os.cpu_count() or 1


# Full-mode seconds of each chapter in one run of the main job on a 2-core machine shared with other
# work (two notebooks side by side, an empty numba cache): only the order in which a run starts
# the notebooks (longest first, so that the cores finish together) where its output folder holds
# no measurement of them. Never shown as an estimate (the progress line shows only what was
# measured in that folder).
TYPICAL_SECONDS = {
    "00_index": 5.0,
    "01_friction_laws": 253.0,
    "02_1_dc_motor_positioning": 30.0,
    "02_2_simplest_model": 35.0,
    "02_3_piecewise_map": 23.0,
    "03_sampled_sliding_oscillator": 220.0,
    "04_damped_oscillator_dry_friction": 79.0,
    "05_viscous_and_dry_friction": 1023.0,
    "06_beyond_the_thesis": 1293.0,
    "07_design_guide": 158.0,
    "08_mujoco_cross_check": 365.0,
    "09_sweeps_at_scale": 232.0,
}


def start_order(names: list[str], measured: dict[str, float]) -> list[int]:
    """Indices of ``names`` in the order a run starts them: longest expected first (the
    duration ``measured`` in the output folder, else :data:`TYPICAL_SECONDS`, else 0), ties
    in the given order."""

    def cost(index: int) -> float:
        name = names[index]
        return measured.get(name, TYPICAL_SECONDS.get(name, 0.0))

    return sorted(range(len(names)), key=lambda index: -cost(index))


class _Run:
    """The notebooks of one run, ``jobs`` at a time, each in its own kernel, on one event loop.

    Ctrl-C (SIGINT) cancels every notebook executing; :meth:`run` then raises
    :class:`RunInterrupted` naming the cell each one was in.
    """

    def __init__(
        self,
        paths: list[Path],
        out_dir: Path,
        expected_seconds: dict[str, float],
        *,
        fast: bool,
        timeout: int,
        update: bool,
        progress: _Progress,
        jobs: int,
    ):
        self.paths, self.out_dir, self.expected = paths, out_dir, expected_seconds
        self.fast, self.timeout, self.update, self.progress = fast, timeout, update, progress
        self.jobs = max(1, min(int(jobs), len(paths)))
        self.active: dict[Path, tuple[Any, dict[int, int], int]] = {}  # client, cell positions, code cells
        self.interrupted: list[str] | None = None  # where each executing notebook was at Ctrl-C
        self.tasks: list[asyncio.Task[None]] = []

    def on_sigint(self) -> None:
        if self.interrupted is not None:
            return
        self.interrupted = []
        for path, (client, position, n_code) in self.active.items():
            at = client.current_cell
            where = _code_cell(position[at], n_code) if at in position else "kernel start-up"
            self.interrupted.append(f"{path.name}, {where}")
        for task in self.tasks:
            task.cancel()

    async def run(self) -> list[NotebookResult]:
        _take_sigint(self.on_sigint)
        queue = start_order([p.stem for p in self.paths], self.expected)
        results: dict[int, NotebookResult] = {}

        async def worker() -> None:
            while queue:
                index = queue.pop(0)
                results[index] = await self._execute(index)

        self.tasks = [asyncio.ensure_future(worker()) for _ in range(self.jobs)]
        outcomes = await asyncio.gather(*self.tasks, return_exceptions=True)
        if self.interrupted is not None:
            if not self.interrupted:  # between notebooks: the caller names the run
                raise KeyboardInterrupt
            raise RunInterrupted("interrupted: " + " and ".join(self.interrupted))
        for outcome in outcomes:
            if isinstance(outcome, BaseException):
                raise outcome
        return [results[index] for index in range(len(self.paths))]

    async def _execute(self, index: int) -> NotebookResult:
        import nbformat
        from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

        path, out_dir = self.paths[index], self.out_dir
        result = NotebookResult(path.stem, fast=self.fast)
        checks_file = out_dir / "checks" / f"{path.stem}.jsonl"
        figure_dir = out_dir / "figures" / path.stem
        checks_file.parent.mkdir(parents=True, exist_ok=True)
        figure_dir.mkdir(parents=True, exist_ok=True)
        env = {
            **os.environ,
            "FRICSYM_FAST": "1" if self.fast else "0",
            "FRICSYM_CHECKS_FILE": str(checks_file.resolve()),
            "FRICSYM_FIGURE_DIR": str(figure_dir.resolve()),
            "MPLBACKEND": "module://matplotlib_inline.backend_inline",
            "PYDEVD_DISABLE_FILE_VALIDATION": "1",
        }
        nb = nbformat.read(path, as_version=4)
        code_cells = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
        position = {cell: k for k, cell in enumerate(code_cells, 1)}
        label = f"[{index + 1}/{len(self.paths)}] {path.name}"
        row = _Row(label, len(code_cells), self.expected.get(path.stem))

        def on_cell_start(cell: Any, cell_index: int, **_: Any) -> None:
            if cell.cell_type != "code":  # nbclient calls this hook for Markdown cells too
                return
            client.current_cell = cell_index
            self.progress.on_cell(row, position.get(cell_index, 0))

        # no per-cell timestamps: committed notebooks must be deterministic
        client = _client_class()(
            nb,
            timeout=self.timeout,
            kernel_name="python3",
            record_timing=False,
            resources={"metadata": {"path": str(path.parent.resolve())}},
            on_cell_start=on_cell_start,
        )
        client.on_sigint = self.on_sigint
        self.active[path] = (client, position, len(code_cells))
        self.progress.add(row)
        start = time.perf_counter()
        try:
            # the kernel's own stderr only carries its start-up chatter; cell errors arrive as outputs
            await client.async_execute(env=env, stderr=subprocess.DEVNULL)
        except (CellExecutionError, CellTimeoutError, DeadKernelError) as exc:
            if self.interrupted is not None:  # the kernel was shut down by the interruption
                raise asyncio.CancelledError from None
            cell, message = _failing_cell(nb)
            where = _code_cell(position[cell], len(code_cells)) if cell in position else "kernel"
            result.error = f"{path.name}, {where}: {message or type(exc).__name__}"
        finally:
            del self.active[path]
            _take_sigint(self.on_sigint)  # nbclient removed the loop's handler as this kernel shut down
        result.seconds = time.perf_counter() - start
        (out_dir / "notebooks").mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, out_dir / "notebooks" / path.name)
        if self.update and result.error is None:
            nb.metadata["kernelspec"] = dict(KERNELSPEC)
            # a duration measured elsewhere is no estimate for this machine: none is committed
            nb.metadata.get("fricsym", {}).pop("expected_seconds", None)
            if nb.metadata.get("fricsym") == {}:
                del nb.metadata["fricsym"]
            _write_notebook(nb, path)
        if checks_file.exists():
            result.checks = [json.loads(line) for line in checks_file.read_text().splitlines() if line.strip()]
        result.figures = sorted(p.name for p in figure_dir.glob("*.png"))
        status = "ok" if result.passed else "FAILED"
        lines = [
            f"{label} {status} ({len(result.checks)} checks, {len(result.figures)} figures, {result.seconds:.0f} s)"
        ]
        if result.error:
            lines.append(f"    error: {result.error}")
        self.progress.finish(row, lines)
        return result


DURATIONS = "durations.json"


def _mode(fast: bool) -> str:
    return "fast" if fast else "full"


def _read_durations(out_dir: Path) -> dict:
    """``{"fast": {notebook: seconds}, "full": {...}}``: the last passing run of each notebook
    into ``out_dir``, per mode (empty when there is none or the file is unreadable)."""
    try:
        stored = json.loads((out_dir / DURATIONS).read_text(encoding="utf-8"))
        return {mode: {str(k): float(v) for k, v in stored.get(mode, {}).items()} for mode in ("fast", "full")}
    except (OSError, ValueError, AttributeError, TypeError):
        return {"fast": {}, "full": {}}


def _write_durations(durations: dict[str, dict[str, float]], results: list[NotebookResult], folder: Path) -> None:
    for res in results:
        if res.error is None:  # a notebook that stopped early measured no full run
            durations[_mode(bool(res.fast))][res.name] = round(res.seconds, 1)
    (folder / DURATIONS).write_text(json.dumps(durations, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def _lock(out_dir: Path) -> IO[str]:
    """Hold an exclusive lock for ``out_dir``; :func:`_unlock` removes the lock file again.

    The lock is ``flock`` on ``.<out>.lock`` beside the folder, so a run killed outright
    (SIGKILL) leaves a file that no longer locks anything.
    """
    lock_path = out_dir.parent / f".{out_dir.name}.lock"
    while True:
        handle = open(lock_path, "a+")  # noqa: SIM115 - held for the whole run, closed by _unlock
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            handle.close()
            raise OutputLocked(
                f"another reproduce run ({holder}) is writing into {out_dir}; wait for it or choose another --out"
            ) from None
        try:
            current = os.stat(lock_path).st_ino
        except FileNotFoundError:
            current = None
        if current == os.fstat(handle.fileno()).st_ino:
            break
        # the run that held it removed this file meanwhile: lock the file now at that path
        handle.close()
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()}")
    handle.flush()
    return handle


def _unlock(handle: IO[str]) -> None:
    """Remove the lock file, then release it (in this order: no one locks a removed file)."""
    try:
        os.unlink(handle.name)
    except FileNotFoundError:
        pass
    handle.close()


def _previous_run(out_dir: Path) -> list[NotebookResult]:
    """The notebooks recorded in ``out_dir/summary.json`` (none when there is no earlier run)."""
    try:
        entries = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
        return [
            NotebookResult(
                e["notebook"],
                checks=list(e.get("checks", [])),
                error=e.get("error"),
                seconds=float(e.get("seconds", 0.0)),
                figures=list(e.get("figures", [])),
                fast=e.get("fast"),
            )
            for e in entries
        ]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return []


def _keep_others(out_dir: Path, staging: Path, rerun: set[str]) -> list[NotebookResult]:
    """Copy the earlier run's files of every notebook not in ``rerun`` into ``staging``."""
    kept = [r for r in _previous_run(out_dir) if r.name not in rerun]
    for res in kept:
        for part in (Path("notebooks") / f"{res.name}.ipynb", Path("checks") / f"{res.name}.jsonl"):
            if (out_dir / part).is_file():
                (staging / part).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(out_dir / part, staging / part)
        if (out_dir / "figures" / res.name).is_dir():
            shutil.copytree(out_dir / "figures" / res.name, staging / "figures" / res.name)
    return kept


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


def reproduce(
    notebooks: Path,
    out_dir: Path,
    *,
    fast: bool = False,
    only: str | None = None,
    timeout: int = 1800,
    update: bool = False,
    stream: TextIO = sys.stdout,
    progress_every: float | None = 30.0,
    jobs: int | None = None,
) -> list[NotebookResult]:
    """Execute the notebooks, write results under ``out_dir`` and print progress + summary.

    ``only`` selects the notebooks whose name contains it; an earlier run in ``out_dir``
    keeps its results of the other notebooks. ``update=True`` also writes each successfully
    executed notebook back in place (how the committed outputs are made; use it in full
    mode), with its kernelspec. ``progress_every`` is the interval of progress lines when
    ``stream`` is not a terminal (None: none). ``jobs`` notebooks execute at once, each in its
    own kernel (default: ``usable_cores()``; 1 runs them one after the other), the longest
    first (``start_order``).

    Returns the results of the notebooks executed now (the kept ones are in ``summary.json``).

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
        durations = _read_durations(out_dir)
        kept = f"{out_dir} keeps the previous run" if out_dir.exists() else f"nothing was written to {out_dir}"
        staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
        try:
            others = _keep_others(out_dir, staging, {p.stem for p in paths}) if only else []
            results = _run_all(
                paths,
                staging,
                durations[_mode(fast)],
                fast=fast,
                timeout=timeout,
                update=update,
                stream=stream,
                progress_every=progress_every,
                jobs=usable_cores() if jobs is None else jobs,
            )
            _write_summary(results, staging, stream, kept=others, shown=out_dir)
            _write_durations(durations, results, staging)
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
        _unlock(lock)


def _run_all(
    paths: list[Path],
    staging: Path,
    expected_seconds: dict[str, float],
    *,
    fast: bool,
    timeout: int,
    update: bool,
    stream: TextIO,
    progress_every: float | None,
    jobs: int,
) -> list[NotebookResult]:
    with _Progress(stream, progress_every) as progress:
        run = _Run(
            paths, staging, expected_seconds, fast=fast, timeout=timeout, update=update, progress=progress, jobs=jobs
        )
        return asyncio.run(run.run())


def _cell(text: object) -> str:
    """A Markdown table cell: bars escaped, line breaks flattened."""
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def _verdict(results: list[NotebookResult]) -> tuple[int, str]:
    n_checks = sum(len(r.checks) for r in results)
    failed_checks = sum(not c["passed"] for r in results for c in r.checks)
    # a failing check also stops its notebook; count only the notebooks that raised otherwise
    raised = sum(r.error is not None and "CheckFailed" not in r.error for r in results)
    problems = [f"{failed_checks} checks FAILED"] * bool(failed_checks) + [f"{raised} notebooks raised"] * bool(raised)
    return n_checks, "all passed" if not problems else ", ".join(problems)


def _write_summary(
    results: list[NotebookResult],
    out_dir: Path,
    stream: TextIO,
    *,
    kept: list[NotebookResult] | tuple[()] = (),
    shown: Path | None = None,
) -> None:
    """Print the checks of ``results`` and write ``summary.md``/``summary.json`` of the whole
    run: ``results`` and the ``kept`` results of an earlier run, in notebook order."""
    print("\nChecks:", file=stream)
    for res in results:
        for c in res.checks:
            print(f"  {'PASS' if c['passed'] else 'FAIL'}  {res.name}: {c['name']}  [{c['reference']}]", file=stream)
        if res.error:
            print(f"  FAIL  {res.name}: notebook error — {res.error}", file=stream)
    n_checks, verdict = _verdict(results)
    print(f"\n{len(results)} notebooks, {n_checks} checks: {verdict}. Output in {shown or out_dir}", file=stream)
    if kept:
        print(f"Kept from the earlier run in that folder: {', '.join(r.name for r in kept)}", file=stream)
    everything = sorted([*results, *kept], key=lambda r: r.name)
    lines = [
        "# fricsym reproduce — summary",
        "",
        "| notebook | check | thesis reference | measured | result |",
        "|---|---|---|---|---|",
    ]
    for res in everything:
        for c in res.checks:
            lines.append(
                f"| {_cell(res.name)} | {_cell(c['name'])} | {_cell(c['reference'])} | "
                f"{_cell(c.get('detail', ''))} | {'PASS' if c['passed'] else 'FAIL'} |"
            )
        if res.error:
            lines.append(f"| {_cell(res.name)} | notebook executed without error | — | — | FAIL: {_cell(res.error)} |")
    total, overall = _verdict(everything)
    (out_dir / "summary.md").write_text(
        "\n".join(lines) + f"\n\n{len(everything)} notebooks, {total} checks: {overall}\n", encoding="utf-8"
    )
    (out_dir / "summary.json").write_text(
        json.dumps(
            [
                {
                    "notebook": r.name,
                    "error": r.error,
                    "checks": r.checks,
                    "figures": r.figures,
                    "seconds": round(r.seconds, 1),
                    "fast": r.fast,
                }
                for r in everything
            ],
            indent=1,
        ),
        encoding="utf-8",
    )

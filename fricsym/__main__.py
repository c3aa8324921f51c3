"""Command line: ``python -m fricsym <command>``.

``reproduce`` (the main job), ``formulas`` (list the formulas) and ``generate`` (rewrite the
generated numeric code after a change in ``fricsym/derive``). A command is a parser set up by
``_add_<command>`` and a function ``_run_<command>(args, parser) -> exit code``, both
registered in ``COMMANDS``.
"""

from __future__ import annotations

import argparse
import functools
import inspect
import os
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import ParamSpec

_P = ParamSpec("_P")
#: a command's run: (parsed arguments, its parser) -> exit code
_Run = Callable[[argparse.Namespace, argparse.ArgumentParser], int]


def _add_reproduce(rep: argparse.ArgumentParser) -> None:
    rep.add_argument("--notebooks", type=Path, default=Path("notebooks"), help="folder of the notebooks")
    rep.add_argument("--out", type=Path, default=Path("build/reproduce"), help="output folder")
    rep.add_argument("--fast", action="store_true", help="coarser grids, same assertions (what the tests use)")
    rep.add_argument("--only", default=None, help="run only notebooks whose file name contains this text")
    rep.add_argument("--timeout", type=int, default=1800, help="seconds allowed per cell")
    rep.add_argument(
        "--jobs", type=int, default=None, help="notebooks executed at once (default: the usable cores; 1: in turn)"
    )
    rep.add_argument(
        "--update-notebooks",
        action="store_true",
        help="write the executed notebooks back in place (developers: refresh committed outputs)",
    )


def _run_reproduce(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from .reproduce import reproduce

    if not args.notebooks.is_dir():
        parser.error(f"--notebooks: folder {args.notebooks} not found (run from the repository root)")
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs: {args.jobs} notebooks at once; give 1 or more")
    try:
        results = reproduce(
            args.notebooks,
            args.out,
            fast=args.fast,
            only=args.only,
            timeout=args.timeout,
            update=args.update_notebooks,
            jobs=args.jobs,
        )
    except FileNotFoundError as exc:
        parser.error(f"--only/--notebooks: {exc}")
    return 0 if all(r.passed for r in results) else 1


def _add_formulas(sub: argparse.ArgumentParser) -> None:
    sub.add_argument("name", nargs="?", help="show one formula in full: docstring and LaTeX")
    sub.add_argument(
        "--internal",
        action="store_true",
        help="also list the internal branches (closed forms and series) behind the composites",
    )


def _signature(obj: Callable[..., object]) -> str:
    """The call signature as a reader writes the call: names and defaults, without the type hints."""
    signature = inspect.signature(obj)
    bare = [p.replace(annotation=inspect.Parameter.empty) for p in signature.parameters.values()]
    return str(signature.replace(parameters=bare, return_annotation=inspect.Signature.empty))


def _run_formulas(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from . import formulas
    from .book import thesis_equation

    listed = formulas.names()
    if args.internal:
        listed = sorted(set(listed) | set(formulas._GENERATED))
    if args.name is not None:
        if args.name not in listed and args.name not in formulas._GENERATED:
            parser.error(f"name: no formula {args.name!r} (see `python -m fricsym formulas`)")
        obj = formulas.formula(args.name) if args.name in formulas._GENERATED else getattr(formulas, args.name)
        print(f"{args.name}{_signature(obj)}\n\n{inspect.getdoc(obj)}")
        if hasattr(obj, "latex"):
            print(f"\nLaTeX: {obj.latex()}")
        return 0
    rows = []
    for name in listed:
        obj = formulas.formula(name) if name in formulas._GENERATED else getattr(formulas, name)
        rows.append((f"{name}{_signature(obj)}", thesis_equation(obj), "yes" if hasattr(obj, "latex") else "-"))
    width = max(len(r[0]) for r in rows)
    print(f"{'formula (signature)':<{width}}  {'.latex()':<8}  thesis equation")
    for signature, equation, latex in rows:
        print(f"{signature:<{width}}  {latex:<8}  {equation}")
    return 0


def _add_generate(sub: argparse.ArgumentParser) -> None:
    sub.add_argument(
        "--check",
        action="store_true",
        help="only check: exit 1 if fricsym/formulas/_generated.py is out of date, write nothing",
    )


def _run_generate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    import tempfile

    from ._lambdify import GENERATED, STALE_MESSAGE, write

    if args.check:
        with tempfile.TemporaryDirectory() as folder:
            write(Path(folder) / GENERATED.name)
            for committed in (GENERATED, GENERATED.with_suffix(".json")):
                if (Path(folder) / committed.name).read_text(encoding="utf-8") != committed.read_text(encoding="utf-8"):
                    print(STALE_MESSAGE, file=sys.stderr)
                    return 1
        print(f"{GENERATED.name} and {GENERATED.with_suffix('.json').name} are up to date")
        return 0
    changed = write(GENERATED)
    print(f"{'rewrote' if changed else 'unchanged:'} {GENERATED.relative_to(GENERATED.parents[2]).as_posix()}")
    return 0


#: command -> (help, set-up of its parser, run)
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], _Run]] = {
    "reproduce": ("execute every chapter notebook headless and summarise its checks", _add_reproduce, _run_reproduce),
    "formulas": (
        "list the formulas: signature, whether .latex() exists, thesis equation",
        _add_formulas,
        _run_formulas,
    ),
    "generate": (
        "re-derive every formula and rewrite fricsym/formulas/_generated.py and .json (after editing fricsym/derive)",
        _add_generate,
        _run_generate,
    ),
}


def _closed_pipe_ends_quietly(run: Callable[_P, int]) -> Callable[_P, int]:
    """A reader that stops reading (``python -m fricsym formulas | head``) ends the command
    quietly: exit status 141 (128 + SIGPIPE, as a shell tool killed by it), no traceback."""

    @functools.wraps(run)
    def quietly(*args: _P.args, **kwargs: _P.kwargs) -> int:
        try:
            status = run(*args, **kwargs)
            sys.stdout.flush()  # what is still buffered meets the closed pipe here, not at exit
            return status
        except BrokenPipeError:
            # Python flushes stdout once more at exit: let that flush go to /dev/null
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE

    return quietly


@_closed_pipe_ends_quietly
def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["design"]:  # the design command parses its own options (python -m fricsym design --help)
        from .design.cli import main as design_main

        return design_main(argv[1:])
    parser = argparse.ArgumentParser(prog="python -m fricsym", description=__doc__.splitlines()[0])
    from . import __version__

    parser.add_argument("--version", action="version", version=f"fricsym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add, _) in COMMANDS.items():
        add(sub.add_parser(name, help=help_text, description=help_text))
    from .book import add_command as add_book_command  # imports no Sphinx until the book is built

    add_book_command(sub)
    sub.add_parser("design", help="gain design in physical units (python -m fricsym design --help)", add_help=False)
    args = parser.parse_args(argv)
    if args.command == "book":
        return args.run(parser, args)
    return COMMANDS[args.command][2](args, parser)


if __name__ == "__main__":
    sys.exit(main())

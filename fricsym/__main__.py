"""Command line: ``python -m fricsym reproduce`` (the main job) and ``python -m fricsym formulas``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fricsym", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="execute every chapter notebook headless and summarise its checks")
    rep.add_argument("--notebooks", type=Path, default=Path("notebooks"), help="folder of the notebooks")
    rep.add_argument("--out", type=Path, default=Path("build/reproduce"), help="output folder")
    rep.add_argument("--fast", action="store_true", help="coarser grids, same assertions (what the tests use)")
    rep.add_argument("--only", default=None, help="run only notebooks whose file name contains this text")
    rep.add_argument("--timeout", type=int, default=1800, help="seconds allowed per cell")
    rep.add_argument("--update-notebooks", action="store_true",
                     help="write the executed notebooks back in place (developers: refresh committed outputs)")
    sub.add_parser("formulas", help="list the generated formulas with their thesis equations")
    from .book import add_command as add_book_command  # imports no Sphinx until the book is built

    add_book_command(sub)
    sub.add_parser("design", help="gain design in physical units (python -m fricsym design --help)", add_help=False)
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["design"]:  # the design command parses its own options
        from .design import main as design_main

        return design_main(argv[1:])
    args = parser.parse_args(argv)

    if args.command == "reproduce":
        from .reproduce import reproduce

        if not args.notebooks.is_dir():
            parser.error(f"--notebooks: folder {args.notebooks} not found (run from the repository root)")
        try:
            results = reproduce(args.notebooks, args.out, fast=args.fast, only=args.only, timeout=args.timeout,
                                update=args.update_notebooks)
        except FileNotFoundError as exc:
            parser.error(f"--only/--notebooks: {exc}")
        return 0 if all(r.passed for r in results) else 1
    if args.command == "formulas":
        from . import formulas

        for name in formulas.names():
            obj = getattr(formulas, name)
            spec = getattr(obj, "spec", None)
            if spec is not None:
                what = f"{spec.equation}: {spec.description}"
            else:
                what = (obj.__doc__ or "").strip().splitlines()[0] if obj.__doc__ else ""
            print(f"{name:<45} {what}")
        return 0
    if args.command == "book":
        return args.run(parser, args)
    return 2


if __name__ == "__main__":
    sys.exit(main())

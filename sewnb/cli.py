"""``python -m sewnb <command>``.

Commands live one per module in :mod:`sewnb.commands` (their shared options in
:mod:`sewnb.commands._common`); each module defines
``register(subparsers)`` which adds its sub-parser and sets ``func`` (called with the parsed
args, returning an exit code). Discovery is automatic, so adding a command touches one file.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from .core.errors import SewnbError


def build_parser() -> argparse.ArgumentParser:
    from . import __version__, commands

    parser = argparse.ArgumentParser(
        prog="python -m sewnb",
        description="sewnb: sewing patterns via latent flow matching of implicit fields (tutorial package)",
    )
    parser.add_argument("--version", action="version", version=f"sewnb {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except SewnbError as e:
        print(f"sewnb: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

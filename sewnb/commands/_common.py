"""What the commands share: ``--json FILE``, ``<verb> <model>`` sub-commands, the command line
that a run records in its metrics."""
from __future__ import annotations

import argparse
import sys


def command_line() -> str:
    """This process's command line as a user would type it (``python -m sewnb ...``)."""
    if sys.argv[0].endswith("__main__.py"):
        return "python -m sewnb " + " ".join(sys.argv[1:])
    return " ".join(sys.argv)


def add_json_option(p: argparse.ArgumentParser) -> None:
    """``--json FILE``: every report command writes its numbers as flat JSON too."""
    p.add_argument("--json", metavar="FILE", default=None, help="also write the numbers as flat JSON")


def contributed(verb: str) -> dict:
    """The ``<verb> <model>`` sub-commands that other command modules contribute: a module
    ``sewnb/commands/<stage>.py`` may define ``SUBCOMMANDS = {"evaluate": {"refit": (add, run)}}``,
    so a new stage adds its ``train``/``evaluate`` entry in its own file."""
    import importlib
    import pkgutil

    from .. import commands

    found = {}
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        found.update(getattr(module, "SUBCOMMANDS", {}).get(verb, {}))
    return found


def add_model_subcommands(p: argparse.ArgumentParser, models: dict, verb: str) -> None:
    """``python -m sewnb <verb> <model> ...``: ``models`` maps a model name to
    ``(add_arguments(parser), run(args))``; the entries other command modules contribute
    (:func:`contributed`) come after them."""
    msub = p.add_subparsers(dest="model", metavar="<model>", required=True)
    extra = {k: v for k, v in contributed(verb).items() if k not in models}
    for name, (add, func) in {**models, **extra}.items():
        mp = msub.add_parser(name, help=f"{verb} the {name}")
        add(mp)
        mp.set_defaults(func=func)

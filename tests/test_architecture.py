"""The package's layers, read from the source: packages import each other only in the order that
``docs/ARCHITECTURE.md`` documents, no module imports itself back through others, and the sim
stage's modules follow their documented order (draping a pattern walks down it once)."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "sewnb"
DOC = ROOT / "docs" / "ARCHITECTURE.md"


def _block(name: str) -> list[list[str]]:
    """The fenced block ```<name> of the architecture document: one rank per line."""
    m = re.search(rf"```{name}\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert m, f"docs/ARCHITECTURE.md has no ```{name} block"
    return [line.split("#")[0].split() for line in m.group(1).splitlines() if line.split("#")[0].strip()]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every ``sewnb`` module a file imports (module level or inside functions), absolute names."""
    mod = _module_name(path)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "sewnb"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "sewnb":
                continue
            for a in node.names:  # ``from sewnb.x import y``: y may be a module
                sub = f"{target}.{a.name}"
                out.add(sub if (PKG.parent / (sub.replace(".", "/") + ".py")).exists()
                        or (PKG.parent / sub.replace(".", "/")).is_dir() else target)
    return out


FILES = sorted(PKG.rglob("*.py"))
GRAPH = {_module_name(f): _imports(f) for f in FILES}


def _stage(module: str) -> str:
    """``sewnb.sim.cloth`` -> ``sim``; top-level modules (``sewnb.cli``) are their own stage."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "sewnb"


def test_every_package_is_in_the_documented_layers():
    ranks = {p for rank in _block("layers") for p in rank}
    stages = {_stage(m) for m in GRAPH} - {"sewnb", "__main__"}
    assert stages <= ranks, f"packages missing from docs/ARCHITECTURE.md's layers: {sorted(stages - ranks)}"


def test_packages_import_only_downwards():
    rank = {p: i for i, line in enumerate(_block("layers")) for p in line}
    bad = []
    for mod, deps in GRAPH.items():
        here = _stage(mod)
        if here in ("sewnb", "__main__"):  # the root re-exports and the entry point sit on top
            continue
        for dep in deps:
            there = _stage(dep)
            if there != here and rank.get(there, -1) >= rank[here]:
                bad.append(f"{mod} imports {dep} ({here} sits below {there})")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    state: dict[str, int] = {}
    cycles = []

    def visit(m, path):
        state[m] = 1
        for d in sorted(GRAPH.get(m, ())):
            if d not in GRAPH or d == m:
                continue
            if state.get(d) == 1:
                cycles.append(" -> ".join(path[path.index(d):] + [d]))
            elif d not in state:
                visit(d, path + [d])
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m, [m])
    assert not cycles, "\n".join(cycles)


@pytest.mark.parametrize("stage", ["sim"])
def test_modules_of_a_stage_follow_their_documented_order(stage):
    order = {f"sewnb.{stage}.{m}": i for i, line in enumerate(_block(f"{stage}-order")) for m in line}
    modules = {m for m in GRAPH if _stage(m) == stage and m != f"sewnb.{stage}"}
    assert modules <= set(order), f"modules missing from the {stage}-order block: {sorted(modules - set(order))}"
    bad = [f"{m} imports {d}" for m in modules for d in GRAPH[m] if d in order and order[d] >= order[m] and d != m]
    assert not bad, "\n".join(bad)


def test_the_light_commands_do_not_import_torch():
    """``--help``, ``validate`` and ``stats`` only read JSON: building the parser imports no torch."""
    import subprocess
    import sys

    code = "import sys; from sewnb.cli import build_parser; build_parser(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"

"""Tracked text files speak to their readers: no development history (numbered work sessions,
one-off scripts named as such, issue numbers). Measurements and the variants tried live in
``benchmarks/RESULTS.md``, stated with their commands."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from sewnb.core.config import REPO_DIR

# The markers, case-insensitive. Written in pieces so that this file does not match itself.
MARKERS = [
    r"\bsessions? \d",                # a numbered session, singular or plural
    "throw" + "away",
    r"\bthis " + "session",
    r"\bprevious " + "session",
    r"\bissue #?\d+",                 # an issue number, with or without '#'
]
PATTERN = re.compile("|".join(f"(?:{m})" for m in MARKERS), re.IGNORECASE)

SUFFIXES = {".py", ".md", ".ipynb", ".yml", ".yaml", ".toml"}
EXCLUDED_DIRS = (".ci/",)  # CI plumbing, not read by users
# Files allowed to carry markers, each with its reason (none today). Keep this list short.
ALLOWED: set[str] = set()


def scanned_files(root: Path = REPO_DIR) -> list[str]:
    """The tracked text files the check reads (``git ls-files``), relative to ``root``."""
    out = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True).stdout
    return [f for f in out.splitlines()
            if (Path(f).suffix in SUFFIXES or Path(f).name == "Makefile")
            and not f.startswith(EXCLUDED_DIRS) and f not in ALLOWED]


def history_markers(path: Path) -> list[tuple[int, str]]:
    """``(line number, line)`` of every line of ``path`` with a development-history marker."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (UnicodeDecodeError, FileNotFoundError):
        return []
    return [(i, line.strip()) for i, line in enumerate(text.splitlines(), 1) if PATTERN.search(line)]


def test_no_development_history_in_tracked_text_files():
    try:
        files = scanned_files()
    except (OSError, subprocess.CalledProcessError) as e:
        pytest.skip(f"not a git checkout, cannot list the tracked files: {e}")
    found = [f"{f}:{n}: {line[:160]}" for f in files for n, line in history_markers(REPO_DIR / f)]
    assert not found, ("development history in tracked files (state what the code does and why; "
                       "measurements go to benchmarks/RESULTS.md):\n" + "\n".join(found))


@pytest.mark.parametrize("line", [
    "# measured in sess" + "ion 14 on a slower host",
    "a " + "throw" + "away script counted them",
    "as in the previous " + "session's run",
    "Measured in this " + "session, beside other jobs",
    "target (iss" + "ue 3): 60 s",
    "see Issue #" + "38",
])
def test_the_check_catches_a_planted_line(tmp_path, line):
    f = tmp_path / "planted.py"
    f.write_text('"""A module."""\nx = 1\n' + line + "\n")
    assert history_markers(f) == [(3, line.strip())]


def test_the_check_passes_plain_prose(tmp_path):
    f = tmp_path / "plain.md"
    f.write_text("The session object holds the state.\nIssues are tracked elsewhere; 2 sessions.\n"
                 "A stiffer cloth holds sleeves out (benchmarks/RESULTS.md).\n")
    assert history_markers(f) == []

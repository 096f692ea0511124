"""The spec files a pattern benchmark reads: those under the given folders, or the shared GCD samples."""
from __future__ import annotations

import sys
from pathlib import Path


def spec_files(folders) -> list[Path] | None:
    """Every ``*_specification.json`` under ``folders`` (default: the shared ``gcd_samples``), sorted;
    None after printing why when there is nothing to read."""
    from sewnb.core.config import shared_data_dir

    folders = [Path(f) for f in folders]
    if not folders:
        if shared_data_dir() is None:
            print("no folders given and shared/data is absent", file=sys.stderr)
            return None
        folders = [shared_data_dir() / "gcd_samples"]
    files = sorted(f for d in folders for f in d.rglob("*_specification.json"))
    if not files:
        print(f"no *_specification.json under {', '.join(map(str, folders))}", file=sys.stderr)
        return None
    return files

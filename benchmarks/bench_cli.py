"""Start-up time of the command line: ``python -m sewnb --help`` and the light commands.

    .venv/bin/python benchmarks/bench_cli.py [--repeat 5] [--json FILE]

Each command runs ``--repeat`` times in a fresh interpreter; the table shows the median and the
largest wall time, and whether torch was imported (``-X importtime`` of one more run). Target:
``--help`` within 1 s on the 2-core machine; ``validate`` and ``stats`` never import torch (they
read and check JSON).
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
COMMANDS = {
    "--help": ["--help"],
    "validate --help": ["validate", "--help"],
    "validate data_samples/patterns": ["validate", str(REPO / "data_samples" / "patterns")],
    "stats data_samples/patterns": ["stats", str(REPO / "data_samples" / "patterns")],
}


def timed(args: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sewnb", *args], cwd=REPO, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def imports_torch(args: list[str]) -> bool:
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "sewnb", *args], cwd=REPO,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True).stderr
    return any(line.rstrip().endswith("| torch") for line in out.splitlines())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    from sewnb.core.report import emit

    rows = []
    for name, cmd in COMMANDS.items():
        times = [timed(cmd) for _ in range(args.repeat)]
        rows.append({"command": f"python -m sewnb {name}", "median_s": statistics.median(times), "max_s": max(times),
                     "imports_torch": imports_torch(cmd)})
    load = os.getloadavg()[0]
    emit(rows, title=f"sewnb command start-up ({args.repeat} runs each; load average {load:.2f})",
         json_path=args.json, key="command")
    return 0


if __name__ == "__main__":
    sys.exit(main())

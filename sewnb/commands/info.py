"""``python -m sewnb info``: the environment report and where sewnb reads and writes."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("info", help="print the environment report and sewnb's paths")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..core import config

    config.setup(args.seed)
    print(f"data_samples: {config.data_dir()}")
    print(f"checkpoints:  {config.checkpoint_dir()}")
    print(f"cache:        {config.cache_dir()}")
    shared = config.shared_data_dir()
    print(f"shared data:  {shared if shared else '(absent)'}")
    return 0

"""GarmentCodeData-layout folders: ``<root>/.../<id>/<id>_specification.json`` with siblings
``<id>_design_params.yaml`` and ``<id>_body_measurements.yaml``, plus an optional split file.

:class:`GCDDataset` reads sewnb's generated folders and real GCD alike. The split file is
GCD's ``GarmentCodeData_v2_official_train_valid_test_data_split.json`` or sewnb's
``sewnb_split.json`` (same format: ``{"train"|"training": [...], "validation": [...],
"test": [...]}``, entries are ids or paths ending in the id).
"""
from __future__ import annotations

import json
from pathlib import Path

from .errors import SewnbError

SPEC_SUFFIX = "_specification.json"
SPLIT_FILES = ("GarmentCodeData_v2_official_train_valid_test_data_split.json", "sewnb_split.json")
SPLIT_KEYS = {"train": ("train", "training"), "validation": ("validation", "valid", "val"), "test": ("test",)}


def find_specs(root) -> dict[str, Path]:
    """``{id: spec path}`` for every ``<id>/<id>_specification.json`` under ``root`` (sorted)."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob(f"*{SPEC_SUFFIX}")):
        sid = p.name[: -len(SPEC_SUFFIX)]
        if not sid.startswith(".") and sid not in out:
            out[sid] = p
    return out


def find_split_file(root) -> Path | None:
    root = Path(root)
    for name in SPLIT_FILES:
        for cand in (root / name, root.parent / name):
            if cand.is_file():
                return cand
    return None


def read_split(path) -> dict[str, list[str]]:
    """``{"train": [...], "validation": [...], "test": [...]}`` of ids (basenames)."""
    try:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as e:
        raise SewnbError(f"cannot read split file ({e})", file=path) from e
    out = {}
    for split, keys in SPLIT_KEYS.items():
        for k in keys:
            if k in d:
                out[split] = [Path(str(x).rstrip("/")).name for x in d[k]]
                break
    return out


class GCDDataset:
    """Patterns of a GCD-layout folder, optionally restricted to one split.

    ``for sid, pattern in ds`` iterates ``(id, Pattern)``; ``ds[i]`` loads the i-th pattern;
    :meth:`iter_panels` yields ``(id, panel_name, Panel)``.
    """

    def __init__(self, root, split: str | None = None):
        self.root = Path(root)
        if not self.root.is_dir():
            raise SewnbError("dataset folder does not exist", file=self.root)
        self.paths = find_specs(self.root)
        self.split_file = find_split_file(self.root)
        self.splits = read_split(self.split_file) if self.split_file else {}
        if split is not None:
            split = "train" if split == "training" else split
            if split not in SPLIT_KEYS:
                raise SewnbError(f"unknown split {split!r} (train, validation, test)", file=self.root)
            if split not in self.splits:
                raise SewnbError(f"no {split!r} list (split file: {self.split_file})", file=self.root)
            keep = set(self.splits[split])
            self.paths = {k: v for k, v in self.paths.items() if k in keep}
        self.split = split
        self.ids = list(self.paths)

    def __len__(self) -> int:
        return len(self.ids)

    def __repr__(self) -> str:
        return f"GCDDataset({str(self.root)!r}, split={self.split!r}, {len(self)} patterns)"

    def path(self, sid: str) -> Path:
        return self.paths[sid]

    def load(self, sid: str):
        from .pattern import load_pattern

        p = load_pattern(self.paths[sid])
        p.name = sid
        return p

    def __getitem__(self, i: int):
        return self.load(self.ids[i])

    def __iter__(self):
        for sid in self.ids:
            yield sid, self.load(sid)

    def iter_panels(self):
        for sid, pattern in self:
            for name, panel in pattern.panels.items():
                yield sid, name, panel

    def _sibling(self, sid: str, suffix: str) -> Path:
        return self.paths[sid].with_name(f"{sid}{suffix}")

    def design(self, sid: str) -> dict | None:
        """The ``design`` block of ``<id>_design_params.yaml`` (None if absent)."""
        import yaml

        p = self._sibling(sid, "_design_params.yaml")
        return (yaml.safe_load(p.read_text(encoding="utf-8")) or {}).get("design") if p.is_file() else None

    def body(self, sid: str) -> dict | None:
        """``<id>_body_measurements.yaml`` (None if absent)."""
        from .garments.body_measurements import load_body

        p = self._sibling(sid, "_body_measurements.yaml")
        return load_body(p) if p.is_file() else None

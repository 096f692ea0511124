"""The patterns of a GarmentCodeData-layout folder as a dataset (:class:`GCDDataset`), optionally
one split of it; sewnb's generated folders and real GCD alike. Folder layout and split files:
:mod:`sewnb.pattern.folders`.
"""
from __future__ import annotations

from pathlib import Path

from ..core.errors import SewnbError
from ..pattern.folders import SPLIT_KEYS, find_split_file, read_split, specs_by_id


class GCDDataset:
    """Patterns of a GCD-layout folder, optionally restricted to one split.

    ``for sid, pattern in ds`` iterates ``(id, Pattern)``; ``ds[i]`` loads the i-th pattern;
    :meth:`iter_panels` yields ``(id, panel_name, Panel)``.

    Every spec is read as ``validate`` checks it (:func:`sewnb.pattern.gcio.load_valid_pattern`):
    :meth:`load` raises a :class:`~sewnb.core.errors.PatternError` naming the file, panel and edge
    of a broken spec, and :meth:`load_valid` leaves broken specs out and names them.
    ``check=False`` reads without the geometric checks (a folder already known to be sound).
    """

    def __init__(self, root, split: str | None = None, check: bool = True):
        self.root = Path(root)
        self.check = check
        if not self.root.is_dir():
            raise SewnbError("dataset folder does not exist", file=self.root)
        self.paths = specs_by_id(self.root)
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
        """The pattern of garment ``sid``; a :class:`PatternError` if its spec is broken."""
        from ..pattern import load_pattern
        from ..pattern.gcio import load_valid_pattern

        p = (load_valid_pattern if self.check else load_pattern)(self.paths[sid])
        p.name = sid
        return p

    def load_valid(self, ids=None) -> tuple[list, dict]:
        """``(patterns, bad)`` of garments ``ids`` (default: all): the sound patterns in order, and
        ``{id: PatternError}`` for each broken spec left out."""
        from ..core.errors import PatternError

        good, bad = [], {}
        for sid in self.ids if ids is None else ids:
            try:
                good.append(self.load(sid))
            except PatternError as e:
                bad[sid] = e
        return good, bad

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
        from ..garments.body_measurements import load_measurements

        p = self._sibling(sid, "_body_measurements.yaml")
        return load_measurements(p) if p.is_file() else None

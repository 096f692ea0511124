"""Paired data for estimation (paper 4.1): a garment's sewing pattern and the image of it draped.

Every garment of a GCD-layout folder is draped on the default body (:mod:`sewnb.sim.drape`) and
rendered from the front and the back (:mod:`sewnb.sim.render`), shaded and as a normal map. The
four views are stored as one PNG, a 2 x 2 sheet of ``size``-pixel views::

    shaded front | shaded back
    normal front | normal back

The shaded views tell garment from body by colour; the normal maps carry the folds and the
silhouette's 3D shape. A pair folder is itself a GCD-layout folder: ``<name>/<name>_specification.json``
(the pattern, copied), ``<name>/<name>_views.png`` (the sheet) and ``sewnb_split.json``, the
source folder's split restricted to the garments that draped. Garments whose drape fails the
draping-success checks (:mod:`sewnb.sim.dsr`) are left out and counted: an image of a garment
that slid off the body or does not settle is not an image of its pattern.

``python -m sewnb pairs --data DIR --out OUT`` builds such a folder (in parallel, resumable).
"""
from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError

VIEWS = (("shaded", "front"), ("shaded", "back"), ("normal", "front"), ("normal", "back"))
CHANNELS = 3 * len(VIEWS)  # the encoder's input channels
SHEET = "_views.png"


def render_sheet(garment_mesh, body_mesh, size: int = 128) -> np.ndarray:
    """The 2 x 2 view sheet (2 size, 2 size, 3) in [0, 1] of a draped garment (trimesh) on its body."""
    from ..sim.render import render

    views = [render([body_mesh, garment_mesh], view, size, mode) for mode, view in VIEWS]
    return np.concatenate([np.concatenate(views[:2], 1), np.concatenate(views[2:], 1)], 0)


def sheet_channels(sheet: np.ndarray) -> np.ndarray:
    """A sheet (2s, 2s, 3), uint8 or float in [0, 1], as the encoder's input (12, s, s) float32 in [0, 1]."""
    a = np.asarray(sheet)
    if a.ndim != 3 or a.shape[2] < 3 or a.shape[0] != a.shape[1] or a.shape[0] % 2:
        raise ConfigError(f"a view sheet is a square RGB image of 2 x 2 views, got shape {a.shape}")
    a = a[..., :3].astype(np.float32)
    if a.max() > 1.0:
        a = a / 255.0
    s = a.shape[0] // 2
    views = [a[:s, :s], a[:s, s:], a[s:, :s], a[s:, s:]]
    return np.concatenate([v.transpose(2, 0, 1) for v in views], 0)


def read_sheet(path) -> np.ndarray:
    """A view sheet PNG as uint8 (2s, 2s, 3); a file that is not one is a ConfigError naming it."""
    import matplotlib.image as mpimg

    try:
        img = mpimg.imread(str(path))
    except (OSError, ValueError, SyntaxError) as e:
        raise ConfigError(f"not a readable PNG ({type(e).__name__}: {e})", file=str(path)) from e
    if img.dtype != np.uint8:
        img = np.round(np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, 2)
    try:
        sheet_channels(img)
    except ConfigError as e:
        raise ConfigError(str(e), file=str(path)) from None
    return img[..., :3]


def write_pair(out, name: str, spec_path, sheet: np.ndarray) -> Path:
    """Write one pair (the spec copied, the sheet as PNG; atomic) into ``out/<name>/``."""
    from ..core.fileio import atomic_write_bytes
    from ..sim.render import save_image

    d = Path(out) / name
    d.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(d / f"{name}_specification.json", Path(spec_path).read_bytes())
    save_image(sheet, d / f"{name}{SHEET}")
    return d


def sheet_path(out, name: str) -> Path:
    return Path(out) / name / f"{name}{SHEET}"


def render_pairs(rows: list[dict], specs, out, body_spec=None, pants_apart: bool = True, size: int = 128,
                 drapes=None, progress: bool = True, allow=()) -> list[str]:
    """Render every garment whose drape row has no failure other than those in ``allow``; returns
    the names written (or found: a sheet already in ``out`` is kept, so a killed run resumes).
    ``drapes`` holds the draped meshes (``<name>/<name>_sim.ply``, :func:`sewnb.sim.dsr.drape_file`)."""
    import trimesh
    from tqdm.auto import tqdm

    from ..pattern import load_pattern
    from ..sim.body import drape_body, has_pants, load_body

    body = load_body(body_spec)
    body_meshes = {}  # one mesh per body pose: with the legs apart for pants, or not
    drapes = Path(drapes if drapes is not None else Path(out) / "drapes")
    kept = []
    todo = [(r, s) for r, s in zip(rows, specs) if set(r.get("failures", ["build"])) <= set(allow)]
    for r, s in tqdm(todo, desc="render", disable=not progress):
        name = r["name"]
        if not sheet_path(out, name).is_file():
            mesh = trimesh.load(drapes / name / f"{name}_sim.ply", process=False, force="mesh")
            names = load_pattern(s).panel_order
            pose = has_pants(names)
            if pose not in body_meshes:
                body_meshes[pose] = drape_body(names, body, pants_apart).mesh()
            sheet = render_sheet(mesh, body_meshes[pose], size)
            write_pair(out, name, s, sheet)
        kept.append(name)
    return kept


def rendered(out) -> list[str]:
    """The garments of a pair folder that have a view sheet."""
    return sorted(d.name for d in Path(out).iterdir() if sheet_path(out, d.name).is_file()) if Path(out).is_dir() \
        else []


def write_split(source, out, names) -> dict:
    """``out/sewnb_split.json``: the split of ``source`` restricted to ``names`` (a source without a
    split file, such as real GarmentCode samples, puts every garment in ``test``); returns it."""
    from ..core.fileio import atomic_write_json
    from ..learn.data import GCDDataset

    splits = GCDDataset(source).splits or {"test": list(names)}
    keep = set(names)
    split = {k: [i for i in ids if i in keep] for k, ids in splits.items()}
    atomic_write_json(Path(out) / "sewnb_split.json", split)
    return split


@dataclass
class PairSet:
    """The pairs of one split: ``names``, ``sheets`` uint8 (G, 2s, 2s, 3), ``specs`` (paths)."""

    names: list
    sheets: np.ndarray
    specs: list

    def __len__(self) -> int:
        return len(self.names)

    def channels(self, idx=None) -> np.ndarray:
        """The encoder input (G, 12, s, s) float32 of the pairs ``idx`` (default all)."""
        sel = self.sheets if idx is None else self.sheets[np.asarray(idx)]
        return np.stack([sheet_channels(s) for s in sel]) if len(sel) else np.zeros((0, CHANNELS, 1, 1), np.float32)


def load_pairs(folder, split: str = "all", limit: int | None = None) -> PairSet:
    """The pairs of ``folder`` in ``split`` (train | validation | test | all), in the split file's order."""
    folder = Path(folder)
    f = folder / "sewnb_split.json"
    if not f.is_file():
        raise ConfigError("not a pair folder (no sewnb_split.json); build one with python -m sewnb pairs",
                          file=str(folder))
    try:
        splits = json.loads(f.read_text())
    except ValueError as e:
        raise ConfigError(f"malformed split file: {e}", file=str(f)) from e
    if split == "all":
        names = [n for ids in splits.values() for n in ids]
    elif split in splits:
        names = list(splits[split])
    else:
        raise ConfigError(f"unknown split {split!r}; the folder has {sorted(splits)}", file=str(f))
    names = [n for n in names if sheet_path(folder, n).is_file()][:limit]
    sheets = np.stack([read_sheet(sheet_path(folder, n)) for n in names]) if names else np.zeros((0, 2, 2, 3), np.uint8)
    return PairSet(names, sheets, [folder / n / f"{n}_specification.json" for n in names])


def copy_pairs(src, dst, names) -> None:
    """Copy the pairs ``names`` of ``src`` with their split into ``dst`` (a small sample set)."""
    from ..core.fileio import atomic_write_json

    src, dst = Path(src), Path(dst)
    splits = json.loads((src / "sewnb_split.json").read_text())
    keep = set(names)
    for n in names:
        shutil.copytree(src / n, dst / n, dirs_exist_ok=True,
                        ignore=lambda d, files: [f for f in files if not (f.endswith(SHEET) or
                                                                         f.endswith("_specification.json"))])
    atomic_write_json(dst / "sewnb_split.json", {k: [i for i in v if i in keep] for k, v in splits.items()})

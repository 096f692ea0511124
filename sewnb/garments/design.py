"""Design parameters of the garment generator: specs with ranges, a seeded sampler, YAML I/O.

A design is a nested dict ``{group: {name: value}}`` (groups ``meta``, ``top``, ``sleeve``,
``collar``, ``skirt``, ``pants``, ``waistband``), like GarmentCode's ``design_params.yaml``.
It is saved beside the pattern as ``<id>_design_params.yaml`` (``design:`` block).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import yaml

from ..core.errors import ConfigError
from ..core.fileio import atomic_write_text

# GCD's garment-type mix (docs/ARCHITECTURE.md §4)
FAMILIES = ("dress", "top", "skirt", "pants", "jumpsuit")
FAMILY_WEIGHTS = (0.36, 0.27, 0.23, 0.075, 0.065)


@dataclass(frozen=True)
class Param:
    """One design parameter: ``kind`` float|int|choice|bool; ``choices`` weights for choice/bool."""

    group: str
    name: str
    kind: str
    default: object
    low: float = 0.0
    high: float = 1.0
    choices: tuple = ()
    weights: tuple = ()

    @property
    def key(self) -> str:
        return f"{self.group}.{self.name}"

    def sample(self, rng: np.random.Generator):
        if self.kind == "float":
            return float(rng.uniform(self.low, self.high))
        if self.kind == "int":
            return int(rng.integers(int(self.low), int(self.high) + 1))
        if self.kind == "bool":
            return bool(rng.random() < (self.weights[0] if self.weights else 0.5))
        w = np.asarray(self.weights or [1.0] * len(self.choices), dtype=float)
        return self.choices[int(rng.choice(len(self.choices), p=w / w.sum()))]

    def check(self, value):
        ok = {"float": lambda v: self.low <= float(v) <= self.high,
              "int": lambda v: int(v) == v and self.low <= v <= self.high,
              "bool": lambda v: isinstance(v, bool),
              "choice": lambda v: v in self.choices}[self.kind]
        try:
            good = ok(value)
        except (TypeError, ValueError):
            good = False
        if not good:
            rng = self.choices if self.kind == "choice" else (self.low, self.high)
            raise ConfigError(f"design parameter {self.key}={value!r} outside {rng}")


P = Param
PARAMS = (
    P("meta", "family", "choice", "dress", choices=FAMILIES, weights=FAMILY_WEIGHTS),
    # torso (tops.py): length below the waist (0 = waist-length bodice), ease, neckline
    P("top", "length", "float", 12.0, 0.0, 28.0),
    P("top", "ease", "float", 8.0, 2.0, 20.0),
    P("top", "fitted", "bool", True, weights=(0.5,)),
    P("top", "strapless", "bool", False, weights=(0.08,)),
    P("top", "neckline", "choice", "crew", choices=("crew", "v", "scoop", "square", "boat"),
      weights=(0.3, 0.25, 0.2, 0.15, 0.1)),
    P("top", "neck_depth", "float", 8.0, 2.0, 22.0),
    P("top", "neck_width", "float", 2.0, 0.0, 7.0),
    P("top", "armhole", "choice", "cubic", choices=("cubic", "quadratic", "circle"), weights=(0.4, 0.35, 0.25)),
    P("top", "armhole_depth", "float", 0.3, 0.1, 0.45),
    # sleeves (sleeves.py)
    P("sleeve", "length", "float", 0.45, 0.0, 1.0),
    P("sleeve", "sleeveless", "bool", False, weights=(0.2,)),
    P("sleeve", "cap_angle", "float", 20.0, 5.0, 35.0),
    P("sleeve", "end_width", "float", 0.8, 0.55, 1.1),
    P("sleeve", "cuff", "choice", "none", choices=("none", "band", "flared"), weights=(0.6, 0.25, 0.15)),
    P("sleeve", "cuff_length", "float", 6.0, 3.0, 12.0),
    # collars and hoods (collars.py)
    P("collar", "kind", "choice", "none", choices=("none", "band", "hood"), weights=(0.7, 0.2, 0.1)),
    P("collar", "height", "float", 5.0, 2.5, 9.0),
    # skirts (skirts.py)
    P("skirt", "kind", "choice", "aline", choices=("straight", "aline", "pencil", "circle", "gores", "godet", "tiered"),
      weights=(0.12, 0.18, 0.15, 0.15, 0.2, 0.1, 0.1)),
    P("skirt", "length", "float", 55.0, 25.0, 100.0),
    P("skirt", "flare", "float", 10.0, 0.0, 30.0),
    P("skirt", "circle", "float", 0.75, 0.4, 1.0),
    P("skirt", "n_gores", "int", 6, 4, 15),
    P("skirt", "n_godets", "int", 2, 1, 4),
    P("skirt", "godet_width", "float", 20.0, 8.0, 35.0),
    P("skirt", "n_tiers", "int", 2, 2, 3),
    P("skirt", "gather", "float", 1.3, 1.1, 1.6),
    P("skirt", "slit", "bool", False, weights=(0.4,)),
    P("skirt", "darts", "bool", True, weights=(0.6,)),
    # pants (pants.py)
    P("pants", "length", "float", 0.9, 0.35, 1.0),
    P("pants", "ease", "float", 6.0, 2.0, 16.0),
    P("pants", "hem_width", "float", 0.45, 0.3, 0.7),
    P("pants", "cuff", "bool", False, weights=(0.35,)),
    P("pants", "cuff_length", "float", 6.0, 3.0, 10.0),
    # waistband (waistband.py)
    P("waistband", "present", "bool", True, weights=(0.55,)),
    P("waistband", "width", "float", 5.0, 2.5, 9.0),
    P("waistband", "curved", "bool", True, weights=(0.5,)),
)
SPECS = {p.key: p for p in PARAMS}


def default_design(family: str = "dress") -> dict:
    d: dict = {}
    for p in PARAMS:
        d.setdefault(p.group, {})[p.name] = p.default
    d["meta"]["family"] = family
    return check_design(d)


def sample_design(rng, family: str | None = None) -> dict:
    """Every parameter drawn from its range (seeded); ``family`` fixes ``meta.family``."""
    rng = np.random.default_rng(rng)
    d: dict = {}
    for p in PARAMS:
        d.setdefault(p.group, {})[p.name] = p.sample(rng)
    if family is not None:
        d["meta"]["family"] = family
    return check_design(d)


def check_design(design: dict) -> dict:
    """Raise :class:`ConfigError` for unknown families or values outside their ranges."""
    for p in PARAMS:
        if p.group in design and p.name in design[p.group]:
            p.check(design[p.group][p.name])
    return design


def save_design(design: dict, path) -> None:
    atomic_write_text(path, yaml.safe_dump({"design": design}, sort_keys=True))


def load_design(path) -> dict:
    """``<id>_design_params.yaml`` → design (missing values take their defaults)."""
    try:
        with open(path, encoding="utf-8") as f:
            d = yaml.safe_load(f) or {}
        base = default_design()
        for g, vals in d.get("design", d).items():
            base.setdefault(g, {}).update(vals)
        return check_design(base)
    except ConfigError as e:
        raise ConfigError(e.message, file=path) from e
    except (OSError, yaml.YAMLError, AttributeError, TypeError) as e:
        raise ConfigError(f"cannot read design parameters ({e})", file=path) from e

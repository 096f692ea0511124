"""Whole garments: ``generate_garment(family, design, body, rng) -> Pattern`` and
``sample_garment(rng)`` with GCD's family mix (dress 36 %, top 27 %, skirt 23 %, pants 7.5 %,
jumpsuit 6 %).

Dresses and jumpsuits are a waist-length bodice sewn at the waist to a skirt or pants; a
waistband, when present, sits between and adapts the two waist splits. The intended length
ratio of every stitch (1 for plain seams, ``1/gather`` for tiers) is kept in
``pattern.meta["extra"]["sewnb"]["stitch_ratios"]``.
"""
from __future__ import annotations

import numpy as np

from ..pattern import Pattern
from .body_measurements import mean_body, sample_body
from .builder import Garment
from .collars import add_collar
from .design import FAMILIES, check_design, default_design, sample_design
from .pants import build_pants
from .skirts import build_skirt, needs_own_waist
from .sleeves import add_sleeves
from .tops import build_torso
from .waistband import build_waistband


def resolve_design(design: dict) -> dict:
    """Apply the generator's consistency rules (a hood needs a shallow crew/V neckline)."""
    d = {g: dict(v) for g, v in design.items()}
    if d["collar"]["kind"] == "hood":
        if d["top"]["neckline"] not in ("crew", "v"):
            d["top"]["neckline"] = "crew"
        d["top"]["neck_depth"] = min(d["top"]["neck_depth"], 10.0)
    return d


def _upper(design, body, at_waist: bool) -> tuple[Garment, dict]:
    g, iface = build_torso(design, body, at_waist)
    if not design["top"]["strapless"]:
        if not design["sleeve"]["sleeveless"] and design["sleeve"]["length"] > 0.05:
            add_sleeves(g, design, body)
        if design["collar"]["kind"] != "none":
            add_collar(g, design, body)
    return g, iface


def _join(g: Garment, upper: dict, lower: dict) -> None:
    """Sew interface edges pairwise (same order −X → +X, same lengths)."""
    for side in ("front", "back"):
        for (a, ka, _la), (b, kb, _lb) in zip(upper[side], lower[side], strict=True):
            g.sew(a, ka, b, kb)


def _lower(g: Garment, design, body, upper: dict | None, kind: str) -> None:
    """Add a skirt or pants under ``upper`` (a bodice interface or None), with a waistband when
    the design asks for one or the skirt sets its own waist split."""
    waist_y = body["_waist_level"]
    band = design["waistband"]["present"] or (upper is not None and kind == "skirt" and needs_own_waist(design))
    y_top = waist_y - design["waistband"]["width"] if band else waist_y
    lengths = None if upper is None else {s: [l for _, _, l in upper[s]] for s in upper}
    build = build_skirt if kind == "skirt" else build_pants
    lg, lower = build(design, body, lengths, y_top, own=band)
    g.merge(lg)
    if band:
        wg, top = build_waistband(design, lower, upper, waist_y)
        g.merge(wg)
        lower = top
        if upper is None:
            return
    if upper is not None:
        _join(g, upper, lower)
    else:  # the exposed waist edges are GarmentCode's interface to an upper garment
        for side in ("front", "back"):
            for name, key, _ in lower[side]:
                g.pieces[name].edges[g.pieces[name].index(key)]["label"] = "lower_interface"


def generate_garment(family: str, design: dict | None = None, body: dict | None = None, rng=None,
                     name: str | None = None) -> Pattern:
    """One garment of ``family`` (``dress``, ``top``, ``skirt``, ``pants``, ``jumpsuit``).

    ``design`` defaults to a sample from ``rng`` (or the defaults when ``rng`` is None);
    ``body`` defaults to ``mean_all``.
    """
    if family not in FAMILIES:
        from ..core.errors import ConfigError

        raise ConfigError(f"unknown garment family {family!r} (expected one of {FAMILIES})")
    if design is None:
        design = default_design(family) if rng is None else sample_design(rng, family)
    design = resolve_design(check_design({**design, "meta": {**design.get("meta", {}), "family": family}}))
    body = body or mean_body()
    if family in ("dress", "jumpsuit", "top"):
        g, iface = _upper(design, body, at_waist=family != "top")
    else:
        g, iface = Garment(family), None
    if family in ("dress", "skirt"):
        _lower(g, design, body, iface, "skirt")
    elif family in ("pants", "jumpsuit"):
        _lower(g, design, body, iface, "pants")
    meta = {"extra": {"sewnb": {"family": family}}}
    return _named(g.to_pattern(meta), name or family)


def _named(p: Pattern, name: str) -> Pattern:
    p.name = name
    return p


def sample_garment(rng, body: dict | None = None, sample_bodies: bool = False) -> tuple[Pattern, dict, dict]:
    """``(pattern, design, body)`` with the family drawn from GCD's mix (seeded)."""
    rng = np.random.default_rng(rng)
    design = resolve_design(sample_design(rng))
    if body is None:
        body = sample_body(rng) if sample_bodies else mean_body()
    return generate_garment(design["meta"]["family"], design, body), design, body

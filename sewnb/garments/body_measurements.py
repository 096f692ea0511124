"""Body measurements with GarmentCode's names (cm, degrees) and a seeded body sampler.

``MEAN_ALL`` is transcribed from GarmentCode's ``assets/bodies/mean_all.yaml`` (the neutral
body in ``shared/data/bodies``) so sewnb works without the shared data. Derived ``_`` keys
follow GarmentCode's ``BodyParameters`` (``_waist_level = height - head_l - waist_line``,
``_leg_length = _waist_level - hips_line``, ...), as stored next to every GCD sample.
"""
from __future__ import annotations

import numpy as np
import yaml

from ..core.fileio import atomic_write_text

# GarmentCode's default body (Korosteleva & Sorkine-Hornung 2023), assets/bodies/mean_all.yaml
# (cm; arm_pose_angle and shoulder_incl in degrees); also the defaults of sewnb.sim.body.Body
MEAN_ALL = {
    "arm_length": 53.9697, "arm_pose_angle": 45.483, "armscye_depth": 12.8679,
    "back_width": 47.6761, "bum_points": 18.2342, "bust": 99.8407, "bust_line": 25.6947,
    "bust_points": 16.9463, "crotch_hip_diff": 8.81363, "head_l": 26.3262, "height": 171.99,
    "hip_back_width": 54.8237, "hip_inclination": 9.86489, "hips": 103.478, "hips_line": 23.4837,
    "leg_circ": 60.2039, "neck_w": 18.9328, "shoulder_incl": 21.6777, "shoulder_w": 36.4568,
    "underbust": 86.2455, "vert_bust_line": 21.1388, "waist": 84.3338, "waist_back_width": 39.1358,
    "waist_line": 36.8913, "waist_over_bust_line": 40.5603, "wrist": 16.5945,
}
# measurements that scale with height (lengths) vs with girth (circumferences and widths)
LENGTHS = ("arm_length", "armscye_depth", "bust_line", "crotch_hip_diff", "head_l", "height",
           "hips_line", "vert_bust_line", "waist_line", "waist_over_bust_line")
GIRTHS = ("back_width", "bum_points", "bust", "bust_points", "hip_back_width", "hips", "leg_circ",
          "neck_w", "shoulder_w", "underbust", "waist", "waist_back_width", "wrist")


def with_derived(body: dict) -> dict:
    """Add GarmentCode's derived ``_`` keys (``_waist_level``, ``_leg_length``, ...)."""
    b = dict(body)
    b["_waist_level"] = b["height"] - b["head_l"] - b["waist_line"]
    b["_leg_length"] = b["_waist_level"] - b["hips_line"]
    b["_armscye_depth"] = b["armscye_depth"] + 2.5
    b["_shoulder_incl"] = b["shoulder_incl"]
    b["_bust_line"] = (b["bust_line"] + 2 * b["vert_bust_line"]) / 3
    b["_hip_inclination"] = b["hip_inclination"] / 2
    b["_base_sleeve_balance"] = b["shoulder_w"] - 2.0
    return b


def mean_body() -> dict:
    """GarmentCode's ``mean_all`` body with derived keys."""
    return with_derived(MEAN_ALL)


def sample_body(rng, spread: float = 1.0) -> dict:
    """A plausible body around ``mean_all``: height ×N(1, 0.04), girth ×N(1, 0.08), arm angle ±5°.

    Lengths scale together with height and girths together (with small independent jitter), so
    proportions stay human. ``spread=0`` returns the mean body.
    """
    rng = np.random.default_rng(rng)
    h = 1 + spread * np.clip(rng.normal(0, 0.04), -0.1, 0.1)
    g = 1 + spread * np.clip(rng.normal(0, 0.08), -0.2, 0.25)
    b = dict(MEAN_ALL)
    for k in LENGTHS:
        b[k] = MEAN_ALL[k] * h * (1 + spread * rng.normal(0, 0.01))
    for k in GIRTHS:
        b[k] = MEAN_ALL[k] * g * (1 + spread * rng.normal(0, 0.02))
    b["waist"] = min(b["waist"], 0.97 * b["bust"], 0.95 * b["hips"])
    b["arm_pose_angle"] = MEAN_ALL["arm_pose_angle"] + spread * float(np.clip(rng.normal(0, 2.5), -5, 5))
    b["shoulder_incl"] = MEAN_ALL["shoulder_incl"] + spread * float(np.clip(rng.normal(0, 1.5), -4, 4))
    return with_derived({k: float(v) for k, v in b.items()})


def save_body(body: dict, path) -> None:
    """``<id>_body_measurements.yaml`` in GCD's layout (``body:`` block)."""
    atomic_write_text(path, yaml.safe_dump({"body": {k: float(v) for k, v in sorted(body.items())}}))


def load_measurements(path) -> dict:
    """``<id>_body_measurements.yaml`` (names to numbers, under GCD's ``body:`` key or at the top)
    → measurements + derived keys; a :class:`ConfigError` naming the file if it is unreadable or
    not such a mapping (an empty file included)."""
    from ..core.errors import ConfigError

    try:
        with open(path, encoding="utf-8") as f:
            d = yaml.safe_load(f)
        d = d.get("body", d) if isinstance(d, dict) else None
        if not isinstance(d, dict):
            raise ConfigError("body measurements YAML must map names to numbers", file=path)
        body = {k: float(v) for k, v in d.items() if not k.startswith("_")}
        return with_derived({**MEAN_ALL, **body})
    except (OSError, yaml.YAMLError, AttributeError, TypeError, ValueError) as e:
        raise ConfigError(f"cannot read body measurements ({e})", file=path) from e

"""The garment generator: validity, seams (length ratio, 3D orientation), GarmentCode naming
and placement, determinism, design/body I/O."""
import json

import numpy as np
import pytest

from sewnb.core.errors import ConfigError
from sewnb.garments import (
    FAMILIES,
    default_design,
    generate_garment,
    load_design,
    mean_body,
    sample_body,
    sample_design,
    sample_garment,
    save_design,
)
from sewnb.garments.builder import split_curve
from sewnb.garments.checks import garment_problems, stitch_table
from sewnb.garments.skirts import gore_angles
from sewnb.pattern import geometry as G
from sewnb.pattern import load_pattern, pattern_to_dict, save_pattern


@pytest.fixture(scope="module")
def garments():
    return [sample_garment(np.random.default_rng([7, i]), sample_bodies=True) for i in range(200)]


def test_200_garments_valid_and_seams_match(garments):
    counts = {"invalid": 0, "ratio": 0, "orientation": 0, "loop": 0}
    for p, _d, _ in garments:
        for k, v in garment_problems(p).items():
            counts[k] += bool(v)
    assert counts == {"invalid": 0, "ratio": 0, "orientation": 0, "loop": 0}
    assert not any(pan.self_intersects() for p, _, _ in garments[:40] for pan in p.panels.values())


def test_family_mix_and_stitches(garments):
    fams = [d["meta"]["family"] for _, d, _ in garments]
    share = {f: fams.count(f) / len(fams) for f in FAMILIES}
    assert abs(share["dress"] - 0.36) < 0.1 and abs(share["top"] - 0.27) < 0.1
    assert all(len(p.stitches) >= 2 for p, _, _ in garments)
    # plain seams are exactly equal; tier gathers have their documented ratio
    rows = [r for p, _, _ in garments for r in stitch_table(p)]
    assert max(r["ratio_error"] for r in rows) < 1e-3
    assert any(abs(r["intended"] - 1) > 0.05 for r in rows)


def test_seams_between_parallel_panels_run_opposite():
    p = generate_garment("dress")
    for r in stitch_table(p):
        pa, pb = p.panels[r["a"][0]], p.panels[r["b"][0]]
        if np.allclose(pa.rotation, pb.rotation) and "crotch" not in str(r):
            assert r["dot"] < 0, r


@pytest.mark.parametrize("family", FAMILIES)
def test_garmentcode_names_labels_and_placement(family):
    design = default_design(family)
    design["waistband"]["present"] = False
    p = generate_garment(family, design)
    names = set(p.panels)
    labels = {e.label for pan in p.panels.values() for e in pan.edges}
    if family in ("dress", "top", "jumpsuit"):
        assert {"left_ftorso", "right_ftorso", "left_btorso", "right_btorso"} <= names
        assert {"left_sleeve_f", "right_sleeve_b"} <= names
        assert {"left_armhole", "right_armhole", "left_collar", "right_collar"} <= labels
        assert p.panels["left_ftorso"].is_ccw and not p.panels["left_btorso"].is_ccw
        assert p.panels["left_ftorso"].translation[2] == pytest.approx(30)
        assert p.panels["left_btorso"].translation[2] == pytest.approx(-25)
        arm = mean_body()["arm_pose_angle"]
        assert p.panels["left_sleeve_f"].rotation.tolist() == pytest.approx([0, 0, -arm])
        assert p.panels["right_sleeve_f"].rotation.tolist() == pytest.approx([0, 0, arm])
    if family in ("pants", "jumpsuit"):
        assert {"pant_f_l", "pant_f_r", "pant_b_l", "pant_b_r"} <= names
        assert p.panels["pant_f_l"].translation[2] == pytest.approx(25)
    if family in ("skirt", "pants"):
        assert "lower_interface" in labels
    for name, pan in p.panels.items():
        x = pan.to_world(pan.polygon(spacing=2.0))[:, 0].mean()
        if name.startswith("right_") or name.endswith("_r"):
            assert x < 0, name
        if name.startswith("left_") or name.endswith("_l"):
            assert x > 0, name
        assert np.linalg.norm(pan.vertices[0]) < 1e-9  # vertex 0 at the local origin
        world = pan.to_world(pan.vertices)
        assert world[:, 1].min() > 0 and world[:, 1].max() < mean_body()["height"] + 10


def test_skirt_kinds_and_gore_counts():
    for kind in ("straight", "aline", "pencil", "circle", "godet", "tiered"):
        d = default_design("skirt")
        d["skirt"]["kind"] = kind
        p = generate_garment("skirt", d)
        assert not any(garment_problems(p).values()), kind
        kinds = {e.kind for pan in p.panels.values() for e in pan.edges}
        if kind == "circle":
            assert "circle" in kinds
    for n in (4, 5, 7, 15):
        d = default_design("dress")
        d["skirt"].update(kind="gores", n_gores=n)
        p = generate_garment("dress", d)
        gores = [k for k in p.panels if k.startswith("skirt_panel_")]
        assert len(gores) == n and "wb_front" in p.panels
        assert not any(garment_problems(p).values()), n
        for k in gores:  # only rotations both GarmentCode conventions agree on
            r = p.panels[k].rotation
            assert (r[0] == 0 and r[2] == 0) or (r[0] == 180 and r[2] == -180)
    assert len(set(np.round(gore_angles(8), 6))) == 8


def test_deterministic_per_seed():
    a = sample_garment(np.random.default_rng([3, 14]))[0]
    b = sample_garment(np.random.default_rng([3, 14]))[0]
    c = sample_garment(np.random.default_rng([3, 15]))[0]
    assert json.dumps(pattern_to_dict(a)) == json.dumps(pattern_to_dict(b))
    assert json.dumps(pattern_to_dict(a)) != json.dumps(pattern_to_dict(c))


def test_save_load_roundtrip(tmp_path):
    p = generate_garment("jumpsuit", rng=5)
    save_pattern(p, tmp_path / "g_specification.json")
    q = load_pattern(tmp_path / "g_specification.json")
    assert q.panel_order == p.panel_order and len(q.stitches) == len(p.stitches)
    for k in p.panels:
        assert np.allclose(q.panels[k].edge_lengths(), p.panels[k].edge_lengths(), atol=1e-6)
    assert not any(garment_problems(q).values())


def test_design_and_body(tmp_path):
    d = sample_design(1)
    save_design(d, tmp_path / "d.yaml")
    assert load_design(tmp_path / "d.yaml") == d
    bad = default_design()
    bad["skirt"]["n_gores"] = 40
    with pytest.raises(ConfigError):
        generate_garment("dress", bad)
    with pytest.raises(ConfigError):
        generate_garment("cape")
    bodies = [sample_body(i) for i in range(50)]
    heights = np.array([b["height"] for b in bodies])
    assert 160 < heights.mean() < 184 and heights.std() > 2
    assert sample_body(0, spread=0)["height"] == pytest.approx(171.99)
    assert all(b["_waist_level"] == pytest.approx(b["height"] - b["head_l"] - b["waist_line"]) for b in bodies)


@pytest.mark.parametrize("kind,params", [("quadratic", ((0.3, 0.4),)), ("cubic", ((0.2, -0.3), (0.7, 0.5))),
                                         ("circle", (7.0, False, True)), ("circle", (6.0, True, False))])
def test_split_curve_traces_the_same_curve(kind, params):
    s, e = np.array([1.0, 2.0]), np.array([9.0, 5.0])
    arr = lambda k, p: np.array([p[0], float(p[1]), float(p[2])]) if k == "circle" else np.array(p)
    m, p0, p1 = split_curve(s, e, kind, params, 0.35)
    total = G.curve_length(kind, arr(kind, params), s, e)
    parts = G.curve_length(kind, arr(kind, p0), s, m) + G.curve_length(kind, arr(kind, p1), m, e)
    assert parts == pytest.approx(total, rel=1e-6)
    ref = G.curve_points(kind, arr(kind, params), s, e, np.linspace(0, 1, 400))
    mid = G.curve_points(kind, arr(kind, p1), m, e, [0.5])[0]
    assert np.min(np.linalg.norm(ref - mid, axis=1)) < 0.05


def test_checks_agree_with_real_garmentcode():
    """The seam checks pass GarmentCode's own patterns: loop direction on every panel, the
    orientation on almost every stitch (its short back-sleeve pieces are placed loosely)."""
    from sewnb.core import config
    from sewnb.garments.checks import loop_direction_problems
    from sewnb.learn.data import GCDDataset

    shared = config.shared_data_dir()
    if shared is None:
        pytest.skip("shared/data (real GarmentCodeData samples) is absent")
    ds = GCDDataset(shared / "gcd_samples")
    rows, loops = [], 0
    for i in range(0, len(ds), 9):
        p = ds[i]
        rows += stitch_table(p)
        loops += len(loop_direction_problems(p))
    assert loops == 0
    assert np.mean([r["orientation_ok"] for r in rows]) > 0.97


@pytest.mark.parametrize("neckline", ["crew", "v", "scoop", "square", "boat"])
def test_extreme_necklines_and_armholes_stay_simple(neckline):
    for depth, width, armhole, arm_depth in [(22, 7, "circle", 0.45), (2, 0, "cubic", 0.1), (22, 0, "quadratic", 0.45)]:
        d = default_design("top")
        d["top"].update(neckline=neckline, neck_depth=depth, neck_width=width, armhole=armhole,
                        armhole_depth=arm_depth, ease=2.0)
        p = generate_garment("top", d, body=sample_body(11))
        assert not any(garment_problems(p).values()), (neckline, depth, width, armhole)


def test_bad_design_and_body_files_name_the_file(tmp_path):
    from sewnb.garments import load_measurements

    bad = tmp_path / "x_design_params.yaml"
    bad.write_text("design:\n  skirt:\n    n_gores: 99\n")
    with pytest.raises(ConfigError, match="x_design_params.yaml.*n_gores"):
        load_design(bad)
    body = tmp_path / "x_body_measurements.yaml"
    body.write_text("body:\n  height: tall\n")
    with pytest.raises(ConfigError, match="x_body_measurements.yaml"):
        load_measurements(body)
    from sewnb.core import config

    shared = config.shared_data_dir()
    if shared is not None:  # the embedded mean_all equals GarmentCode's file, derived keys included
        real = load_measurements(shared / "bodies" / "mean_all_body_measurements_with_derived.yaml")
        assert all(real[k] == pytest.approx(v) for k, v in mean_body().items())

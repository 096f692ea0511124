"""GarmentCode spec reader/writer: every real spec loads, validates, round-trips within 1e-6 cm
and none self-intersect; legacy templates are rescaled and normalised; writes are atomic."""
import json
from pathlib import Path

import numpy as np
import pytest

from sewnb.core.config import shared_data_dir
from sewnb.core.errors import PatternError
from sewnb.pattern import load_pattern, pattern_from_dict, pattern_to_dict, save_pattern
from sewnb.pattern.examples import example_pattern

SHARED = shared_data_dir()
needs_data = pytest.mark.skipif(SHARED is None, reason="real GarmentCode data (../shared/data) is absent")


def real_specs() -> list[Path]:
    if SHARED is None:
        return []
    return sorted((SHARED / "gcd_samples").glob("*/*_specification.json")) + \
        sorted((SHARED / "garmentcode_assets").glob("*.json"))


def max_geometry_difference(p, q) -> float:
    """Largest distance (cm) between the two patterns' boundaries (2D) and placed boundaries (3D)."""
    assert list(p.panels) == list(q.panels)
    worst = 0.0
    for name, a in p.panels.items():
        b = q.panels[name]
        assert a.n_edges == b.n_edges and a.label == b.label
        pa, pb = a.polygon(n_per_edge=7), b.polygon(n_per_edge=7)
        worst = max(worst, np.abs(pa - pb).max(), np.abs(a.to_world(pa) - b.to_world(pb)).max())
        assert [e.kind for e in a.edges] == [e.kind for e in b.edges]
        assert [e.label for e in a.edges] == [e.label for e in b.edges]
    return float(worst)


def same_stitches(p, q) -> bool:
    return [(s.a, s.b, s.right_wrong) for s in p.stitches] == [(s.a, s.b, s.right_wrong) for s in q.stitches]


@needs_data
@pytest.mark.realdata
def test_every_real_spec_loads_validates_and_round_trips(tmp_path):
    files = real_specs()
    assert len(files) >= 362
    out, n_panels = tmp_path / "rt_specification.json", 0
    failures = []
    for k, f in enumerate(files):
        p = load_pattern(f)
        n_panels += p.n_panels
        problems = p.validate()
        if problems:
            failures.append(f"{f.name}: {problems[0]}")
        if k % 25 == 0:  # through a file (atomic write); the rest through the same JSON text in memory
            q = load_pattern(save_pattern(p, out))
        else:
            q = pattern_from_dict(json.loads(json.dumps(pattern_to_dict(p), indent=2)))
        if max_geometry_difference(p, q) > 1e-6 or not same_stitches(p, q):
            failures.append(f"{f.name}: round trip changed the pattern")
    assert not failures, failures[:5]
    assert n_panels > 3700


@needs_data
@pytest.mark.realdata
def test_no_real_panel_self_intersects_and_flipped_signs_do():
    from sewnb.pattern import Edge

    def flip(e):  # the opposite sign convention: v -> -v for Beziers, right -> not right for arcs
        if e.kind in ("quadratic", "cubic"):
            return Edge(e.start, e.end, e.kind, tuple((u, -v) for u, v in e.params), e.label)
        if e.kind == "circle":
            return Edge(e.start, e.end, e.kind, (e.params[0], e.params[1], not e.params[2]), e.label)
        return e

    files = real_specs()[:120]
    flipped = 0
    for f in files:
        for panel in load_pattern(f).panels.values():
            assert not panel.self_intersects(), f"{f.name}:{panel.name}"
            q = panel.copy()
            q.edges = [flip(e) for e in q.edges]
            flipped += q.self_intersects()
    assert flipped >= 20  # the sign convention is what keeps real panels simple


@needs_data
@pytest.mark.realdata
def test_gcd_spec_content_is_read_exactly():
    f = next(iter(real_specs()))
    raw = json.loads(f.read_text())
    p = load_pattern(f)
    assert p.name == f.parent.name
    assert p.panel_order == raw["pattern"]["panel_order"]
    assert len(p.stitches) == len(raw["pattern"]["stitches"])
    name = p.panel_order[0]
    rp = raw["pattern"]["panels"][name]
    assert np.array_equal(p.panels[name].vertices, np.array(rp["vertices"], dtype=float))
    assert np.array_equal(p.panels[name].translation, rp["translation"])
    for e, re in zip(p.panels[name].edges, rp["edges"]):
        assert [e.start, e.end] == re["endpoints"]
        if "curvature" in re:
            assert e.kind == re["curvature"]["type"]
    assert p.meta["properties"]["units_in_meter"] == 100


@needs_data
@pytest.mark.realdata
def test_legacy_template_is_rescaled_and_normalised_on_write(tmp_path):
    f = SHARED / "garmentcode_assets" / "legacy_tee_template.json"
    raw = json.loads(f.read_text())
    assert raw["properties"]["units_in_meter"] == 300
    p = load_pattern(f)
    back = p.panels["back"]
    assert np.allclose(back.vertices, np.array(raw["pattern"]["panels"]["back"]["vertices"]) / 3)
    assert np.allclose(back.translation, np.array(raw["pattern"]["panels"]["back"]["translation"]) / 3)
    assert back.edge_loop[0] == (0, 7)  # the legacy loop is not [i, i+1]
    assert back.edges[0].kind == "quadratic" and back.edges[0].params == ((0.5, -0.3),)
    assert p.meta["parameter_order"] == raw["parameter_order"]
    out = save_pattern(p, tmp_path / "tee_specification.json")
    written = json.loads(out.read_text())
    assert written["properties"]["units_in_meter"] == 100
    assert written["properties"]["curvature_coords"] == "relative"
    assert written["parameters"] == raw["parameters"]
    for panel in written["pattern"]["panels"].values():
        n = len(panel["edges"])
        assert [e["endpoints"] for e in panel["edges"]] == [[i, (i + 1) % n] for i in range(n)]
    q = load_pattern(out)
    assert max_geometry_difference(p, q) < 1e-6 and same_stitches(p, q)


@needs_data
@pytest.mark.realdata
def test_example_without_panel_order_keeps_file_order():
    f = SHARED / "garmentcode_assets" / "hoody_mean_specification.json"
    raw = json.loads(f.read_text())
    assert "panel_order" not in raw["pattern"]
    assert load_pattern(f).panel_order == list(raw["pattern"]["panels"])


def test_round_trip_of_the_example_pattern(tmp_path):
    p = example_pattern()
    out = save_pattern(p, tmp_path / "ex_specification.json")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["ex_specification.json"]  # no temp files
    q = load_pattern(out)
    assert max_geometry_difference(p, q) < 1e-12 and same_stitches(p, q)
    assert q.panels["front"].edges[2].params == (40.0, False, True)
    d = pattern_to_dict(q)
    assert d["pattern"]["stitches"][2][2] == "right_wrong"
    assert d["pattern"]["panels"]["front"]["edges"][2]["curvature"] == {"type": "circle", "params": [40.0, 0, 1]}


def test_absolute_curvature_and_units_are_converted():
    d = pattern_to_dict(example_pattern())
    d["properties"]["units_in_meter"] = 1000  # mm
    d["properties"]["curvature_coords"] = "absolute"
    panel = d["pattern"]["panels"]["front"]
    panel["vertices"] = [[10 * x, 10 * y] for x, y in panel["vertices"]]
    panel["translation"] = [10 * t for t in panel["translation"]]
    panel["edges"][0]["curvature"] = {"type": "quadratic", "params": [[200.0, -32.0]]}  # absolute, mm
    for name in ("back", "strap"):
        del d["pattern"]["panels"][name]
    d["pattern"]["stitches"] = []
    p = pattern_from_dict(d)
    ref = example_pattern().panels["front"]
    got = p.panels["front"]
    assert np.allclose(got.vertices, ref.vertices) and np.allclose(got.translation, ref.translation)
    # control point (20, -3.2) cm on the chord (0,0)->(40,0): u = 0.5, v = -0.08
    assert np.allclose(got.edges[0].params, [[0.5, -0.08]])


def test_failed_write_leaves_the_old_file(tmp_path):
    out = save_pattern(example_pattern(), tmp_path / "p_specification.json")
    before = out.read_text()
    bad = example_pattern()
    bad.panels["front"].vertices[1, 0] = np.nan
    with pytest.raises(PatternError) as e:
        save_pattern(bad, out)
    assert e.value.kind == "bad_number" and str(out) in str(e.value)
    assert out.read_text() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["p_specification.json"]

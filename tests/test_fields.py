"""Fields (paper Eq. 1-2): frames, exact SDF/UDF vs shapely, query mix, ExactField, cache, command."""
import json

import numpy as np
import pytest
import torch
from shapely.geometry import Point, Polygon

from sewnb.core.errors import ConfigError
from sewnb.implicit import fields as F


def random_polygon(rng, n):
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.3, 0.9, n)
    return np.c_[r * np.cos(ang), r * np.sin(ang)]


def shapely_sdf(poly, q):
    P = Polygon(poly)
    return np.array([(-1 if P.contains(Point(p)) else 1) * P.exterior.distance(Point(p)) for p in q])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sdf_matches_shapely_on_random_polygons(seed):
    rng = np.random.default_rng(seed)
    poly = random_polygon(rng, int(rng.integers(3, 14)))
    q = np.r_[rng.uniform(-1, 1, (1500, 2)), poly + rng.normal(0, 1e-3, poly.shape)]
    d = F.sdf(q, poly)
    ref = shapely_sdf(poly, q)
    assert np.abs(d - ref).max() < 1e-9
    assert (np.sign(d) == np.sign(ref)).mean() == 1.0


def test_closest_segments_exact_on_dense_and_open_polylines():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 700, endpoint=False)
    poly = np.r_[np.c_[np.cos(t), 0.5 * np.sin(t)][:350], [[0.0, 0.3], [0.0, -0.3]]]  # a notch
    q = rng.uniform(-1, 1, (5000, 2))
    brute = F._brute_closest(q, poly, np.roll(poly, -1, 0))[1]
    assert np.abs(F.polyline_distance(q, poly) - brute).max() < 1e-12
    brute_open = F._brute_closest(q, poly[:-1], poly[1:])[1]
    assert np.abs(F.polyline_distance(q, poly, closed=False) - brute_open).max() < 1e-12


def test_curved_panel_sdf_and_frame():
    panel = F.demo_panel()
    s = F.panel_fields(panel, n_boundary=256, n_query=2000, rng=0)
    # per-panel frame: longest bbox side -> 2 * FILL, centred
    xmin, ymin, xmax, ymax = panel.bbox()
    assert s.frame.scale == pytest.approx(max(xmax - xmin, ymax - ymin) / (2 * F.FILL))
    assert np.allclose(s.frame.to_cm(s.frame.to_norm(panel.vertices)), panel.vertices)
    assert np.allclose(F.PanelFrame.from_array(s.frame.as_array()).as_array(), s.frame.as_array())
    assert np.abs(s.polygon).max() <= F.FILL + 1e-9
    # exact against shapely on the same dense outline ...
    assert np.abs(s.sdf - shapely_sdf(s.polygon, s.query)).max() < 1e-9
    # ... and the outline is within curve-sampling error of a 10x denser one
    fine = s.frame.to_norm(panel.polygon(spacing=F.DENSITY * s.frame.scale / 10))
    assert np.abs(s.sdf - F.sdf(s.query, fine)).max() < 2e-5
    # boundary points lie on the outline
    assert F.polyline_distance(s.boundary, s.polygon).max() < 1e-12
    assert s.boundary.shape == (256, 2) and s.query.shape == (2000, 2)


def test_udf_exact_at_endpoints_and_truncation():
    panel = F.demo_panel()
    s = F.panel_fields(panel, n_query=500, rng=1)
    assert np.all(F.udf(s.endpoints, s.endpoints) == 0.0)
    ref = np.linalg.norm(s.query[:, None] - s.endpoints[None], axis=-1).min(1)
    assert np.allclose(s.udf, ref, atol=1e-12)
    t = F.udf(s.query, s.endpoints, truncate=0.1)
    assert t.max() <= 0.1 and np.allclose(t[ref < 0.1], ref[ref < 0.1])


def test_query_mix_places_points_where_asked():
    rng = np.random.default_rng(0)
    poly = random_polygon(rng, 7)
    ends = poly
    mix = F.QueryMix(uniform=0.0, near_boundary=1.0, near_endpoint=0.0, sigma_boundary=(0.01, 0.01))
    q = F.sample_queries(poly, ends, 1000, mix, rng)
    assert np.percentile(np.abs(F.sdf(q, poly)), 99) < 0.04
    mix = F.QueryMix(uniform=0.0, near_boundary=0.0, near_endpoint=1.0, sigma_endpoint=0.01)
    q = F.sample_queries(poly, ends, 1000, mix, rng)
    assert np.percentile(F.udf(q, ends), 99) < 0.04
    assert F.QueryMix(0.2, 0.5, 0.3).counts(1000) == (200, 500, 300)
    u = F.sample_queries(poly, ends, 4000, F.QueryMix(1, 0, 0), rng)
    assert np.abs(u.mean(0)).max() < 0.05 and np.abs(u).max() <= 1.0
    with pytest.raises(ConfigError):
        F.QueryMix(0, 0, 0).counts(10)


def test_boundary_points_per_edge_marks_collinear_endpoints():
    # a square whose bottom side is split into a 0.2 and a 1.8 edge: the split is invisible to
    # uniform samples; with per_edge the short edge gets its share of the points
    poly = np.array([[-1, -1], [-0.8, -1], [1, -1], [1, 1], [-1, 1]], float)
    dense = np.concatenate([np.linspace(poly[i], poly[(i + 1) % 5], 50, endpoint=False) for i in range(5)])
    on_short = lambda p: ((np.abs(p[:, 1] + 1) < 1e-9) & (p[:, 0] < -0.8)).sum()  # noqa: E731
    u = F.boundary_points(dense, 1000, 0)
    assert np.array_equal(u, F.boundary_points(dense, 1000, 0, poly, 0.0))  # f = 0: the old uniform draw
    e = F.boundary_points(dense, 1000, 0, poly, 0.5)
    assert e.shape == (1000, 2) and np.abs(F.sdf(e, dense)).max() < 1e-9
    assert on_short(u) < 40  # ~ 0.2 / 8 of the points
    assert 100 + 5 <= on_short(e) <= 100 + 45  # its 1/5 of the per-edge half, plus uniform ones


def test_exact_field_is_differentiable_unit_gradient():
    panel = F.demo_panel()
    field = F.ExactField([panel, panel.copy()])
    rng = np.random.default_rng(0)
    x = torch.tensor(rng.uniform(-1, 1, (2, 800, 2)), requires_grad=True)
    out = field(x)
    ref = F.sdf(x[0].detach().numpy(), field.polygons[0])
    assert np.abs(out[0, :, 0].detach().numpy() - ref).max() < 1e-9
    assert np.allclose(out[..., 1].detach().numpy()[0], F.udf(x[0].detach().numpy(), field.endpoints[0]))
    g, = torch.autograd.grad(out[..., 0].sum(), x)
    assert torch.allclose(g.norm(dim=-1), torch.ones(2, 800, dtype=g.dtype), atol=1e-6)
    with pytest.raises(ConfigError):
        field(x[:1])


def test_global_scale_makes_small_panels_small():
    from sewnb.pattern import Edge, Panel

    cuff = Panel("cuff", np.array([[0, 0], [12.0, 0], [12.0, 6.0], [0, 6.0]]), [Edge(i, (i + 1) % 4) for i in range(4)])
    per_panel = F.normalize_panel(cuff)
    global_ = F.normalize_panel(cuff, scale=70.0)
    assert np.ptp(per_panel.to_norm(cuff.vertices)[:, 0]) == pytest.approx(1.8)
    assert np.ptp(global_.to_norm(cuff.vertices)[:, 0]) == pytest.approx(12 / 70)


def test_build_cache_roundtrip_and_reuse(tmp_path):
    from sewnb.pattern import Pattern, save_pattern

    pat = Pattern("demo", {"a": F.demo_panel("a"), "b": F.demo_panel("b")}, [])
    save_pattern(pat, tmp_path / "data" / "demo" / "demo_specification.json")
    out = tmp_path / "fields.npz"
    c = F.build_cache(tmp_path / "data", out, n_boundary=64, n_query=256, progress=False)
    assert c["query"].shape == (2, 256, 2) and c["boundary"].shape == (2, 64, 2)
    assert list(c["panel"]) == ["a", "b"] and list(c["n_endpoints"]) == [5, 5]
    loaded = F.load_cache(out)
    assert np.array_equal(loaded["sdf"], c["sdf"])
    assert json.loads(str(loaded["config"]))["n_query"] == 256
    mtime = out.stat().st_mtime_ns
    F.build_cache(tmp_path / "data", out, n_boundary=64, n_query=256, progress=False)
    assert out.stat().st_mtime_ns == mtime          # same settings: reused, not rewritten
    F.build_cache(tmp_path / "data", out, n_boundary=64, n_query=128, progress=False)
    assert F.load_cache(out)["query"].shape[1] == 128


def test_an_interrupted_build_cache_resumes_from_its_partial_files(tmp_path, monkeypatch):
    """Stopped part-way, a build keeps the chunks it finished; run again (even with another chunk
    size) it goes on from them to the uninterrupted build's arrays and removes them. Partial files
    of other settings are not used."""
    from sewnb.pattern import Pattern, save_pattern

    for g in range(7):
        pat = Pattern(f"g{g}", {"a": F.demo_panel("a"), "b": F.demo_panel("b")}, [])
        save_pattern(pat, tmp_path / "data" / pat.name / f"{pat.name}_specification.json")
    kw = dict(n_boundary=32, n_query=64, progress=False)
    whole = F.build_cache(tmp_path / "data", tmp_path / "whole.npz", chunk=2, **kw)
    out = tmp_path / "cut.npz"
    fields, calls = F.panel_fields, []

    def stop_at_the_ninth(*a, **k):
        calls.append(1)
        if len(calls) == 9:
            raise KeyboardInterrupt
        return fields(*a, **k)

    monkeypatch.setattr(F, "panel_fields", stop_at_the_ninth)
    with pytest.raises(KeyboardInterrupt):
        F.build_cache(tmp_path / "data", out, chunk=2, **kw)
    monkeypatch.setattr(F, "panel_fields", fields)
    assert sorted(f.name for f in F.parts_dir(out).iterdir()) == ["part_0000000.npz", "part_0000002.npz"]
    other = F.build_cache(tmp_path / "data", tmp_path / "other.npz", chunk=2, seed=1, **kw)
    (tmp_path / "other.npz").unlink()
    F.parts_dir(out).rename(F.parts_dir(tmp_path / "other.npz"))  # seed 0's chunks under a seed-1 build
    again = F.build_cache(tmp_path / "data", tmp_path / "other.npz", chunk=3, seed=1, **kw)
    assert all(np.array_equal(other[k], again[k]) for k in other)
    with pytest.raises(KeyboardInterrupt):  # cut again, then resumed with chunks of 3
        monkeypatch.setattr(F, "panel_fields", stop_at_the_ninth)
        calls.clear()
        F.build_cache(tmp_path / "data", out, chunk=2, **kw)
    monkeypatch.setattr(F, "panel_fields", fields)
    resumed = F.build_cache(tmp_path / "data", out, chunk=3, **kw)
    assert sorted(resumed) == sorted(whole) and all(np.array_equal(whole[k], resumed[k]) for k in whole)
    assert not F.parts_dir(out).exists() and not list(tmp_path.glob("*.tmp"))


def test_fields_command(tmp_path, capsys):
    from sewnb.cli import main
    from sewnb.pattern import Pattern, save_pattern

    save_pattern(Pattern("demo", {"a": F.demo_panel("a")}, []), tmp_path / "d" / "demo_specification.json")
    rc = main(["fields", "--data", str(tmp_path / "d"), "--out", str(tmp_path / "f.npz"), "--n-query", "128",
               "--n-boundary", "32", "--json", str(tmp_path / "f.json")])
    assert rc == 0
    flat = json.loads((tmp_path / "f.json").read_text())
    assert flat["0/panels"] == 1 and 0.0 < flat["0/inside_fraction"] < 1.0
    assert main(["fields", "--data", str(tmp_path / "missing")]) == 2


def test_fields_widget_reacts_to_controls():
    import matplotlib

    matplotlib.use("Agg")
    from sewnb.pattern import Edge, Panel
    from sewnb.widgets.fields import fields_widget

    cuff = Panel("cuff", np.array([[0, 0], [12.0, 0], [12.0, 6.0], [0, 6.0]]), [Edge(i, (i + 1) % 4) for i in range(4)])
    panels = {"demo": F.demo_panel(), "small": cuff}
    widget, ctl = fields_widget(panels, n_query=400)
    before = ctl.images["dc"].get_array().copy()
    assert ctl.counts == (100, 200, 100)
    ctl.sliders["uniform"].value = 1.0
    assert ctl.counts[0] > 200 and ctl.redraws == 2
    assert np.abs(ctl.samples).max() <= 1.0
    ctl.panel_picker.value = "small"
    assert ctl.panel is panels["small"] and len(ctl.current["endpoints"]) == 4
    after = np.asarray(ctl.images["dc"].get_array())
    assert np.abs(after - before).max() > 0.1
    assert np.isclose(np.ptp(ctl.current["polygon"][:, 0]), 1.8)     # the cuff fills the square too

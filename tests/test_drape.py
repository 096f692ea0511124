"""Panel meshes, the drape solver, its implicit gradient, and the DSR failure checks."""
import dataclasses
import json

import numpy as np
import pytest
import torch

from sewnb.core.errors import ConfigError
from sewnb.pattern import Edge, Panel, Pattern, Stitch
from sewnb.sim import body as B
from sewnb.sim import cloth, config, dsr, elastic, energy
from sewnb.sim import drape as D
from sewnb.sim import panel_mesh as pm
from sewnb.sim import placement as P
from sewnb.sim.sdf_grid import SDFGrid

FAR = SDFGrid(np.full((3, 3, 3), 100.0), np.array([-500.0, -500.0, -500.0]), 500.0)  # no body


pytestmark = pytest.mark.usefixtures("module_cache")


def rect(name, w, h, T=(0, 0, 0), R=(0, 0, 0), top_label=None, cw=False):
    v = np.array([[0, 0], [w, 0], [w, h], [0, h]], float)
    if cw:
        v = v[[0, 3, 2, 1]]
    edges = [Edge(i, (i + 1) % 4) for i in range(4)]
    if top_label:
        edges[2 if not cw else 1].label = top_label
    return Panel(name, v, edges, translation=np.array(T, float), rotation=np.array(R, float))


def test_triangulation_quality_and_chains():
    p = rect("a", 30, 20)
    m = pm.triangulate_panel(p, [15, 10, 15, 10], 2.0)
    assert [len(c) for c in m.chains] == [16, 11, 16, 11]
    assert all(m.chains[i][-1] == m.chains[(i + 1) % 4][0] for i in range(4))
    assert np.allclose(m.vertices[m.chains[1]][:, 0], 30)
    q = pm.triangle_quality(m.vertices, m.faces)
    assert q.mean() > 0.9 and q.min() > 0.4
    area = np.abs(pm._signed_areas(m.vertices, m.faces)).sum()
    assert area == pytest.approx(600.0, rel=1e-9)
    assert (pm._signed_areas(m.vertices, m.faces) > 0).all()  # CCW loop -> CCW faces


def test_narrow_dart_keeps_every_boundary_segment():
    v = np.array([[0, 0], [30, 0], [30, 30], [16, 30], [15, 8], [14, 30], [0, 30]], float)
    p = Panel("dart", v, [Edge(i, (i + 1) % 7) for i in range(7)])
    segs = [max(1, int(np.ceil(L / 2.0))) for L in p.edge_lengths()]
    m = pm.triangulate_panel(p, segs, 2.0)
    e = set(map(tuple, np.sort(np.concatenate([m.faces[:, [0, 1]], m.faces[:, [1, 2]], m.faces[:, [2, 0]]]), 1)))
    nb = sum(segs)
    assert all(tuple(sorted((i, (i + 1) % nb))) in e for i in range(nb))
    assert np.abs(pm._signed_areas(m.vertices, m.faces)).sum() == pytest.approx(p.area(), rel=1e-3)


def test_stitched_edges_get_matching_counts_even_for_gathers():
    a, b = rect("a", 10, 20), rect("b", 25, 20, T=(30, 0, 0))
    pat = Pattern("g", {"a": a, "b": b}, [Stitch(("a", 0), ("b", 0))])
    counts = pm.seam_segment_counts(pat, 2.0)
    assert counts[("a", 0)] == counts[("b", 0)] == 13
    gm = pm.garment_mesh(pat, 2.0)
    assert len(gm.seams) == 14 and np.allclose(gm.seam_t, 0)
    # default pairing: end of side 0 meets the start of side 1
    i, j = gm.seams[0, 0], gm.seams[0, 1]
    assert np.allclose(gm.rest2d[i], [10, 0]) and np.allclose(gm.rest2d[j], [0, 0])


def test_unequal_chains_pair_by_arc_length():
    ca, cb = np.arange(5), np.arange(10, 13)
    fa, fb = np.linspace(0, 1, 5), np.linspace(0, 1, 3)
    rows = pm._pair_chains(ca, fa, cb, fb)
    assert len(rows) == 8
    i, j, k, t = rows[1]  # vertex a1 at 1/4 lies halfway between b0 and b1
    assert (i, j, k) == (1, 10, 11) and t == pytest.approx(0.5)


def hanging_square(h=2.0, size=40, angle=-90.0):
    pan = rect("sq", size, size, T=(-size / 2, 120, 20), R=(angle, 0, 0), top_label="lower_interface")
    return pm.garment_mesh(Pattern("sq", {"sq": pan}, []), h)


def edge_strain(gm, x):
    """(E,) each mesh edge's length at ``x`` over its rest length."""
    e = gm.edges()
    return (np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1)
            / np.linalg.norm(gm.rest2d[e[:, 0]] - gm.rest2d[e[:, 1]], axis=1))


def test_hanging_square_settles_and_keeps_its_size():
    gm = hanging_square()
    r = cloth.ClothSolver(gm, FAR, config.DrapeConfig(max_frames=400)).run()
    assert r.static and not r.diverged
    strain = edge_strain(gm, r.x)
    assert 0.97 < strain.min() and strain.max() < 1.05
    assert np.abs(r.x[gm.attach, 1] - 120).max() < 0.5       # the attachment held
    assert r.x[:, 1].min() == pytest.approx(80, abs=1.5)     # and the cloth hangs straight down


def test_no_closing_phase_for_a_garment_without_seams():
    """``min_close_frames = 0`` on a seamless panel: gravity from the first frame (this divided by
    zero once)."""
    r = cloth.ClothSolver(hanging_square(), FAR, config.DrapeConfig(max_frames=20, min_close_frames=0)).run()
    assert r.frames == 20 and np.isfinite(r.x).all()


def test_tube_seams_close():
    a = rect("front", 20, 30, T=(-10, 100, 10))
    b = rect("back", 20, 30, T=(10, 100, -10), R=(0, 180, 0))
    pat = Pattern("tube", {"front": a, "back": b},
                  [Stitch(("front", 1), ("back", 3)), Stitch(("front", 3), ("back", 1))])
    gm = pm.garment_mesh(pat, 2.0)
    r = cloth.ClothSolver(gm, FAR, config.DrapeConfig(gravity=0.0, max_frames=200)).run()
    assert r.seam_gap_max < 0.1
    v, f, _ = gm.welded(r.x)
    assert len(v) == gm.n_vertices - len(gm.seams)


def waist_skirt():
    """A two-panel 3 cm skirt held at the waist of mean_all, and the body's 2 cm SDF grid."""
    grid = B.Body().grid(2.0)
    L = float(B.key_levels(B.MEAN_ALL)["waist"])
    front = rect("front", 50, 30, T=(-25, L - 20, 25), top_label="lower_interface")
    back = rect("back", 50, 30, T=(25, L - 20, -20), R=(0, 180, 0), top_label="lower_interface")
    pat = Pattern("skirt", {"front": front, "back": back},
                  [Stitch(("front", 1), ("back", 3)), Stitch(("front", 3), ("back", 1))])
    return pm.garment_mesh(pat, 3.0), grid


def test_drape_on_body_reports_no_penetration():
    gm, grid = waist_skirt()
    r = cloth.ClothSolver(gm, grid, config.DrapeConfig(resolution=3.0, max_frames=300)).run()
    row = dsr.check(gm, r, grid)
    assert row["body_edges"] <= dsr.Thresholds(3.0).body_edges
    assert "seams_open" not in row["failures"] and "diverged" not in row["failures"]
    assert (grid.query(r.x, False) > -0.1).mean() > 0.99


def test_measurement_widget_drape_starts_from_the_prewrap():
    """The notebook's re-drape (drape_demo.drape_on_body) places the garment as the DSR does:
    pre-wrapped round the body, not at the pattern's flat 3D placement."""
    from sewnb.widgets import drape as dd

    pattern = dd.demo_skirt()
    body, gm, res, row = dd.drape_on_body(pattern, {"waist": 90.0}, resolution=6.0, grid_spacing=2.0)
    flat = pm.garment_mesh(pattern, 6.0)
    assert gm.x0.shape == flat.x0.shape and np.abs(gm.x0 - flat.x0).max() > 1.0
    assert row["failures"] == [] and np.isfinite(res.x).all()


def test_measurement_widget_shows_its_images_in_its_own_output():
    """Moving a slider re-drapes and redisplays the figure in the widget's Output (the figure is
    not left to the inline backend, which never redraws an image it has shown)."""
    import ipywidgets as W

    from sewnb.widgets import drape as dd

    widget, ctrl = dd.measurement_widget(names=("waist", "hips"), resolution=8.0, size=32)
    assert isinstance(widget.children[-1], W.Output) and ctrl.output is widget.children[-1]
    shown = ctrl.n_updates
    widget.children[1].value = 110.0
    assert ctrl.n_updates == shown + 1 and ctrl.measurements["hips"] == 110.0


def test_stitched_pairs_that_close_after_the_closing_phase_are_welded():
    """A one-frame closing phase leaves the skirt's side seams open when welding first runs;
    the seam springs close them later, and ``reweld_every`` welds them then (GarmentCodeData
    welds every stitch). Without it (and without ``weld_all``) they stay springs with a residual gap."""
    gm, grid = waist_skirt()
    gaps = {}
    for every in (0, 30):
        cfg = config.DrapeConfig(resolution=3.0, max_frames=300, min_close_frames=1, close_speed=100.0,
                                 reweld_every=every, weld_all=False)
        r = cloth.ClothSolver(gm, grid, cfg).run()
        assert r.static
        gaps[every] = np.linalg.norm(cloth.ClothSolver(gm, grid, cfg).A @ r.x, axis=1)
    assert (gaps[0] > 1e-6).all() and np.abs(gaps[30]).max() == 0.0


def test_weld_all_welds_the_pairs_still_apart_when_closing_ends():
    """``weld_all``: the pairs a one-frame closing phase leaves apart (beyond ``weld_distance``)
    are welded when it ends, as GarmentCodeData welds every stitch, so no seam is left open
    even with no later reweld; the skirt still settles on the body."""
    gm, grid = waist_skirt()
    kw = dict(resolution=3.0, max_frames=300, min_close_frames=1, close_speed=100.0, reweld_every=0)
    r = cloth.ClothSolver(gm, grid, config.DrapeConfig(weld_all=True, **kw)).run()
    assert r.seam_gap_closed > 2 * config.DrapeConfig().weld_distance  # apart when closing ended
    assert r.static and r.seam_gap_max == 0.0
    row = dsr.check(gm, r, grid)
    assert row["failures"] == [], row


def test_nan_is_reported_as_diverged_never_success():
    gm = hanging_square(h=4.0)
    x0 = gm.x0.copy()
    x0[3] = np.nan
    r = cloth.ClothSolver(gm, FAR, config.DrapeConfig(max_frames=20)).run(x0=x0)
    assert r.diverged and not r.static
    row = dsr.check(gm, r, FAR)
    assert row["failures"] == ["diverged"]
    assert dsr.summarize([row])["dsr"] == 0.0


def test_penetrating_and_self_intersecting_garments_fail():
    b = B.Body()
    grid = b.grid(2.0)
    through = rect("through", 60, 20, T=(-30, 100, 0))  # a sheet cutting through the torso
    gm = pm.garment_mesh(Pattern("p", {"through": through}, []), 2.0)
    res = cloth.DrapeResult(gm.x0, 10, True, False, 0.0, 0.0, 0.0, [], np.zeros(gm.n_vertices, bool))
    row = dsr.check(gm, res, grid)
    assert row["body_edges"] > dsr.Thresholds(2.0).body_edges and "body_penetration" in row["failures"]
    s1 = rect("s1", 20, 20, T=(-10, 0, 0))
    s2 = rect("s2", 20, 20, T=(0, 0, 10), R=(0, 90, 0))  # perpendicular, crossing s1
    gm2 = pm.garment_mesh(Pattern("x", {"s1": s1, "s2": s2}, []), 2.0)
    assert dsr.self_intersections(gm2.x0, gm2.faces) > 10
    assert dsr.self_intersections(*pm.garment_mesh(Pattern("y", {"s1": s1}, []), 2.0).x0[None], gm2.faces[:0]) == 0
    # the start (gm.x0, after any pre-wrap) is counted too: crossed there, apart at the end
    apart = gm2.x0.copy()
    apart[gm2.panel_of_vertex == 1, 0] += 40.0
    res2 = cloth.DrapeResult(apart, 10, True, False, 0.0, 0.0, 0.0, [], np.zeros(gm2.n_vertices, bool))
    row2 = dsr.check(gm2, res2, FAR)
    assert row2["self_edges"] == 0 and row2["self_edges_start"] == dsr.self_intersections(gm2.x0, gm2.faces) > 10
    assert "self_intersection" not in row2["failures"]


def test_crossing_counts_scale_with_one_over_the_resolution():
    """The same sheet through the same cylinder at 1, 2 and 3 cm: the crossing edges lie along the
    two cut lines, so their count times h stays put (it would fall as 1/h if the count were an area)
    - why the DSR thresholds scale as 35 / h. Edges wholly inside are not counted."""
    lo, h = np.array([-20.0, 80.0, -20.0]), 0.5
    ax = [lo[i] + h * np.arange(81) for i in range(3)]
    P = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    cylinder = SDFGrid(np.hypot(P[..., 0], P[..., 2]) - 6.0, lo, h)
    sheet = rect("sheet", 30, 30, T=(-15, 85, 1.0))
    counts = {}
    for res in (1.0, 2.0, 3.0):
        gm = pm.garment_mesh(Pattern("s", {"sheet": sheet}, []), res)
        counts[res] = dsr.body_crossings(gm.x0, gm.faces, cylinder, 0.1)
        inside = (cylinder.query(gm.x0, False) < -0.1).sum()
        assert inside > counts[res] / 4  # vertices inside exist, their interior edges are not counted
    per_cm = np.array([c * r for r, c in counts.items()])
    assert per_cm.max() / per_cm.min() < 1.15, counts
    assert dsr.Thresholds(2.0).body_edges == 17.5 and dsr.Thresholds(1.0).self_edges == 300


def test_more_points_per_edge_see_a_stretched_edge_clip_a_thin_rod():
    """A 10 cm edge whose quarter points miss a 0.6 cm rod (it lies between t = 0.5 and 0.75) is
    not counted at 5 points, and is at 41 (crossing_edges(points=...), recount_crossings.py)."""
    lo, h = np.array([-10.0, -10.0, -10.0]), 0.1
    ax = [lo[i] + h * np.arange(201) for i in range(3)]
    P = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    rod = SDFGrid(np.hypot(P[..., 0] - 1.25, P[..., 1]) - 0.6, lo, h)  # axis along z, at x = 1.25
    v = np.array([[-5.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 5.0, 0.0]])
    f = np.array([[0, 1, 2]])
    assert len(dsr.crossing_edges(v, f, rod, 0.1)) == 0
    assert [sorted(e) for e in dsr.crossing_edges(v, f, rod, 0.1, points=41)] == [[0, 1]]


def test_body_regions_name_where_the_cloth_crosses_the_body():
    """Points by the mean_all arm joints: under the shoulder joint is the armpit, over it the
    shoulder, along the arm (either side) the arm, below the crotch the legs, else the torso;
    the summary files a penetration failure under the region holding most of its crossings."""
    from sewnb.sim.placement import BodySections, arm_chain

    body = B.load_body()
    arm = arm_chain(body)
    sh, el, wr = arm[:3]
    crotch = BodySections(body.grid(2.0)).crotch
    pts = np.array([sh + [4.0, -7.0, 0.0], sh + [0.0, 6.0, 0.0], 0.5 * (el + wr), (0.5 * (el + wr)) * [-1, 1, 1],
                    [8.0, crotch - 10.0, 0.0], [0.0, 110.0, 12.0]])
    assert list(dsr.body_regions(pts, arm, crotch)) == ["armpit", "shoulder", "arm", "arm", "legs", "torso"]
    rows = [{"failures": ["body_penetration"], "body_edges_armpit": 20, "body_edges_arm": 3},
            {"failures": ["body_penetration", "seams_open"], "body_edges_legs": 30},
            {"failures": [], "body_edges_armpit": 12},  # crossings under the threshold: not a failure
            {"failures": ["seams_open"]}]
    s = dsr.summarize(rows)
    assert (s["penetration_armpit"], s["penetration_legs"], s["penetration_arm"],
            s["fail_body_penetration"]) == (1, 1, 0, 2)


def test_a_garment_that_fell_off_the_body_fails_as_slid_off():
    """No floor: a top that slides off falls, and may end static, closed and uncrossed."""
    b = B.Body()
    grid = b.grid(2.0)
    top = rect("top", 40, 20, T=(-20, 120, 30))
    gm = pm.garment_mesh(Pattern("p", {"top": top}, []), 2.0)
    for fall, failed in ((60.0, True), (5.0, False)):
        x = gm.x0 - np.array([0.0, fall, 0.0])
        res = cloth.DrapeResult(x, 300, True, False, 0.0, 0.0, 0.0, [], np.zeros(gm.n_vertices, bool))
        row = dsr.check(gm, res, grid)
        assert row["drop_cm"] == pytest.approx(fall)
        assert ("slid_off" in row["failures"]) is failed
        assert dsr.summarize([row])["fail_slid_off"] == int(failed)


def test_drape_config_passes_its_wrap_settings_to_the_prewrap(monkeypatch):
    seen = {}

    def fake_prewrap(gm, body, grid, wcfg):
        seen["wrap"] = wcfg
        return gm

    class FakeSolver:
        def __init__(self, gm, grid, cfg):
            pass

        def run(self, progress=False):
            return "ran"

    monkeypatch.setattr(D, "prewrap", fake_prewrap)
    monkeypatch.setattr(D, "ClothSolver", FakeSolver)
    gm = hanging_square()
    assert D.place_and_drape(gm, None, FAR, config.DrapeConfig(max_lift=3.0, armhole_bend=5.0)) == (gm, "ran")
    assert seen["wrap"].max_lift == 3.0 and seen["wrap"].armhole_bend == 5.0
    assert config.DrapeConfig().max_lift == P.WrapConfig().max_lift


def test_strain_target_clamps_the_principal_stretches():
    """``compression = 1`` is the polar rotation; below 1 the target keeps F's singular vectors
    with its stretches clamped to [compression, 1] (SVD as the reference)."""
    F = np.random.default_rng(3).normal(size=(64, 3, 2))
    assert np.allclose(elastic.strain_target(F, 1.0), elastic.polar_rotation(F))
    T = elastic.strain_target(F, 0.7)
    for f, t in zip(F, T):
        U, S, Vt = np.linalg.svd(f, full_matrices=False)
        assert np.allclose(t, U @ np.diag(np.clip(S, 0.7, 1.0)) @ Vt, atol=1e-9)


def test_compression_tolerant_energy_is_the_distance_to_the_strain_target():
    """The torch stretch energy is ``k_s sum_t A_t ||F_t - strain_target(F_t)||^2``, the energy the
    projective-dynamics local step projects onto: zero for a panel shrunk within the free range,
    the as-rigid-as-possible energy for a stretched one."""
    gm = hanging_square(h=3.0, size=9)
    rest = torch.tensor(gm.rest2d, dtype=torch.float64)
    flat = np.c_[gm.rest2d, np.zeros(len(gm.rest2d))]
    for comp in (1.0, 0.7):
        cfg = config.DrapeConfig(resolution=3.0, compression=comp, gravity=0.0, bend=0.0, seam=0.0)
        model = energy.EnergyModel(gm, FAR, cfg)
        for scale in ((0.8, 1.0), (1.0, 1.3), (0.5, 1.2)):
            x = flat * np.array([scale[0], scale[1], 1.0])
            B, area, _ = elastic.rest_terms(rest, model.faces)
            Fd = torch.einsum("tvk,tvi->tki", torch.tensor(x)[model.faces], B).numpy()
            want = cfg.stretch * float((area.numpy() * ((Fd - elastic.strain_target(Fd, comp)) ** 2).sum((1, 2))).sum())
            got = float(model(torch.tensor(x), rest))
            assert got == pytest.approx(want, rel=1e-6, abs=1e-6)
            if comp < 1.0 and scale == (0.8, 1.0):
                assert got == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("compression", [1.0, 0.7])
def test_implicit_gradient_matches_finite_differences(compression):
    torch.set_default_dtype(torch.float32)
    gm = hanging_square(h=6.0, size=12, angle=-60.0)
    cfg = config.DrapeConfig(resolution=6.0, max_frames=150, compression=compression)
    r = cloth.ClothSolver(gm, FAR, cfg).run()
    model = energy.EnergyModel(gm, FAR, cfg, anchors=gm.attach, anchor_pos=r.x)
    X = torch.tensor(gm.rest2d, dtype=torch.float64, requires_grad=True)
    xs = energy.equilibrium(model, X, r.x, max_iter=60, tol=1e-6)
    w = torch.tensor(np.random.default_rng(0).standard_normal(xs.shape))
    (xs * w).sum().backward()
    g = X.grad.numpy()
    assert np.isfinite(g).all() and np.abs(g).max() > 1e-3
    eps = 1e-4
    free = np.where(~gm.attach)[0]
    for vi, ci in [(free[len(free) // 2], 1), (free[-1], 0)]:
        vals = []
        for s in (1, -1):
            Xp = X.detach().clone()
            Xp[vi, ci] += s * eps
            xp = energy.minimize(model, xs, Xp, max_iter=60, tol=1e-6)
            vals.append(float((xp * w).sum()))
        fd = (vals[0] - vals[1]) / (2 * eps)
        assert fd == pytest.approx(g[vi, ci], rel=2e-3, abs=2e-3 * np.abs(g).max())


def test_drape_file_on_a_real_garment(tmp_path):
    from sewnb.core.config import shared_data_dir

    d = shared_data_dir()
    if d is None:
        pytest.skip("shared/data is absent: no real GarmentCode patterns to drape")
    spec = d / "gcd_samples" / "rand_1MDU61713G" / "rand_1MDU61713G_specification.json"
    row = dsr.drape_file(spec, cfg=config.DrapeConfig(resolution=5.0, max_frames=150), out_dir=tmp_path,
                         grid_spacing=2.0)
    assert "build" not in row["failures"] and "diverged" not in row["failures"]
    assert (tmp_path / "rand_1MDU61713G" / "rand_1MDU61713G_sim.ply").exists()
    assert row["vertices"] > 100


def _drape_a_skirt_folder(tmp_path):
    """``drape`` on a folder holding one two-panel skirt: (tmp_path, report path, report)."""
    from sewnb.cli import main
    from sewnb.pattern import save_pattern

    L = float(B.key_levels(B.MEAN_ALL)["waist"])
    front = rect("front", 50, 25, T=(-25, L - 15, 25), top_label="lower_interface")
    back = rect("back", 50, 25, T=(25, L - 15, -20), R=(0, 180, 0), top_label="lower_interface")
    pat = Pattern("skirt", {"front": front, "back": back},
                  [Stitch(("front", 1), ("back", 3)), Stitch(("front", 3), ("back", 1))])
    (tmp_path / "data" / "skirt").mkdir(parents=True)
    save_pattern(pat, tmp_path / "data" / "skirt" / "skirt_specification.json")
    out = tmp_path / "report.json"
    rc = main(["drape", "--data", str(tmp_path / "data"), "--resolution", "4", "--max-frames", "200",
               "--out", str(tmp_path / "out"), "--json", str(out), "--quiet"])
    assert rc == 0
    rep = json.loads(out.read_text())
    assert rep["samples/value"] == 1 and 0.0 <= rep["dsr/value"] <= 1.0
    assert (tmp_path / "out" / "skirt" / "skirt_sim.ply").exists()
    assert (tmp_path / "out" / "skirt" / "skirt_drape.json").exists()
    return tmp_path, out, rep


def test_drape_command_reports_dsr(tmp_path):
    _drape_a_skirt_folder(tmp_path)


def test_drape_command_resumes_from_the_rows_it_left(tmp_path, monkeypatch):
    """A second run with the same configuration reuses the saved rows (nothing is draped again)
    and reports the same numbers; a different configuration, or --no-resume, drapes again."""
    from sewnb.cli import main

    tmp_path, out, rep = _drape_a_skirt_folder(tmp_path)
    calls = []
    real = dsr.drape_file
    monkeypatch.setattr(dsr, "drape_file", lambda *a, **k: calls.append(a) or real(*a, **k))
    args = ["drape", "--data", str(tmp_path / "data"), "--resolution", "4", "--max-frames", "200",
            "--out", str(tmp_path / "out"), "--json", str(out), "--quiet"]
    assert main(args) == 0 and not calls
    assert json.loads(out.read_text()) == rep
    assert main(args + ["--no-resume"]) == 0 and len(calls) == 1
    assert main([*args[:6], "150", *args[7:]]) == 0 and len(calls) == 2  # --max-frames 150: another run


def test_drape_rows_folder_resumes_without_meshes_and_reads_as_the_report(tmp_path, monkeypatch, bench_dsr):
    """``--rows`` keeps the rows apart from the meshes: a run with only ``--rows`` writes no mesh, a
    later one resumes from that folder, and ``bench_dsr`` reads the folder as the ``--json`` report."""
    from sewnb.cli import main

    tmp_path, out, rep = _drape_a_skirt_folder(tmp_path)
    calls = []
    real = dsr.drape_file
    monkeypatch.setattr(dsr, "drape_file", lambda *a, **k: calls.append(a) or real(*a, **k))
    args = ["drape", "--data", str(tmp_path / "data"), "--resolution", "4", "--max-frames", "200",
            "--json", str(out), "--quiet"]
    assert main(args + ["--rows", str(tmp_path / "out")]) == 0 and not calls  # the rows --out left
    assert json.loads(out.read_text()) == rep
    assert main(args + ["--rows", str(tmp_path / "rows")]) == 0 and len(calls) == 1
    assert calls[0][3] is None  # drape_file got no mesh folder
    assert sorted(p.name for p in (tmp_path / "rows").rglob("*") if p.is_file()) == ["skirt_drape.json"]
    samples = {k: v for k, v in rep.items() if k.startswith("sample/")}
    assert bench_dsr.read_reports([tmp_path / "out"]) == samples  # the rows of the run that wrote rep
    assert main(args + ["--rows", str(tmp_path / "rows")]) == 0 and len(calls) == 1
    (tmp_path / "rows" / "skirt" / "skirt_drape.json").write_text("{")  # cut short
    with pytest.raises(ConfigError, match="skirt_drape.json"):
        bench_dsr.read_reports([tmp_path / "rows"])


def test_self_repulsion_separates_layers_and_spares_mesh_neighbours():
    lo = rect("lo", 20, 20, T=(-10, 100.0, 10), R=(-90, 0, 0))
    hi = rect("hi", 20, 20, T=(-10, 100.6, 10), R=(-90, 0, 0))  # a layer 0.6 cm above
    gm = pm.garment_mesh(Pattern("two", {"lo": lo, "hi": hi}, []), 2.0)
    sol = cloth.ClothSolver(gm, FAR, config.DrapeConfig(self_distance=1.5))
    x = gm.x0.copy()
    for _ in range(10):
        x = sol.self_repel(x)
    top = gm.panel_of_vertex == gm.panel_names.index("hi")
    assert x[top, 1].min() - x[~top, 1].max() > 1.3  # layers pushed (nearly) to 1.5 cm apart
    assert np.abs(x[:, [0, 2]] - gm.x0[:, [0, 2]]).max() < 1e-6  # only along the normal
    one = pm.garment_mesh(Pattern("one", {"lo": lo}, []), 2.0)
    y = one.x0.copy()
    assert np.array_equal(cloth.ClothSolver(one, FAR, config.DrapeConfig(self_distance=1.5)).self_repel(y), y)
    r = cloth.ClothSolver(gm, FAR, config.DrapeConfig(gravity=0.0, max_frames=30)).run()
    assert r.x[top, 1].min() - r.x[~top, 1].max() > 1.0  # the solver keeps them apart too


def test_sided_self_repulsion_puts_a_crossed_layer_back_on_its_side():
    """A layer that passed 0.4 cm through another during a step (0.6 cm above it at the step's
    start) goes back above it with ``self_sided``; side-blind repulsion pushes it further through."""
    lo = rect("lo", 20, 20, T=(-10, 100.0, 10), R=(-90, 0, 0))
    hi = rect("hi", 20, 20, T=(-10, 100.6, 10), R=(-90, 0, 0))
    gm = pm.garment_mesh(Pattern("two", {"lo": lo, "hi": hi}, []), 2.0)
    top = gm.panel_of_vertex == gm.panel_names.index("hi")
    crossed = gm.x0.copy()
    crossed[top, 1] -= 1.0  # 0.4 cm below the lower layer now
    for sided, above in ((True, True), (False, False)):
        sol = cloth.ClothSolver(gm, FAR, config.DrapeConfig(self_distance=1.5, self_sided=sided))
        x = crossed.copy()
        for _ in range(10):
            x = sol.self_repel(x, gm.x0)
        gap = x[top, 1].min() - x[~top, 1].max() if above else x[~top, 1].min() - x[top, 1].max()
        assert gap > 1.3, (sided, gap)


def baked_grid(fn, lo=(-30.0, 80.0, -30.0), hi=(30.0, 150.0, 30.0), h=1.0):
    """An SDFGrid of ``fn(points) -> distances`` on the box [lo, hi]."""
    lo, hi = np.array(lo), np.array(hi)
    n = np.round((hi - lo) / h).astype(int) + 1
    axes = [lo[i] + h * np.arange(n[i]) for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return SDFGrid(fn(pts).reshape(tuple(n)), lo, h)


def test_resting_vertices_slide_instead_of_sticking():
    """A vertex resting at the contact offset and pulled into the body slides along it when
    ``ccd_margin`` > 0; the crossing rewind (meant for vertices arriving from afar, so they
    cannot tunnel through a limb) must not send it back to where it started, pinning it."""
    gm = hanging_square()
    grid = baked_grid(lambda p: p[:, 1] - 100.0)  # the half-space y < 100
    eps = config.DrapeConfig().thickness
    start = np.array([[0.0, 100.0 + eps, 0.0]])
    moved = np.array([[1.0, 99.9, 0.0]])  # 1 cm along the surface, ending 0.1 cm inside the body
    for margin, x_end in ((0.0, 0.0), (0.25, 1.0)):
        sol = cloth.ClothSolver(gm, grid, config.DrapeConfig(ccd_margin=margin))
        x, _ = sol._collide(moved.copy(), start, grid.query(start, with_grad=False), 0.0, rows=[0])
        assert x[0, 1] == pytest.approx(100.0 + eps, abs=1e-6) and x[0, 0] == pytest.approx(x_end, abs=1e-6)
    far = np.array([[0.0, 101.9, 0.0]])  # from 0.4 cm outside the offset (> ccd_margin): stopped where it crossed
    sol = cloth.ClothSolver(gm, grid, config.DrapeConfig(ccd_margin=0.25))
    x, _ = sol._collide(np.array([[1.0, 98.0, 0.0]]), far, grid.query(far, with_grad=False), 0.0, rows=[0])
    assert x[0, 1] == pytest.approx(100.0 + eps, abs=1e-6) and 0.0 < x[0, 0] < 0.5


def test_seams_blocked_by_a_shallow_ridge_pass_through_it():
    """``seam_pass_depth``: seam rows whose gap midpoint is inside a body ridge shallower than it
    pass through while closing; deeper bodies (a torso between front and back) still block."""
    a = rect("front", 20, 30, T=(-10, 100, 10))
    b = rect("back", 20, 30, T=(10, 100, -10), R=(0, 180, 0))
    pat = Pattern("tube", {"front": a, "back": b},
                  [Stitch(("front", 1), ("back", 3)), Stitch(("front", 3), ("back", 1))])
    gm = pm.garment_mesh(pat, 2.0)
    for half, passes in ((2.0, True), (8.0, False)):
        grid = baked_grid(lambda p, half=half: np.abs(p[:, 2]) - half)  # a slab |z| < half between the panels
        ids = cloth.ClothSolver(gm, grid, config.DrapeConfig(seam_pass_depth=4.0)).shallow_seam_vertices(gm.x0)
        assert np.array_equal(ids, np.unique(gm.seams)) if passes else len(ids) == 0


def test_garments_with_pants_are_draped_on_the_legs_apart_body(tmp_path):
    """GarmentCodeData's rule (its sampler's ``has_pants``): pants go on ``mean_all_apart``."""
    body = B.Body()
    assert B.has_pants(["pant_f_l", "wb_front"]) and not B.has_pants(["skirt_front", "left_ftorso"])
    apart = B.drape_body(["pant_f_l", "pant_b_l"], body)
    assert apart.leg_spread == B.APART_LEG_SPREAD and B.drape_body(["pant_f_l"], apart) is apart
    assert B.drape_body(["skirt_front"], body) is body
    assert B.drape_body(["pant_f_l"], body, pants_apart=False) is body
    import trimesh

    path = tmp_path / "box.obj"
    trimesh.creation.box((40.0, 170.0, 30.0)).export(path)
    mesh_body = B.load_body(path)
    assert B.drape_body(["pant_f_l"], mesh_body) is mesh_body  # a mesh cannot be re-posed


def test_vertices_starting_deep_inside_pass_through_while_the_seams_close():
    """``free_depth``: a small panel placed 5 cm deep inside a slab body, sewn to a panel in front
    of it, follows its seam out through the front face; pushed out along the SDF normal at the
    start instead (``free_depth=0``), it goes out of the nearer, back face and stays behind."""
    front = rect("front", 12, 6, T=(-6, 100, 9))
    back = rect("back", 12, 6, T=(6, 100, -1), R=(0, 180, 0))
    pat = Pattern("pocket", {"front": front, "back": back}, [Stitch(("front", 2), ("back", 2))])
    gm = pm.garment_mesh(pat, 2.0)
    grid = baked_grid(lambda p: np.abs(p[:, 2]) - 6.0)  # the slab |z| < 6
    is_back = gm.panel_of_vertex == gm.panel_names.index("back")
    for depth, through in ((1.5, True), (0.0, False)):
        r = cloth.ClothSolver(gm, grid, config.DrapeConfig(gravity=0.0, max_frames=60, free_depth=depth)).run()
        assert (grid.query(r.x, with_grad=False) > 0).all()
        assert (r.x[is_back, 2] > 6.0).all() if through else (r.x[is_back, 2] < -6.0).any()


def test_sleeves_and_cuffs_get_the_thin_contact_offset():
    names = ["left_sleeve_f", "right_cuff", "pant_l_cuff_f", "front"]
    panels = {n: rect(n, 10, 10, T=(0, 100 + 12 * i, 0)) for i, n in enumerate(names)}
    gm = pm.garment_mesh(Pattern("p", panels, []), 2.0)
    cfg = config.DrapeConfig(thickness=1.5, sleeve_thickness=0.5)
    eps = P.contact_offsets(gm, cfg)
    want = {"left_sleeve_f": 0.5, "right_cuff": 0.5, "pant_l_cuff_f": 1.5, "front": 1.5}
    for i, n in enumerate(gm.panel_names):
        assert np.all(eps[gm.panel_of_vertex == i] == want[n])  # nothing stitched: no ramp
    assert np.array_equal(cloth.ClothSolver(gm, FAR, cfg).eps, eps)


def test_contact_offset_ramps_up_from_a_stitched_sleeve():
    """Both sides of the armhole seam get the sleeve's offset; it then rises by offset_ramp per
    cm of cloth (rest lengths) to the thickness, so the collision holds no seam open."""
    pat = Pattern("p", {"left_sleeve_f": rect("left_sleeve_f", 10, 10, T=(0, 100, 0)),
                        "front": rect("front", 20, 10, T=(10, 100, 0))},
                  [Stitch(("left_sleeve_f", 1), ("front", 3))])
    gm = pm.garment_mesh(pat, 2.0)
    cfg = config.DrapeConfig(thickness=1.5, sleeve_thickness=0.5, offset_ramp=0.25)
    eps = P.contact_offsets(gm, cfg)
    front = gm.panel_of_vertex == gm.panel_names.index("front")
    u = gm.rest2d[front, 0] - gm.rest2d[front, 0].min()  # cm from the stitched edge
    assert np.all(eps[~front] == 0.5)
    assert np.all(eps[front][u < 1e-9] == pytest.approx(0.5))
    # graph distance >= the straight distance, and at most ~ a zigzag longer
    assert np.all(eps[front] >= np.minimum(1.5, 0.5 + 0.25 * u) - 1e-9)
    assert np.all(eps[front] <= np.minimum(1.5, 0.5 + 0.25 * 1.2 * u + 0.25) + 1e-9)
    assert np.all(eps[front][u > 6.0] == 1.5)
    assert np.array_equal(P.contact_offsets(gm, config.DrapeConfig(offset_ramp=0.0)), np.where(front, 1.5, 0.5))


def _sheet_through_rod():
    """A 20 cm sheet at y = 100 cm meshed at 2 cm, and the SDF of a 0.4 cm rod along x at
    y = 100, z = 1.23, thinner than the mesh: it passes between the sheet's vertices."""
    lo, h = np.array([-15.0, 95.0, -15.0]), 0.25
    n = np.array([121, 41, 121])
    ax = [lo[i] + h * np.arange(n[i]) for i in range(3)]
    P = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    rod = SDFGrid(np.hypot(P[..., 1] - 100.0, P[..., 2] - 1.23) - 0.4, lo, h)
    sheet = rect("sheet", 20, 20, T=(-10, 100.0, 10), R=(-90, 0, 0))
    return sheet, rod, pm.garment_mesh(Pattern("s", {"sheet": sheet}, []), 2.0)


def test_edge_contact_lifts_cloth_edges_off_a_limb_thinner_than_the_mesh():
    """A 0.4 cm rod under a 2 cm mesh passes between the vertices: vertex contacts alone never
    see it; edge contact moves the edges that span it out."""
    sheet, rod, gm = _sheet_through_rod()
    x = gm.x0 + np.array([0.0, 0.05, 0.0])
    assert np.ptp(x[:, 1]) < 1e-6
    before = dsr.body_crossings(x, gm.faces, rod, 0.0)
    assert before > 0
    kw = dict(thickness=0.1, sleeve_thickness=0.1, body_closing=0.0)
    off = cloth.ClothSolver(gm, rod, config.DrapeConfig(edge_contact=-1.0, **kw))
    on = cloth.ClothSolver(gm, rod, config.DrapeConfig(edge_contact=0.05, **kw))
    y_off, y_on = x.copy(), x.copy()
    for _ in range(10):
        y_off = off._collide(y_off, y_off)[0]
        y_on = on.edge_contact(on._collide(y_on, y_on)[0])
    assert dsr.body_crossings(y_off, gm.faces, rod, 0.0) == before  # vertices were never inside
    assert dsr.body_crossings(y_on, gm.faces, rod, 0.0) == 0
    far = np.abs(x[:, 2] - 1.23) > 4.0
    assert np.abs(y_on[far] - x[far]).max() == 0.0  # edges away from the rod are untouched


def test_edge_contact_forces_make_the_solve_itself_clear_a_thin_limb():
    """The accumulated edge forces are an integral controller on the global solve: iterating the
    projective-dynamics solve of a sheet whose inertial target passes through a 0.4 cm rod (no
    vertex touches it), with the edge forces of each result fed to the next solve, ends with the
    solve's own result clear of the rod, so the post-projection (:meth:`edge_contact`) has
    nothing left to do; at the start 20 edges cross it."""
    sheet, rod, gm = _sheet_through_rod()
    S = cloth.ClothSolver(gm, rod, config.DrapeConfig(edge_contact=0.05, thickness=0.1, sleeve_thickness=0.1,
                                                      body_closing=0.0))
    y = gm.x0 + np.array([0.0, 0.05, 0.0])
    mh = (S.mass / S.h**2)[:, None]
    fe, r = np.zeros(len(S.edges())), np.zeros_like(y)
    x = y.copy()
    for it in range(1000):
        x = S.solve(mh * y + S._rhs_stretch(x) + S._rhs_bend(x) + r)
        if it == 0:
            assert dsr.body_crossings(x, gm.faces, rod, 0.0) >= 15
        fe, r = S.edge_contact_forces(fe, x)
        assert (fe >= 0).all()
    assert dsr.body_crossings(x, gm.faces, rod, 0.0) == 0
    assert np.abs(S.edge_contact(x) - x).max() < 1e-3
    assert np.abs(r).sum() > 0  # the rod holds the sheet up through the forces
    assert np.abs(x - y).max() < 1.0  # lifted off the rod, not thrown


def test_strain_limiting_pulls_an_overstretched_corner_back():
    """A corner vertex dragged 6 cm out stretches its triangles 3x; repeated limit_strain passes
    bring every triangle back near ``max_stretch``, and cloth far from it is not touched. Off
    (the default), the drape does not call it."""
    gm = pm.garment_mesh(Pattern("s", {"sheet": rect("sheet", 20, 20)}, []), 2.0)
    S = cloth.ClothSolver(gm, FAR, config.DrapeConfig(max_stretch=1.2))
    x = gm.x0.copy()
    k = int(np.argmin(np.linalg.norm(gm.rest2d, axis=1)))  # the corner at the origin
    x[k] -= np.array([6.0, 6.0, 0.0]) / np.sqrt(2.0)
    assert edge_strain(gm, x).max() > 3.0
    y = x
    for _ in range(40):
        y = S.limit_strain(y)
    assert edge_strain(gm, y).max() < 1.3
    far = np.linalg.norm(gm.rest2d, axis=1) > 12.0
    assert np.abs(y[far] - x[far]).max() == 0.0
    rigid = gm.x0 + 3.0
    assert np.array_equal(S.limit_strain(rigid), rigid)  # nothing stretched: unchanged
    assert config.DrapeConfig().max_stretch == 0.0


def strip_over_bar(front, back, width=16.0, r=3.0, h=2.0):
    """A strip hung over a horizontal bar of radius ``r`` (axis x, at y = 110, z = 0): ``front``
    cm of it hang at +z, ``back`` at -z (lengths include half the turn over the bar each)."""
    gm = pm.garment_mesh(Pattern("strip", {"strip": rect("strip", width, front + back)}, []), h)
    R = r + config.DrapeConfig().thickness + 0.05
    u, v = gm.rest2d[:, 0], gm.rest2d[:, 1]
    s = v - back + np.pi * R / 2  # arc length from where the back leaves the bar: 0 .. pi R on it
    th = np.clip(s / R, 0.0, np.pi)
    y = 110.0 + R * np.sin(th) - np.maximum(-s, 0.0) - np.maximum(s - np.pi * R, 0.0)
    gm = dataclasses.replace(gm, x0=np.stack([u - width / 2, y, -R * np.cos(th)], 1))
    grid = baked_grid(lambda p: np.hypot(p[:, 1] - 110.0, p[:, 2]) - r, lo=(-15, 40, -15), hi=(15, 120, 15))
    return gm, grid


def test_contact_forces_carry_a_strip_over_a_bar_by_the_capstan_law():
    """Capstan: a strip over a bar holds while the hanging tensions' ratio stays below
    exp(mu pi). Front 30 / back 12 cm over a 4.55 cm radius: hanging 22.9 / 4.9 cm, ratio 4.7,
    so mu = 0.9 (exp = 17) holds and mu = 0.2 (exp = 1.9) slides off. The support has to
    reach the hanging cloth through the global solve (``contact_forces``); with projection
    alone the cloth falls away from the vertices on the bar (strained several times). Bending
    is softened (1e3, a bending length of 3.7 cm under gravity) so that the ends hang straight
    down, as the capstan law assumes (with 3e5, 25 cm, a strip this short stood out like card).
    Two steps per frame (``substeps=2``), over three meshings (1.9, 2, 2.1 cm): with the default
    one 1/30 s step the cloth falls 1.1 cm per step before the forces catch it, and the strip
    crept round this 3 cm bar and tore in 4 of 6 meshings tried (the default stays 1: on
    garments 2 steps did worse, DrapeConfig)."""
    out = {}
    for mu, h in ((0.9, 1.9), (0.9, 2.0), (0.9, 2.1), (0.2, 2.0)):
        gm, grid = strip_over_bar(30.0, 12.0, h=h)
        cfg = config.DrapeConfig(friction=mu, contact_forces=True, bend=1e3, max_frames=400, min_close_frames=0,
                            weld_distance=0.0, prewrap=False, substeps=2)
        r = cloth.ClothSolver(gm, grid, cfg).run()
        out[mu, h] = (r, float(gm.x0[:, 1].mean() - r.x[:, 1].mean()), float(edge_strain(gm, r.x).max()))
    for h in (1.9, 2.0, 2.1):
        held, drop, smax = out[0.9, h]
        assert held.static and abs(drop) < 5.0 and smax < 1.1, (h, held.frames, drop, smax)
    slid, drop, _ = out[0.2, 2.0]
    assert drop > 100.0  # it slid off and fell

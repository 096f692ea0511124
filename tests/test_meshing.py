"""Meshing (paper §3.1 Inference), endpoint recovery on real GCD panels, edge fitting, Eq. 7."""
import numpy as np
import pytest
import torch
from shapely.geometry import Polygon

from sewnb.core import config
from sewnb.core.errors import PatternError
from sewnb.implicit import differentiable as DV
from sewnb.implicit import endpoints as EP
from sewnb.implicit import field_eval as FE
from sewnb.implicit import fields as F
from sewnb.implicit import meshing as M
from sewnb.implicit.edge_fit import curve_error, fit_edge
from sewnb.pattern import geometry as G


def iou(a, b):
    A, B = Polygon(a).buffer(0), Polygon(b).buffer(0)
    return A.intersection(B).area / A.union(B).area


def random_polygon(rng, n):
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.4, 0.9, n)
    return np.c_[r * np.cos(ang), r * np.sin(ang)]


def test_grid_mesh_is_ccw_and_complete():
    V, Fc = M.grid_mesh(9)
    assert V.shape == (81, 2) and Fc.shape == (2 * 64, 3)
    a, b, c = V[Fc[:, 0]], V[Fc[:, 1]], V[Fc[:, 2]]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert np.all(cross > 0) and np.isclose(cross.sum() / 2, 4.0)


def test_exact_field_meshes_random_polygons():
    rng = np.random.default_rng(0)
    polys = [random_polygon(rng, int(rng.integers(4, 10))) for _ in range(5)]
    meshes = M.extract_meshes(F.ExactField([(p, p) for p in polys]), len(polys))
    for p, m in zip(polys, meshes):
        assert m.info["n_loops"] == 1 and m.n_edges == len(p)
        assert iou(p, m.boundary()) > 0.999
        assert DV.loop_error(m, p) < 1e-6         # projected loop lies on the zero level
        err = np.linalg.norm(p[:, None] - m.endpoints[None], axis=-1).min(1)
        assert err.max() < 1e-6                   # every corner is a loop vertex
        assert m.area() > 0                       # CCW loop
        assert len(m.edge_polyline(0)) >= 2


def test_rows_packing_meshes_like_one_padded_row_per_panel(monkeypatch):
    """A field with ``accepts_rows`` gets short rows of one panel each; a plain callable one padded
    row per panel: the same values, so the same meshes."""
    rng = np.random.default_rng(1)
    polys = [random_polygon(rng, n) for n in (4, 9, 6)]
    field = F.ExactField([(p, p) for p in polys])
    x = torch.rand(3, 40, 2) * 2 - 1
    assert torch.allclose(field(x[[2, 0]], torch.tensor([2, 0])), field(x)[[2, 0]])
    with pytest.raises(Exception, match="rows"):
        field(x, torch.tensor([0, 3, 1]))
    monkeypatch.setattr(FE, "PACK_ROWS", 64)  # many rows per panel at this resolution
    packed = M.extract_meshes(field, 3, resolution=48)
    padded = M.extract_meshes(lambda q: field(q), 3, resolution=48)
    for a, b in zip(packed, padded):
        assert np.array_equal(a.loop, b.loop) and np.allclose(a.vertices, b.vertices, atol=1e-6)
        assert np.allclose(a.centres, b.centres, atol=1e-6)


def test_grid_weld_pairs_are_the_kdtree_pairs():
    from sewnb.core.spatial import kdtree

    rng = np.random.default_rng(2)
    V, _ = M.grid_mesh(20)
    h, tol = 2.0 / 19, 2.0 / 19 * 1e-2
    moved = rng.choice(len(V), 80, replace=False)
    V = V.copy()
    V[moved] += rng.uniform(-0.6, 0.6, (80, 2)) * h               # projected: anywhere near
    V[moved[:20]] = V[moved[20:40]] + rng.uniform(-0.5, 0.5, (20, 2)) * tol  # onto moved ones
    V[moved[40:50]] = M.grid_mesh(20)[0][rng.choice(len(V), 10)] + 0.3 * tol   # onto grid points
    got = {tuple(sorted(p)) for p in M.grid_weld_pairs(V, moved, 20, tol).tolist()}
    want = {tuple(sorted(p)) for p in kdtree(V).query_pairs(tol, output_type="ndarray").tolist()}
    assert got == want and len(want) >= 25


def test_empty_field_gives_empty_mesh():
    far = np.array([[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]])
    m = M.extract_meshes(F.ExactField([(far, far)]), 1, resolution=16)[0]
    assert m.info["empty"] and m.n_edges == 0
    with pytest.raises(PatternError):
        M.mesh_to_panel(m, F.PanelFrame(np.zeros(2), 1.0), "x")


def _gcd_panels(every):
    root = config.shared_data_dir()
    if root is None or not (root / "gcd_samples").is_dir():
        pytest.skip("real GarmentCode data (../shared/data/gcd_samples) is absent")
    from sewnb.pattern import load_pattern

    files = sorted((root / "gcd_samples").glob("*/*_specification.json"))[::every]
    out = []
    for f in files:
        pat = load_pattern(f)
        out += [(pat.name, n, pat.panels[n]) for n in pat.panel_order]
    return out


def test_dbscan_endpoint_recovery_on_real_gcd_panels():
    """Every vertex of every panel of a subset (each 48th GCD pattern, ~90 panels, grid 64 to
    fit the test budget; benchmarks/bench_meshing.py --recovery runs all 357 patterns at the
    default grid) is recovered by UDF descent + DBSCAN within 1e-4 normalized units."""
    panels = _gcd_panels(48)
    field = F.ExactField([p for _, _, p in panels])
    n_vert = n_ok = 0
    ious = []
    for i in range(0, len(panels), 16):
        idx = list(range(i, min(len(panels), i + 16)))
        meshes = M.extract_meshes(field.subset(idx), len(idx), resolution=64, cluster_eps=1e-3)
        for j, m in zip(idx, meshes):
            ends = field.endpoints[j]
            err = np.linalg.norm(ends[:, None] - m.centres[None], axis=-1).min(1)
            n_vert += len(ends)
            n_ok += int((err < 1e-4).sum()) if m.n_edges == len(ends) else 0
            ious.append(iou(field.polygons[j], m.boundary()))
    print(f"recovered {n_ok}/{n_vert} vertices of {len(panels)} panels; loop IoU min {min(ious):.4f} "
          f"mean {np.mean(ious):.4f}")
    assert n_ok == n_vert
    assert min(ious) > 0.95 and np.mean(ious) > 0.99


def test_mesh_to_panel_recovers_gcd_pattern():
    panels = [p for p in _gcd_panels(1000) if not p[1].startswith("left_")]  # first pattern, no mirror twins
    field = F.ExactField([p for _, _, p in panels])
    meshes = M.extract_meshes(field, len(panels))
    for (_, name, p), m, fr in zip(panels, meshes, field.frames):
        q = M.mesh_to_panel(m, fr, name, ccw=p.is_ccw)
        assert q.n_edges == p.n_edges and q.is_ccw == p.is_ccw
        assert np.abs(q.vertices - p.vertices).max() < 1e-3          # cm; same start vertex
        assert iou(p.polygon(0.5), q.polygon(0.5)) > 0.99, name
        assert not q.self_intersects()


def test_mesh_to_panel_demo_panel_kinds_and_polyline(tmp_path):
    from sewnb.pattern import Pattern, load_pattern, save_pattern

    p = F.demo_panel()
    field = F.ExactField([p])
    m = M.extract_meshes(field, 1)[0]
    q = M.mesh_to_panel(m, field.frames[0], p.name)
    kinds = [e.kind for e in q.edges]
    assert kinds[:3] == ["line", "circle", "cubic"] and kinds[4] == "line"
    assert kinds[3] in ("quadratic", "circle")    # a shallow quadratic is an arc within 0.3 cm
    assert iou(p.polygon(0.2), q.polygon(0.2)) > 0.999
    save_pattern(Pattern("rec", {q.name: q}, []), tmp_path / "rec.json")
    back = load_pattern(tmp_path / "rec.json")
    assert np.allclose(back.panels[q.name].vertices, q.vertices, atol=1e-6)
    poly = M.mesh_to_panel(m, field.frames[0], p.name, fit=False)
    assert poly.n_edges == len(m.loop) and {e.label for e in poly.edges} == {f"seg{k}" for k in range(5)}
    cw = M.mesh_to_panel(m, field.frames[0], p.name, ccw=False)
    assert not cw.is_ccw and cw.n_edges == 5


@pytest.mark.parametrize("kind,params", [
    ("line", ()), ("quadratic", ((0.7, 0.15),)), ("cubic", ((0.2, 0.3), (0.6, -0.25))),
    ("circle", (30.0, False, True)), ("circle", (22.0, True, False))])
def test_fit_edge_recovers_garmentcode_edges(kind, params):
    s, e = np.array([3.0, 1.0]), np.array([38.0, 12.0])
    pts = G.curve_points(kind, np.asarray(params, float) if kind == "circle" else
                         np.asarray(params, float).reshape(-1, 2), s, e, np.linspace(0, 1, 80))
    fit = fit_edge(pts, tol=0.05, rel_tol=0.0)
    assert fit.kind == kind
    assert fit.error < 0.05 and curve_error(fit.kind, fit.params, pts) < 0.05
    noisy = pts + np.random.default_rng(0).normal(0, 0.02, pts.shape) * [[0]] + 0
    assert fit_edge(noisy, tol=0.3).error < 0.3


# ----------------------------------------------------------------------------- Eq. 7
def TinyDecoder():
    from sewnb.widgets.fields import small_decoder

    return small_decoder(4, seed=0)


def _normal_root(dec, z, v0, n0, iters=8):
    """Offset s along n0 with d_c(v0 + s n0; z) = 0 (Newton)."""
    s = torch.zeros(v0.shape[:-1], dtype=v0.dtype)
    for _ in range(iters):
        x = (v0 + s[..., None] * n0).requires_grad_(True)
        dc = dec(x, z)[..., 0]
        g, = torch.autograd.grad(dc.sum(), x)
        s = (s - dc / (g * n0).sum(-1)).detach()
    return s


def test_eq7_vertex_gradient_matches_finite_differences():
    dec = TinyDecoder()
    z = torch.tensor([[0.3, -0.2, 0.5, 0.1]], dtype=torch.float64)
    m = M.extract_meshes(lambda x: dec(x, z), 1, resolution=48, n_project=3, dtype=torch.float64)[0]
    v0 = torch.tensor(m.boundary()[None])
    n0 = DV._dc_and_normal(dec, z, v0)
    dz = torch.tensor([[1.0, -0.5, 0.7, 0.3]], dtype=torch.float64) * 1e-4
    _, jv = torch.autograd.functional.jvp(lambda zz: DV.differentiable_vertices(dec, zz, v0), z, dz)
    pred = (jv * n0).sum(-1)                                      # normal motion predicted by Eq. 7
    actual = _normal_root(dec, z + dz, v0, n0) - _normal_root(dec, z, v0, n0)
    assert actual.abs().max() > 1e-7                              # the contour really moves
    rel = (pred - actual).abs().max() / actual.abs().max()
    assert rel < 0.01, rel
    v = DV.differentiable_vertices(dec, z, v0)
    assert torch.allclose(v, v0)                                  # same value as the mesh vertices
    assert torch.allclose(jv, pred[..., None] * n0, atol=1e-12)   # motion is along the normal


def test_fit_latent_to_contour_recovers_contour():
    dec = TinyDecoder()
    z_true = torch.tensor([[0.8, -0.6, 0.4, -0.9]], dtype=torch.float64)
    m = M.extract_meshes(lambda x: dec(x, z_true), 1, resolution=48, n_project=3, dtype=torch.float64)[0]
    target = torch.tensor(m.boundary()[None])
    z0 = torch.zeros(1, 4, dtype=torch.float64)
    z_star, losses = DV.fit_latent_to_contour(dec, target, z0, steps=300, lam=1e-5, lr=0.05)
    assert losses[-1] < 0.02 * losses[0]
    before = dec(target, z0)[..., 0].abs().mean()
    after = dec(target, z_star)[..., 0].abs().mean()
    assert after < 0.25 * before and after < 0.01


def test_meshing_widget_reacts_to_controls():
    import matplotlib

    matplotlib.use("Agg")
    from sewnb.widgets.fields import meshing_widget

    widget, ctl = meshing_widget({"demo": F.demo_panel()})
    assert ctl.stages["mesh"].n_edges == 5 and ctl.redraws == 1
    n = len(ctl.stages["kept_faces"])
    ctl.resolution.value = 96
    assert ctl.stages["resolution"] == 96 and len(ctl.stages["kept_faces"]) > 2 * n
    ctl.eps.value = 0.08
    assert len(ctl.stages["candidates"]) > 0 and ctl.redraws == 3


def test_two_pieces_keep_the_largest_and_report_the_rest():
    big = np.array([[-0.9, -0.9], [0.2, -0.9], [0.2, 0.6], [-0.9, 0.6]])
    small = np.array([[0.5, 0.5], [0.8, 0.5], [0.8, 0.8], [0.5, 0.8]])
    fa, fb = F.ExactField([(big, big)]), F.ExactField([(small, small)])

    def union(x):            # min of two SDFs/UDFs: a field whose zero level has two loops
        return torch.minimum(fa(x), fb(x))

    m = M.extract_meshes(union, 1, resolution=64)[0]
    assert m.info["n_dropped_components"] == 1 and m.n_edges == 4 and m.info["n_dropped_endpoints"] == 4
    assert iou(big, m.boundary()) > 0.999


def _rounded_udf(ends, r=0.02):
    """A learned-looking d_p: the distance to ``ends`` with rounded minima (min value r, zero gradient)."""
    e = torch.tensor(ends, dtype=torch.float32)

    def fn(x):
        d = torch.cdist(x, e.expand(x.shape[0], -1, -1)).min(-1).values
        rounded = torch.sqrt(d ** 2 + r ** 2)
        return torch.stack([rounded, rounded], -1)

    return fn


def test_endpoint_descent_step_is_capped_on_rounded_minima():
    """Near a rounded minimum |grad| -> 0: the Newton step d/|g| shoots far off, the capped one stays."""
    fn = _rounded_udf([[0.0, 0.0]])
    x = np.array([[0.004, 0.0]])
    xt = torch.tensor(x, dtype=torch.float32, requires_grad=True)
    d = fn(xt[None])[0, :, 1]
    g = torch.autograd.grad(d.sum(), xt)[0].numpy()
    d = d.detach().numpy()
    assert np.linalg.norm(M._newton_step(x, d, g)) > 0.05
    assert np.linalg.norm(EP._descent_step(x, d, g)) < 0.025
    g1 = np.array([[1.0, 0.0]])  # an exact distance field: the same step as Newton
    assert np.allclose(EP._descent_step(x, np.array([0.004]), g1), M._newton_step(x, np.array([0.004]), g1))


def test_merge_by_ridge_joins_split_clusters_but_not_close_endpoints():
    fn = _rounded_udf([[0.0, 0.0], [0.1, 0.0]])
    split = [np.array([[0.012, 0.0], [-0.012, 0.005], [0.1, 0.0]]), np.zeros((0, 2))]
    out = EP.merge_by_ridge(fn, split, tol=0.01, radius=0.15)
    assert len(out[0]) == 2 and len(out[1]) == 0
    assert np.abs(out[0][:, 0] - [0.0, 0.1]).max() < 0.02   # one centre per endpoint
    far = EP.merge_by_ridge(fn, [np.array([[0.0, 0.0], [0.1, 0.0]])], tol=0.01, radius=0.15)
    assert len(far[0]) == 2  # d_p rises to ~0.05 between distinct endpoints 0.1 apart

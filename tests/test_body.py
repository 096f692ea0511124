"""Body model: SDF sign and gradients, measurement morphs, grids, OBJ bodies, fit quality."""
import numpy as np
import pytest
import torch

import sewnb
from sewnb.core.errors import ConfigError
from sewnb.sim import body as B
from sewnb.sim import body_fit
from sewnb.sim.sdf_grid import SDFGrid, surface_nets

pytestmark = pytest.mark.usefixtures("module_cache")


def test_sdf_sign_and_unit_gradient():
    b = B.Body()
    L = {k: float(v) for k, v in B.key_levels(B.MEAN_ALL).items()}
    inside = torch.tensor([[0.0, L["waist"], 0.0], [0.0, 160.0, 2.0], [10.0, 50.0, -3.0]])
    outside = torch.tensor([[0.0, L["waist"], 40.0], [0.0, 190.0, 0.0], [40.0, 60.0, 0.0]])
    assert (b.sdf(inside) < -3).all()
    assert (b.sdf(outside) > 10).all()
    # near the surface |grad d| ~ 1 (a distance, not just an implicit function)
    p = torch.tensor([[0.0, L["waist"], z] for z in np.linspace(8, 20, 7)], requires_grad=True)
    d = b.sdf(p)
    (g,) = torch.autograd.grad(d.sum(), p)
    near = d.abs() < 4
    assert near.sum() >= 2
    assert torch.allclose(g[near].norm(dim=1), torch.ones(int(near.sum()), dtype=g.dtype), atol=0.25)


def test_measurements_drive_the_shape_differentiably():
    waist = torch.tensor(B.MEAN_ALL["waist"], requires_grad=True)
    b = B.Body({"waist": waist})
    L = float(B.key_levels(B.MEAN_ALL)["waist"])
    d = b.sdf(torch.tensor([[0.0, L, 25.0]]))
    d.sum().backward()
    assert waist.grad is not None and waist.grad.item() < 0  # a bigger waist is closer
    wide = B.Body({"waist": B.MEAN_ALL["waist"] * 1.2}).sdf(torch.tensor([[0.0, L, 25.0]]))
    assert wide.item() < d.item() - 1.0
    tall = B.Body({"height": 190.0})
    top = torch.tensor([[0.0, y, 1.5] for y in np.arange(160, 200, 0.5)])
    assert (top[tall.sdf(top) < 0, 1].max() - top[B.Body().sdf(top) < 0, 1].max()).item() > 10


def test_unknown_measurement_is_an_error():
    with pytest.raises(ConfigError, match="unknown body measurement"):
        B.Body({"waist_size": 80})


def test_grid_matches_analytic_and_torch_query():
    b = B.Body()
    g = b.grid(2.0)
    rng = np.random.default_rng(0)
    hi = g.origin + (np.array(g.shape) - 1) * g.spacing
    q = rng.uniform(g.origin, hi, (3000, 3))
    exact = b.sdf_numpy(q)
    d, grad = g.query(q)
    band = np.abs(exact) < 5
    assert np.abs(d - exact)[band].mean() < 0.3
    dt = g.query_torch(torch.tensor(q))
    assert np.allclose(dt.numpy(), d, atol=1e-4)
    # the trilinear gradient matches finite differences of the trilinear value
    e = 1e-4
    fd = (g.query(q + [e, 0, 0], False) - g.query(q - [e, 0, 0], False)) / (2 * e)
    assert np.allclose(fd, grad[:, 0], atol=1e-3)
    # cached: a second call loads the same values
    assert np.array_equal(b.grid(2.0).values, g.values)


def test_surface_nets_sphere():
    h = 1.0
    ax = np.arange(-12, 12.5, h)
    X, Y, Z = np.meshgrid(ax, ax, ax, indexing="ij")
    vals = np.sqrt(X**2 + Y**2 + Z**2) - 8.0
    v, f = surface_nets(vals, (-12, -12, -12), h)
    r = np.linalg.norm(v, axis=1)
    assert abs(r.mean() - 8.0) < 0.2 and len(f) > 500
    import trimesh

    m = trimesh.Trimesh(v, f, process=False)
    assert m.is_watertight and m.volume > 0.9 * 4 / 3 * np.pi * 8**3


def test_mesh_body_from_obj_in_metres(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.3)
    path = tmp_path / "ball.obj"
    sphere.export(path)
    mb = B.load_body(path)
    assert mb.scale == 100.0
    g = mb.grid(2.0)
    d = g.query(np.array([[0, 0, 0], [40.0, 0, 0], [0, 29.0, 0]]), False)
    assert d[0] < -25 and 8 < d[1] < 12 and -2 < d[2] < 0


def test_fit_to_garmentcode_mean_all_under_2cm():
    p = body_fit.mean_all_obj()
    if p is None:
        pytest.skip("shared/data/bodies/mean_all.obj is absent (no GarmentCode body to compare with)")
    import trimesh

    m = trimesh.load(p, process=False)
    m.apply_scale(100.0)
    stats = body_fit.compare_to_mesh(B.Body(), m, n=5000)
    assert stats["sdf_mean_torso"] < 2.0
    assert stats["sdf_mean_all"] < 2.0


def test_legs_apart_pose_turns_the_legs_out_about_the_hips():
    b, a = B.Body(), B.Body().apart()
    P, Q = b._prims["leg"].numpy(), a._prims["leg"].numpy()
    assert np.allclose(P[0], Q[0]) and a.name == "mean_all_apart" and a.key() != b.key()
    ang = np.degrees(np.arctan2(Q[2, 0] - Q[0, 0], Q[0, 1] - Q[2, 1])
                     - np.arctan2(P[2, 0] - P[0, 0], P[0, 1] - P[2, 1]))
    assert ang == pytest.approx(B.APART_LEG_SPREAD, abs=1e-3)  # the +x leg's ankle turned out by the spread
    ankle = np.array([[Q[2, 0], Q[2, 1] + 3.0, Q[2, 2]]])
    assert a.sdf_numpy(ankle)[0] < 0 < b.sdf_numpy(ankle)[0] + 1.0  # the new ankle is inside the apart body only
    torso = np.array([[0.0, 100.0, 0.0]])
    assert a.sdf_numpy(torso)[0] == pytest.approx(b.sdf_numpy(torso)[0], abs=1e-5)


def test_legs_apart_matches_garmentcode_mean_all_apart():
    p = body_fit.mean_all_obj()
    if p is None or not (p.parent / "mean_all_apart.obj").exists():
        pytest.skip("shared/data/bodies/mean_all_apart.obj is absent (no GarmentCode body to compare with)")
    import trimesh

    m = trimesh.load(p.parent / "mean_all_apart.obj", process=False, force="mesh")
    m.apply_scale(100.0)
    spread = B.APART_LEG_SPREAD
    best, err = body_fit.fit_leg_spread(m, angles=(spread - 1.0, spread, spread + 1.0), n=5000)
    assert best == spread and err[best] < 1.0
    # straight legs fit it worse
    assert body_fit.compare_to_mesh(B.Body(), m, n=5000)["sdf_mean_legs"] > 1.5 * err[best]


def test_closing_fills_slits_narrower_than_twice_the_radius():
    """Two 4 cm walls w/2 < |x| < w/2 + 4 (the body) around a slit of width w: closed by r, a
    slit with w < 2 r is filled; a wider one and a lone plane keep their distances; the
    closing never exceeds d."""
    lo, h = np.array([-10.0, -10.0, -10.0]), 0.5
    n = np.round(20.0 / h).astype(int) + 1
    pts = np.stack(np.meshgrid(*[lo[i] + h * np.arange(n) for i in range(3)], indexing="ij"), -1).reshape(-1, 3)
    mid = np.array([[0.0, 0.0, 0.0]])
    for w, filled in ((2.0, True), (5.0, False)):
        ax = np.abs(pts[:, 0])
        g = SDFGrid(np.maximum(w / 2 - ax, ax - w / 2 - 4.0).reshape(n, n, n), lo, h)
        c = g.closed(1.5)
        assert (c.values <= g.values + 1e-9).all() and c.closed_r == 1.5
        d, dc = g.query(mid, False)[0], c.query(mid, False)[0]
        assert d == pytest.approx(w / 2, abs=1e-6)
        assert (dc < 0) if filled else dc == pytest.approx(w / 2, abs=1e-3)
        assert c.closed(1.5) is c  # idempotent
    plane = SDFGrid((pts[:, 1] - 0.25).reshape(n, n, n), lo, h)
    q = np.array([[1.0, 1.0, 0.5], [0.0, -0.6, 0.0]])
    assert np.allclose(plane.closed(1.5).query(q, False), plane.query(q, False), atol=1e-3)


def test_setup_is_importable():
    sewnb.setup(0, verbose=False)

"""Refitting (paper §4.2): deformation transfer between bodies, the loss terms, both
representations (their meshes, gradients and exported patterns), the warm start, and the refit
command end to end on a small skirt."""
import json

import numpy as np
import pytest
import torch

from sewnb.core.errors import ConfigError
from sewnb.learn import checkpoints
from sewnb.pattern import Edge, Panel, Pattern, Stitch
from sewnb.refit import loss as L
from sewnb.refit import targets as T
from sewnb.refit.control import ControlPoints
from sewnb.refit.drape_step import warm_start
from sewnb.sim.body import Body

needs_vae = pytest.mark.skipif(not checkpoints.exists("vae_tutorial"),
                               reason="data_samples has no vae_tutorial checkpoint (python -m sewnb train vae)")


def _near_body_points(body, n=400, seed=0):
    p = np.random.default_rng(seed).uniform([-40, 60, -20], [40, 150, 20], (20 * n, 3))
    d = body.sdf_numpy(p)
    return p[(d > 0.5) & (d < 6)][:n]


def _skirt():
    """A two-panel skirt: front (CCW) and back (CW), a curved hem on the front, side seams."""
    def panel(name, ccw, z, curved):
        v = np.array([[-25.0, 0.0], [25.0, 0.0], [20.0, 50.0], [-20.0, 50.0]])
        edges = [Edge(0, 1, "quadratic", ((0.5, -0.05),)) if curved else Edge(0, 1), Edge(1, 2),
                 Edge(2, 3, label="lower_interface"), Edge(3, 0)]
        if not ccw:
            v = v[[1, 0, 3, 2]]
            edges = [Edge(0, 1), Edge(1, 2), Edge(2, 3, label="lower_interface"), Edge(3, 0)]
        return Panel(name, v, edges, translation=[0, 55, z])
    front, back = panel("front", True, 15, True), panel("back", False, -15, False)
    return Pattern("skirt", {"front": front, "back": back}, [Stitch(("front", 1), ("back", 3)),
                                                              Stitch(("front", 3), ("back", 1))])


# ------------------------------------------------------------------------------------ transfer
def test_transfer_to_the_same_body_keeps_every_point():
    b = Body()
    p = _near_body_points(b)
    q = T.transfer(p, b, b)
    err = np.linalg.norm(q - p, axis=1)
    assert np.percentile(err, 99) < 0.05 and np.median(err) < 1e-3


def test_transfer_keeps_the_offset_and_follows_a_wider_waist():
    from sewnb.sim.body import key_levels

    b = Body()
    wide = Body({"waist": 84.3338 * 1.3, "bust": 99.8407, "hips": 103.478})
    y = float(key_levels(b.measurements)["waist"])
    p = np.array([[0.0, y, 15.0], [20.0, y, 0.0]])  # in front of and beside the waist
    s, d = T.project_to_surface(b, p)
    q = T.transfer(p, b, wide)
    assert np.allclose(wide.sdf_numpy(q), d, atol=0.3)  # the same distance from the new body
    assert (np.abs(q[:, [2, 0]].diagonal()) > np.abs(p[:, [2, 0]].diagonal()) + 1.0).all()  # moved outwards


def test_an_unknown_target_body_is_refused_by_name():
    with pytest.raises(ConfigError, match="huge"):
        T.target_body("huge")


# ------------------------------------------------------------------------------------ loss
def test_chamfer_is_zero_on_the_same_surface_and_grows_with_an_offset():
    v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0]], float)
    f = np.array([[0, 1, 2], [1, 3, 2]])
    target = L.surface_samples(v, f)
    x = torch.tensor(v)
    assert float(L.chamfer(x, f, target)) == pytest.approx(0.0, abs=1e-12)
    shifted = torch.tensor(v + [0, 0, 0.5])
    assert float(L.chamfer(shifted, f, target)) == pytest.approx(2 * 0.25, rel=1e-6)
    assert L.chamfer_cm(v + [0, 0, 0.5], f, target) == pytest.approx(0.5, rel=1e-6)


def test_seam_terms_are_zero_for_the_source_and_name_a_changed_ratio():
    pat = _skirt()
    ratio0, la0 = L.source_ratios(pat)
    assert np.allclose(ratio0, 1.0)
    lengths = torch.tensor([[50.0, 50.0], [51.5, 50.0]])
    assert L.seam_mismatch(lengths, ratio0) == pytest.approx([0.0, 0.03])
    assert float(L.seam_term(lengths[:1], ratio0[:1], la0[:1])) == 0.0


def test_the_laplacian_grows_with_a_bump_in_a_flat_grid():
    xs, ys = np.meshgrid(np.arange(5.0), np.arange(5.0))
    v = np.stack([xs.ravel(), ys.ravel(), np.zeros(25)], 1)
    f = np.array([[r * 5 + c, r * 5 + c + 1, r * 5 + c + 6] for r in range(4) for c in range(4)]
                 + [[r * 5 + c, r * 5 + c + 6, r * 5 + c + 5] for r in range(4) for c in range(4)])
    flat = float(L.welded_laplacian(torch.tensor(v), np.arange(25), f))
    bumped = v.copy()
    bumped[12, 2] = 1.0
    assert float(L.welded_laplacian(torch.tensor(bumped), np.arange(25), f)) > flat + 0.01


# ------------------------------------------------------------------------------------ control points
def test_control_points_start_at_the_pattern_and_write_it_back():
    pat = _skirt()
    rep = ControlPoints(pat, 5.0)
    meshes, rest, chains = rep.meshes()
    for name, m in meshes.items():
        panel = pat.panels[name]
        for i, c in enumerate(m.chains):
            s, e = panel.edge_ends(i)
            assert np.allclose(m.vertices[c[0]], s) and np.allclose(m.vertices[c[-1]], e)
    out = rep.pattern()
    for name, p in pat.panels.items():
        assert np.allclose(out.panels[name].polygon(spacing=1.0), p.polygon(spacing=1.0), atol=1e-9)
    assert rest.shape == (sum(len(m.vertices) for m in meshes.values()), 2)


def test_control_points_move_the_interior_with_the_boundary():
    rep = ControlPoints(_skirt(), 5.0)
    pc = rep.panels["front"]
    with torch.no_grad():
        pc.vertices[2] += torch.tensor([3.0, 0.0])
    _, rest, _ = rep.meshes()
    moved = rest[len(pc.b0):len(pc.rest())] - pc.interior0
    assert moved[:, 0].max() > 0.5 and moved[:, 0].min() >= -1e-9  # interior follows, never backwards
    rest.sum().backward()
    assert pc.vertices.grad.abs().sum() > 0


def test_a_circle_becomes_the_cubic_that_follows_it():
    pat = _skirt()
    pat.panels["front"].edges[0] = Edge(0, 1, "circle", (40.0, False, True))
    rep = ControlPoints(pat, 5.0)
    out = rep.pattern().panels["front"]
    assert out.edges[0].kind == "cubic"
    a = out.edge_sample(0, n=50)
    b = pat.panels["front"].edge_sample(0, n=50)
    assert np.abs(a - b).max() < 0.1


# ------------------------------------------------------------------------------------ warm start
def test_warm_start_reproduces_a_drape_on_the_same_mesh_and_interpolates_inside():
    rest = np.array([[0, 0], [10, 0], [0, 10], [10, 10]], float)
    x = np.c_[rest, rest[:, 0] * 0.5]
    pov = np.zeros(4, int)
    assert np.allclose(warm_start(rest, x, pov, rest, pov), x)
    mid = warm_start(rest, x, pov, np.array([[5.0, 5.0], [20.0, 0.0]]), np.zeros(2, int))
    assert np.allclose(mid[0], [5, 5, 2.5]) and np.allclose(mid[1], x[1])  # outside: the nearest vertex


# ------------------------------------------------------------------------------------ latent
@needs_vae
def test_latent_meshes_keep_the_edges_and_carry_gradients_to_the_latents():
    from sewnb.implicit.evaluate import load_vae
    from sewnb.refit.latent import Latents

    vae, info = load_vae("vae_tutorial")
    pat = _skirt()
    rep = Latents(pat, vae, info.config, 5.0, fit_steps=20)
    meshes, rest, chains = rep.meshes()
    assert all(len(m.chains) == pat.panels[n].n_edges for n, m in meshes.items())
    assert set(chains) == {(n, i) for n, p in pat.panels.items() for i in range(p.n_edges)}
    for n, m in meshes.items():  # the decoded panel is the source panel, within a few cm
        corners = np.array([m.vertices[c[0]] for c in m.chains])
        assert np.abs(corners - pat.panels[n].endpoints()).max() < 6.0
    L.seam_lengths(pat, rest, chains).sum().backward()
    assert rep.z.grad is not None and rep.z.grad.abs().sum() > 0 and rep.log_scale.grad.abs().sum() > 0
    out = rep.pattern(meshes)
    assert not [p for p in out.validate() if p.kind in ("stitch", "bad_number")]


# ------------------------------------------------------------------------------------ command
def test_the_refit_command_writes_a_pattern_that_loads(tmp_path):
    from sewnb.cli import main
    from sewnb.core.config import patterns_dir
    from sewnb.pattern import load_pattern

    skirts = [p for p in sorted(patterns_dir().glob("*/*_specification.json")) if load_pattern(p).n_panels == 2]
    if not skirts:
        pytest.skip("data_samples/patterns has no two-panel garment")
    spec = skirts[0]
    out = tmp_path / "out"
    rc = main(["refit", "--spec", str(spec), "--body", "smaller", "--out", str(out), "--method", "control",
               "--steps", "1", "--resolution", "6", "--json", str(tmp_path / "r.json")])
    assert rc == 0
    written = list(out.glob("*/*_specification.json"))
    assert len(written) == 1 and list(out.glob("*/*.svg"))
    p, src = load_pattern(written[0]), load_pattern(spec)
    assert set(p.panels) == set(src.panels) and len(p.stitches) == len(src.stitches)
    report = json.loads((tmp_path / "r.json").read_text())
    assert any(k.endswith("chamfer_before") for k in report)


def test_the_refit_command_refuses_a_missing_body_file(tmp_path, capsys):
    from sewnb.cli import main
    from sewnb.pattern import save_pattern

    spec = save_pattern(_skirt(), tmp_path / "skirt_specification.json")
    rc = main(["refit", "--spec", str(spec), "--body", str(tmp_path / "nobody.yaml"), "--out", str(tmp_path)])
    assert rc == 2 and "nobody.yaml" in capsys.readouterr().err


# ------------------------------------------------------------------------------------ widget
def test_the_body_sliders_move_the_target_shape():
    import matplotlib

    matplotlib.use("Agg")
    from sewnb.widgets.refit import target_widget

    b = Body()
    p = _near_body_points(b, n=100)
    w, ctl = target_widget(b, p)
    assert ctl.n_updates == 1 and ctl.state["mean_move_cm"] < 0.3
    waist = next(s for s in w.children if getattr(s, "description", "") == "waist")
    waist.value = 1.2
    assert ctl.n_updates == 2 and ctl.state["waist"] == pytest.approx(1.2)
    assert ctl.state["mean_move_cm"] > 0.5
    assert ctl.body.measurements["waist"] == pytest.approx(1.2 * b.measurements["waist"])


def test_the_zero_level_of_a_circle_is_a_counter_clockwise_circle():
    from sewnb.refit.latent import _area, zero_level

    r = 48
    xs = np.linspace(-1, 1, r)
    X, Y = np.meshgrid(xs, xs)
    d = np.hypot(X - 0.2, Y) - 0.5  # index iy * R + ix, as the mesher's grid
    loop = zero_level(d.ravel(), r)
    assert _area(loop) > 0 and np.abs(np.hypot(loop[:, 0] - 0.2, loop[:, 1]) - 0.5).max() < 0.01
    assert len(zero_level(np.ones(r * r), r)) == 0

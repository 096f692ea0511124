"""Pre-wrapping panels around the body (sewnb.sim.prewrap, sewnb.sim.placement) and seam welding in the drape."""
import numpy as np
import pytest

from sewnb.pattern import Edge, Panel, Pattern, Stitch
from sewnb.sim import body as B
from sewnb.sim import cloth, config, weld
from sewnb.sim import panel_mesh as pm
from sewnb.sim import placement as P
from sewnb.sim import prewrap as PW
from sewnb.sim.sdf_grid import SDFGrid

FAR = SDFGrid(np.full((3, 3, 3), 100.0), np.array([-500.0, -500.0, -500.0]), 500.0)  # no body

pytestmark = pytest.mark.usefixtures("module_cache")


def rect(name, w, h, T=(0, 0, 0), R=(0, 0, 0)):
    v = np.array([[0, 0], [w, 0], [w, h], [0, h]], float)
    return Panel(name, v, [Edge(i, (i + 1) % 4) for i in range(4)], translation=np.array(T, float),
                 rotation=np.array(R, float))


def skirt_tube(w=70.0, h=40.0, gap=45.0):
    """GarmentCode-like flat layout: a front panel at z = +gap/2, a back panel (turned 180
    degrees about Y) at z = -gap/2, side seams open by ``gap``."""
    a = rect("skirt_front", w, h, T=(-w / 2, 60, gap / 2))
    b = rect("skirt_back", w, h, T=(w / 2, 60, -gap / 2), R=(0, 180, 0))
    return Pattern("tube", {"skirt_front": a, "skirt_back": b},
                   [Stitch(("skirt_front", 1), ("skirt_back", 3)), Stitch(("skirt_front", 3), ("skirt_back", 1))])


@pytest.fixture(scope="module")
def grid():
    return B.load_body().grid(2.0)


def seam_gaps(gm, x):
    i, j, k = gm.seams.T
    t = gm.seam_t[:, None]
    return np.linalg.norm(x[i] - (1 - t) * x[j] - t * x[k], axis=1)


def test_wrap_closes_side_seams_and_keeps_lengths(grid):
    gm = pm.garment_mesh(skirt_tube(), 2.0)
    assert P.panel_parts(gm) == ["torso", "torso"]
    w = PW.prewrap(gm, grid=grid, cfg=P.WrapConfig(lift=False, shoulders=False, ellipse=False))
    assert seam_gaps(gm, gm.x0).max() > 40
    assert seam_gaps(w, w.x0).max() < 2.0  # the two halves meet at the sides
    e = gm.edges()
    ratio = np.linalg.norm(w.x0[e[:, 0]] - w.x0[e[:, 1]], axis=1) / np.linalg.norm(
        gm.x0[e[:, 0]] - gm.x0[e[:, 1]], axis=1)
    assert np.median(ratio) == pytest.approx(1.0, abs=0.01)  # arc length kept ...
    # ... up to the radius steps between 2 cm height bins
    assert np.percentile(ratio, 1) > 0.85 and np.percentile(ratio, 99) < 1.25
    # girth 140 cm (looser than the hips) -> radius 140 / 2 pi around the torso axis, outside the body
    r = np.hypot(w.x0[:, 0], w.x0[:, 2] - P.BodySections(grid).at("zc", w.x0[:, 1]))
    assert np.median(r) == pytest.approx(140 / (2 * np.pi), rel=0.08)
    assert (grid.query(w.x0, with_grad=False) > 0).mean() > 0.95


def test_many_panel_skirt_laid_out_all_around_closes(grid):
    """GarmentCode's many-panel skirts place panel i facing the angle 360 i / n about Y (not
    front/back): each keeps its direction, neighbours meet, nothing starts inside the body."""
    n, w, h, R = 8, 16.0, 40.0, 40.0
    panels = {}
    for i in range(n):
        a = 2 * np.pi * i / n
        # the panel's local x runs along its lateral direction (cos a, 0, -sin a); centred on its normal
        T = np.array([R * np.sin(a), 60.0, R * np.cos(a)]) - (w / 2) * np.array([np.cos(a), 0.0, -np.sin(a)])
        panels[f"skirt_panel_{i}"] = rect(f"skirt_panel_{i}", w, h, T=T, R=(0, np.degrees(a), 0))
    stitches = [Stitch((f"skirt_panel_{i}", 1), (f"skirt_panel_{(i + 1) % n}", 3)) for i in range(n)]
    gm = pm.garment_mesh(Pattern("many", panels, stitches), 2.0)
    assert seam_gaps(gm, gm.x0).min() > 10  # laid out 40 cm from the axis
    wr = PW.prewrap(gm, grid=grid, cfg=P.WrapConfig(lift=False, shoulders=False))
    assert seam_gaps(wr, wr.x0).max() < 3.0
    assert (grid.query(wr.x0, with_grad=False) > 0).all()
    for i in range(n):  # each panel still faces its own direction
        c = wr.x0[gm.panel_of_vertex == i].mean(0)
        a = 2 * np.pi * i / n
        facing = np.dot([c[0], c[2] - P.BodySections(grid).at("zc", c[1:2])[0]], [np.sin(a), np.cos(a)])
        assert facing > 0.9 * np.hypot(c[0], c[2])


def test_ellipse_wrap_follows_the_body_section(grid):
    """The default wrap goes around an ellipse fitted to the torso section (wider than deep),
    scaled to the girth: arc length kept, seams met, and the cloth starts outside the body."""
    gm = pm.garment_mesh(skirt_tube(w=60.0), 2.0)  # girth 120 cm (looser than the hips + margin)
    w = PW.prewrap(gm, grid=grid, cfg=P.WrapConfig(lift=False, shoulders=False))
    assert seam_gaps(w, w.x0).max() < 2.0
    e = gm.edges()
    ratio = np.linalg.norm(w.x0[e[:, 0]] - w.x0[e[:, 1]], axis=1) / np.linalg.norm(
        gm.x0[e[:, 0]] - gm.x0[e[:, 1]], axis=1)
    assert np.median(ratio) == pytest.approx(1.0, abs=0.01)
    assert (grid.query(w.x0, with_grad=False) > 0).mean() > 0.99
    mid = np.abs(w.x0[:, 1] - 80.0) < 1.5
    zc = P.BodySections(grid).at("zc", w.x0[mid, 1])
    assert np.abs(w.x0[mid, 0]).max() > np.abs(w.x0[mid, 2] - zc).max() + 3.0  # wider than deep
    circle = PW.prewrap(gm, grid=grid, cfg=P.WrapConfig(lift=False, shoulders=False, ellipse=False))
    clearance = lambda g: grid.query(g.x0[mid], with_grad=False)  # noqa: E731
    assert np.ptp(clearance(w)) < 0.6 * np.ptp(clearance(circle))  # an even gap around the body, not a circle's


def test_sleeves_and_hoods_get_their_parts():
    s = rect("left_sleeve_f", 20, 15, T=(25, 125, 15), R=(0, 0, -45))
    h = rect("left_hood", 20, 25, T=(5, 150, 10))
    gm = pm.garment_mesh(Pattern("p", {"left_sleeve_f": s, "left_hood": h}, []), 3.0)
    assert P.panel_parts(gm) == ["arm_l", "flat"]


def test_weld_groups_merge_close_pairs_only():
    gm = pm.garment_mesh(skirt_tube(gap=0.0), 2.0)
    inv = weld.weld_groups(gm, gm.x0, 1.0)
    n_pairs = len(gm.seams)
    assert inv.max() + 1 == gm.n_vertices - n_pairs  # every stitched pair (coincident) merged
    far = pm.garment_mesh(skirt_tube(gap=30.0), 2.0)
    assert np.array_equal(weld.weld_groups(far, far.x0, 1.0), np.arange(far.n_vertices))
    f = inv[gm.faces]
    assert ((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])).all()


def test_welded_drape_keeps_seams_shut_and_returns_every_vertex():
    gm = pm.garment_mesh(skirt_tube(gap=6.0), 2.0)
    r = cloth.ClothSolver(gm, FAR, config.DrapeConfig(gravity=0.0, max_frames=120, weld_distance=1.5)).run()
    assert r.x.shape == gm.x0.shape and np.isfinite(r.x).all()
    assert r.seam_gap_max < 1e-9  # closed, then welded: exactly shut
    assert not r.diverged


def test_sleeves_are_wrapped_around_the_arm_itself(grid):
    """GarmentCode lays sleeves in a plane that the A-pose arm points out of (~7 degrees); the
    wrapped sleeve is turned onto the arm's axis, so its cross-sections are centred on it."""
    from sewnb.garments import generate_garment

    body = B.load_body()
    sh, wr = P.arm_chain(body)[0], P.arm_chain(body)[2]
    e = (wr - sh) / np.linalg.norm(wr - sh)
    for seed in range(40):
        pat = generate_garment("top", rng=np.random.default_rng(seed))
        gm = pm.garment_mesh(pat, 2.0)
        arm = np.array(P.panel_parts(gm))[gm.panel_of_vertex] == "arm_l"
        if arm.any() and ((gm.x0[arm] - sh) @ e).max() > 30:
            break
    else:
        pytest.skip("no long-sleeved top among the seeds")
    x = PW.prewrap(gm, body, grid, P.WrapConfig(armhole_bend=0.0)).x0[arm]  # the wrap itself, not bent onto the armhole
    s = (x - sh) @ e
    for lo in (15.0, 25.0):
        sec = x[(s > lo) & (s < lo + 5)]
        r = sec - sh
        r = np.linalg.norm(r - (r @ e)[:, None] * e, axis=1)
        assert r.max() - r.min() < 1.0, lo  # coaxial with the arm (unturned: 4.4 and 6.8 cm spread, partly inside it)


def test_fit_along_axis_recovers_a_turn_and_slide_about_the_axis():
    rng = np.random.default_rng(3)
    origin, e = np.array([18.0, 134.0, -3.0]), np.array([0.6, -0.8, 0.0])
    p = origin + rng.normal(0, 6, (40, 3))
    K = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    phi = 0.4
    R = np.eye(3) + np.sin(phi) * K + (1 - np.cos(phi)) * K @ K
    q = origin + (p - origin) @ R.T + 3.5 * e
    R2, t = PW.fit_along_axis(p, q, origin, e)
    assert t == pytest.approx(3.5) and np.allclose(R2, R)
    # noise: still the least-squares motion (no nearby turn or slide does better)
    qn = q + rng.normal(0, 0.5, q.shape)
    R3, t3 = PW.fit_along_axis(p, qn, origin, e)
    best = ((origin + (p - origin) @ R3.T + t3 * e - qn) ** 2).sum()
    for dphi, dt in ((0.02, 0), (-0.02, 0), (0, 0.1), (0, -0.1)):
        Rd = R3 @ (np.eye(3) + np.sin(dphi) * K + (1 - np.cos(dphi)) * K @ K)
        assert ((origin + (p - origin) @ Rd.T + (t3 + dt) * e - qn) ** 2).sum() > best


def test_sleeve_halves_are_centred_on_the_arm(grid):
    """A real GarmentCode sleeve (rand_0VETSMXGD4) lies with its top seam on the arm's line:
    wrapped as placed, front and back halves both went under the arm and crossed (706 cloth
    edges through a triangle); centred on the axis first, each covers its own side (26 left,
    where the two halves meet at the cap)."""
    from sewnb.core.config import shared_data_dir
    from sewnb.pattern import load_pattern
    from sewnb.sim.dsr import self_intersections

    d = shared_data_dir()
    f = None if d is None else d / "gcd_samples" / "rand_0VETSMXGD4" / "rand_0VETSMXGD4_specification.json"
    if f is None or not f.exists():
        pytest.skip("shared/data is absent")
    pat = load_pattern(f)
    keep = ("left_sleeve_f", "left_sleeve_b")
    sub = Pattern("sleeve", {k: pat.panels[k] for k in keep},
                  [s for s in pat.stitches if s.a[0] in keep and s.b[0] in keep])
    gm = pm.garment_mesh(sub, 2.0)
    body = B.load_body()
    sh = P.arm_chain(body)[0]
    front = gm.panel_of_vertex == gm.panel_names.index("left_sleeve_f")
    counts = {}
    for centre in (True, False):
        x = PW.prewrap(gm, body, grid, P.WrapConfig(centre_sleeves=centre, armhole_fit=False)).x0
        counts[centre] = self_intersections(x, gm.faces)
        if centre:
            assert np.median(x[front, 2]) > sh[2] + 2.0 > sh[2] - 2.0 > np.median(x[~front, 2])
    assert counts[False] > 500 and counts[True] < 50, counts


def test_a_cuff_smaller_than_the_arm_is_stretched_round_it(grid):
    """The cuffs of rand_C9UX1TVDVP (23 cm round) are shorter than the wrap's perimeter about the
    arm (girth + margin, ~40 cm): wrapped at arc length, their side seams start open across the arm
    (7.5 cm; the closing then dragged them through it: 5x stretched edges, 21 crossing edges); with
    ``fill_tight`` they go all round, stretched evenly by at most that factor."""
    from sewnb.core.config import shared_data_dir
    from sewnb.pattern import load_pattern

    d = shared_data_dir()
    f = None if d is None else d / "gcd_samples" / "rand_C9UX1TVDVP" / "rand_C9UX1TVDVP_specification.json"
    if f is None or not f.exists():
        pytest.skip("shared/data is absent")
    pat = load_pattern(f)
    keep = ("left_sleeve_f", "left_sleeve_b", "sl_left_cuff_f", "sl_left_cuff_b")
    sub = Pattern("sleeve", {k: pat.panels[k] for k in keep},
                  [s for s in pat.stitches if s.a[0] in keep and s.b[0] in keep])
    gm = pm.garment_mesh(sub, 2.0)
    cuff = np.isin(gm.panel_of_vertex, [gm.panel_names.index(k) for k in keep[2:]])
    rows = cuff[gm.seams[:, 0]] & cuff[gm.seams[:, 1]] & cuff[gm.seams[:, 2]]  # the cuff's own side seams
    e = gm.edges()
    rest = np.linalg.norm(gm.rest2d[e[:, 0]] - gm.rest2d[e[:, 1]], axis=1)
    gaps, stretch = {}, {}
    for fill in (0.0, 1.6):
        x = PW.prewrap(gm, B.load_body(), grid, P.WrapConfig(fill_tight=fill)).x0
        gaps[fill] = seam_gaps(gm, x)[rows].max()
        stretch[fill] = (np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) / rest)[cuff[e[:, 0]]].max()
    assert rows.any() and gaps[0.0] > 6.0 and gaps[1.6] < 0.4 * gaps[0.0], gaps  # 7.5 -> 2.5 cm (the fill is capped)
    assert stretch[1.6] < 1.6 * 1.25, stretch  # the fill factor, plus the wrap's own distortion


def test_shoulder_bend_keeps_a_low_hinged_back_bodice_outside_the_body(grid, monkeypatch):
    """A GCD dress whose back bodice the shoulder bend hinged low: its quarter ellipse ran into
    the upper back (240 vertices more than 1.5 cm inside the body); ``_clear_along`` moves bent
    vertices out along the panel's side, so none starts deeper than the grid's interpolation."""
    from sewnb.core.config import shared_data_dir
    from sewnb.pattern import load_pattern

    d = shared_data_dir()
    if d is None:
        pytest.skip("shared/data is absent: no real GarmentCode patterns")
    spec = d / "gcd_samples" / "rand_IKHE8XBEA5" / "rand_IKHE8XBEA5_specification.json"
    gm = pm.garment_mesh(load_pattern(spec), 2.0)
    body = B.load_body()
    back = np.isin(gm.panel_of_vertex, [gm.panel_names.index(n) for n in ("left_btorso", "right_btorso")])
    x = PW.prewrap(gm, body, grid).x0
    assert (grid.query(x[back], with_grad=False) > -0.5).all()
    monkeypatch.setattr(PW, "_clear_along", lambda p, *a, **k: p)  # the bend alone
    x = PW.prewrap(gm, body, grid).x0
    assert (grid.query(x[back], with_grad=False) < -1.5).sum() > 100


def test_armhole_bend_moves_the_ring_onto_its_partners_fading_along_the_arm():
    from types import SimpleNamespace

    origin, e = np.zeros(3), np.array([1.0, 0.0, 0.0])
    th = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    ring = np.stack([np.zeros_like(th), 6 * np.cos(th), 6 * np.sin(th)], 1)        # the sleeve's armhole
    gap = np.stack([-2.0 - np.cos(th), 0.5 * np.sin(th), np.zeros_like(th)], 1)     # to the bodice's
    behind = [ring + s * e for s in (4.0, 8.0, 20.0)]                                 # the sleeve further out
    x = np.concatenate([ring, *behind, ring + gap])
    n = len(th)
    m = np.zeros(len(x), bool)
    m[: 4 * n] = True
    idx = np.arange(n)
    gm = SimpleNamespace(seams=np.stack([idx, 4 * n + idx, 4 * n + idx], 1), seam_t=np.zeros(n))
    y = PW._bend_onto_partners(gm, x, m, origin, e, length=8.0)
    assert np.allclose(y[:n], ring + gap)                      # the armhole lands on the bodice's
    assert np.allclose(y[n:2 * n], behind[0] + 0.5 * gap)      # half-way at length / 2
    assert np.allclose(y[2 * n:], x[2 * n:m.sum()])            # untouched from ``length`` on

"""Set-generation metrics of sewnb.flow.metrics: garment distance, raster IoU, COV / MMD / 1-NNA,
novelty, total variation, family by nearest neighbour, pattern validity."""
import numpy as np
import pytest

from sewnb.flow import metrics as FM
from sewnb.garments import sample_garment
from sewnb.pattern import Edge, Panel, Pattern
from sewnb.pattern.metrics import polygon_iou


def garments(seeds):
    return [sample_garment(np.random.default_rng(s))[0] for s in seeds]


def shifted(pattern, dx=0.0, dy=0.0, dz=0.0):
    out = pattern.copy()
    for panel in out.panels.values():
        panel.translation = panel.translation + np.array([dx, dy, dz])
    return out


def unnamed(pattern):
    """The pattern as a decoder returns it: panels named p0, p1, … and no stitches."""
    panels = {}
    for k, panel in enumerate(pattern.panels.values()):
        p = panel.copy()
        p.name = f"p{k}"
        panels[p.name] = p
    return Pattern(pattern.name, panels)


def box_panel(name, w=40.0, h=60.0, translation=(0.0, 100.0, 15.0)):
    v = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    return Panel(name, v, [Edge(i, (i + 1) % 4) for i in range(4)], translation=translation)


@pytest.fixture(scope="module")
def multi_panel():
    """A few generated garments with at least four panels (tops, dresses, pants)."""
    out = [g for g in garments(range(40)) if g.n_panels >= 4]
    assert len(out) >= 3
    return out


# ------------------------------------------------------------------------------ garment distance
def test_distance_to_itself_is_zero_and_symmetric(multi_panel):
    a, b = multi_panel[0], multi_panel[1]
    assert FM.garment_distance(a, a) == 0.0
    assert FM.garment_distance(a, a.copy()) == 0.0
    assert FM.garment_distance(a, b) == pytest.approx(FM.garment_distance(b, a), abs=1e-12)
    assert 0.0 < FM.garment_distance(a, b) <= 1.0
    d_self = FM.distance_matrix(multi_panel)  # the upper triangle only, mirrored
    np.testing.assert_allclose(d_self, d_self.T)
    np.testing.assert_allclose(d_self, FM.distance_matrix(multi_panel, multi_panel), atol=1e-12)
    assert np.all(np.diag(d_self) == 0.0)


def test_distance_does_not_depend_on_a_panels_local_origin(multi_panel):
    """Moving a panel's vertices by v and its translation by −R·v leaves the garment unchanged."""
    a = multi_panel[0]
    b = a.copy()
    panel = next(iter(b.panels.values()))
    v = np.array([7.0, -3.0])
    panel.vertices = panel.vertices + v
    panel.translation = panel.translation - panel.rotation_matrix()[:, :2] @ v
    assert FM.garment_distance(a, b) == pytest.approx(0.0, abs=1e-9)


def test_a_translated_panel_increases_the_distance(multi_panel):
    a = multi_panel[0]
    n = a.n_panels
    d = []
    for dx in (10.0, 30.0):
        b = a.copy()
        panel = next(iter(b.panels.values()))
        panel.translation = panel.translation + np.array([dx, 0.0, 0.0])
        d.append(FM.garment_distance(a, b))
        # matching the moved panel to itself costs w_t * dx / 50 / (1 + w_t); no matching costs more
        bound = FM.W_TRANSLATION * dx / FM.TRANSLATION_SCALE_CM / (1 + FM.W_TRANSLATION) / n
        assert 0.0 < d[-1] <= bound + 1e-12
    assert d[1] > d[0]
    # with the translation term off, the moved panel costs nothing
    assert FM.garment_distance(a, b, w_t=0.0) == pytest.approx(0.0, abs=1e-12)


def test_a_missing_panel_adds_the_unmatched_cost(multi_panel):
    a = multi_panel[0]
    n = a.n_panels
    b = a.copy()
    del b.panels[next(iter(b.panels))]
    assert FM.garment_distance(a, b) == pytest.approx(1.0 / n)
    assert FM.garment_distance(b, a, unmatched_cost=0.5) == pytest.approx(0.5 / n)
    empty = Pattern("empty")
    assert FM.garment_distance(a, empty) == 1.0
    assert FM.garment_distance(empty, empty) == 0.0


def test_rotation_term_sees_a_turned_panel(multi_panel):
    a = multi_panel[0]
    b = a.copy()
    panel = next(iter(b.panels.values()))
    panel.rotation = panel.rotation + np.array([0.0, 40.0, 0.0])
    assert FM.garment_distance(a, b, w_t=0.0) == pytest.approx(0.0, abs=1e-12)  # off by default
    assert FM.garment_distance(a, b, w_t=0.0, w_r=0.5) > 0.0


# ---------------------------------------------------------------------------------- raster IoU
def test_rasteriser_matches_matplotlib_point_in_polygon(multi_panel):
    from matplotlib.path import Path

    size = 64
    c = FM.MASK_EXTENT_CM / size
    outlines, _, _ = FM._outlines(multi_panel, FM.OUTLINE_SPACING_CM)
    masks = FM._rasterise(outlines, size, c)
    g = (np.arange(size) + 0.5 - size / 2) * c
    x, y = np.meshgrid(g, g)
    centres = np.stack([x.ravel(), y.ravel()], axis=1)
    expected = np.array([Path(o).contains_points(centres) for o in outlines])
    assert (masks != expected).sum() <= 1e-4 * expected.size  # a pixel centre on an outline may differ


def test_windowed_iou_product_equals_the_full_product():
    masks, _ = FM.panel_masks(garments(range(30)))
    m = masks.astype(np.float64)
    inter = m @ m.T
    area = m.sum(1)
    full = inter / (area[:, None] + area[None] - inter)
    np.testing.assert_allclose(FM.panel_iou_matrix(masks), full, atol=1e-6)
    other, _ = FM.panel_masks(garments(range(100, 110)))
    o = other.astype(np.float64)
    inter = m @ o.T
    np.testing.assert_allclose(FM.panel_iou_matrix(masks, other),
                               inter / (area[:, None] + o.sum(1)[None] - inter), atol=1e-6)


def test_raster_iou_is_close_to_shapely_iou():
    """50 random pairs of generated panels, each centred on its bounding box, at the default 128 px
    of 1.875 cm: the mean |raster − shapely| IoU is under 0.03 (about 0.014 measured) and none is
    off by more than 0.1. Thin strips (waistbands, cuffs under 8 cm) carry most of the error."""
    pats = garments(range(1000, 1060))
    masks, index = FM.panel_masks(pats)
    assert masks.shape[1] == FM.MASK_SIZE ** 2 and len(index) == len(masks)
    outlines, _, index2 = FM._outlines(pats, FM.OUTLINE_SPACING_CM)
    assert index2 == index
    iou = FM.panel_iou_matrix(masks)
    pairs = np.random.default_rng(0).integers(0, len(masks), (50, 2))
    exact = np.array([polygon_iou(outlines[a], outlines[b]) for a, b in pairs])
    err = np.abs(iou[pairs[:, 0], pairs[:, 1]] - exact)
    assert err.mean() < 0.03
    assert err.max() < 0.1
    assert np.allclose(np.diag(iou), 1.0)


# --------------------------------------------------------------------------------- set metrics
def test_set_metrics_when_samples_copy_the_reference():
    """S = R as copies of distinct garments: every sample's nearest reference garment is its copy
    (COV 1, MMD 0), and every garment's nearest *other* garment of S ∪ R is its copy, with the other
    label, so the leave-one-out 1-NN classifier is always wrong: 1-NNA = 0 %, not 50 %."""
    ref = garments(range(30))
    d_rr = FM.distance_matrix(ref)
    assert d_rr[~np.eye(len(ref), dtype=bool)].min() > 0  # the garments are distinct
    m = FM.generation_metrics([g.copy() for g in ref], ref)
    assert m["cov"] == 1.0
    assert m["mmd"] == 0.0
    assert m["one_nna"] == 0.0


def test_one_nna_is_near_half_for_two_draws_of_one_distribution():
    m = FM.generation_metrics(garments(range(40)), garments(range(5000, 5040)))
    assert 0.35 <= m["one_nna"] <= 0.75  # 0.575 measured
    assert 0.0 < m["cov"] < 1.0 and m["mmd"] > 0.0


def test_one_nna_is_near_one_when_the_sets_are_apart():
    ref = [shifted(g, dx=80.0) for g in garments(range(5000, 5040))]
    m = FM.generation_metrics(garments(range(40)), ref)
    assert m["one_nna"] >= 0.9  # 0.975 measured


def test_set_metrics_on_hand_made_distances():
    d_sr = np.array([[0.1, 0.9, 0.8], [0.2, 0.7, 0.9]])  # both samples nearest to reference 0
    assert FM.coverage(d_sr) == pytest.approx(1 / 3)
    assert FM.mmd(d_sr) == pytest.approx((0.1 + 0.7 + 0.8) / 3)
    d_ss = np.array([[0.0, 0.5], [0.5, 0.0]])
    d_rr = np.array([[0.0, 0.3, 0.3], [0.3, 0.0, 0.1], [0.3, 0.1, 0.0]])
    # s0: same 0.5 vs other 0.1 wrong; s1: 0.5 vs 0.2 wrong; r0: 0.3 vs 0.1 wrong;
    # r1: 0.1 vs 0.7 right; r2: 0.1 vs 0.8 right
    assert FM.one_nna(d_ss, d_rr, d_sr) == pytest.approx(2 / 5)
    tie = np.array([[0.0, 0.2], [0.2, 0.0]])
    assert FM.one_nna(tie, tie, np.full((2, 2), 0.2)) == 0.5  # a tie counts one half


def test_novelty_of_copies_and_of_moved_garments():
    train = garments(range(20))
    share, dist = FM.novelty([g.copy() for g in train[:5]], train, threshold=0.05)
    assert share == 0.0 and dist.shape == (5,) and np.all(dist == 0.0)
    share, dist = FM.novelty([shifted(g, dz=80.0) for g in train[:5]], train, threshold=0.05)
    assert share == 1.0 and np.all(dist > 0.05)


# ------------------------------------------------------------------------------- distributions
def test_total_variation():
    assert FM.total_variation(["dress", "top", "top"], ["top", "dress", "top"]) == 0.0
    assert FM.total_variation([3, 3, 5], [3, 5, 3, 5, 3, 3]) == pytest.approx(0.0)
    assert FM.total_variation(["dress"], ["top", "skirt"]) == 1.0
    assert FM.total_variation(["a", "a", "b"], ["a", "b", "b"]) == pytest.approx(1 / 3)
    assert FM.total_variation({"a": 2, "b": 2}, ["a", "c"]) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        FM.total_variation([], ["a"])


def test_family_by_nearest_labels_unnamed_copies():
    rng_seeds = range(60)
    samples = [sample_garment(np.random.default_rng(s)) for s in rng_seeds]
    ref = [p for p, _, _ in samples]
    families = [d["meta"]["family"] for _, d, _ in samples]
    assert len(set(families)) >= 4
    queries = [unnamed(g) for g in ref[:25]]
    assert FM.family_by_nearest(queries, ref, families) == families[:25]
    with pytest.raises(ValueError):
        FM.family_by_nearest(queries, ref, families[:3])


# ----------------------------------------------------------------------------------- validity
def test_generated_garments_are_valid():
    for g in garments(range(20)):
        ok, reasons = FM.pattern_validity(g)
        assert ok, reasons


def test_validity_flags_a_self_intersecting_panel():
    bow = Panel("bow", [[0, 0], [40, 40], [40, 0], [0, 20]], [Edge(i, (i + 1) % 4) for i in range(4)],
                translation=(0.0, 100.0, -15.0))
    ok, reasons = FM.pattern_validity(Pattern("g", {"front": box_panel("front"), "bow": bow}))
    assert not ok
    assert any(r.startswith("bow: self_intersection") for r in reasons)


def test_validity_flags_a_one_panel_garment():
    ok, reasons = FM.pattern_validity(Pattern("g", {"front": box_panel("front")}))
    assert not ok and len(reasons) == 1 and reasons[0].startswith("too_few_panels")
    assert FM.pattern_validity(Pattern("g", {"front": box_panel("front")}), min_panels=1)[0]


def test_validity_flags_a_panel_placed_5_m_away():
    far = box_panel("far", translation=(500.0, 100.0, 0.0))
    ok, reasons = FM.pattern_validity(Pattern("g", {"front": box_panel("front"), "far": far}))
    assert not ok and len(reasons) == 1 and reasons[0].startswith("far: outside_body_box")
    # the box is an argument
    assert FM.pattern_validity(Pattern("g", {"front": box_panel("front"), "far": far}),
                               body_box=((-600, 600), (-10, 200), (-100, 100)))[0]


def test_validity_flags_a_two_edge_panel():
    lens = Panel("lens", [[0, 0], [30, 0]], [Edge(0, 1, "circle", (20.0, False, True)),
                                             Edge(1, 0, "circle", (20.0, False, True))],
                 translation=(0.0, 100.0, -15.0))
    ok, reasons = FM.pattern_validity(Pattern("g", {"front": box_panel("front"), "lens": lens}))
    assert not ok and any(r.startswith("lens: too_few_edges") for r in reasons)

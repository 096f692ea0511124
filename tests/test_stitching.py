"""Stitch prediction: 3D edge samples, the geometric baseline on generated garments, the stitch
metrics, and flattening many-to-one matches by splitting edges."""
import numpy as np
import pytest

from sewnb.garments import sample_garment
from sewnb.pattern import Edge, Panel, Pattern, Stitch
from sewnb.pattern import geometry as G
from sewnb.pattern.validate import validate_pattern
from sewnb.stitching import (
    HeuristicConfig,
    edge_set,
    flatten_match,
    mean_stitch_scores,
    predict_stitches,
    split_edge,
    stitch_scores,
)
from sewnb.stitching.flatten import find_many_to_one

# Measured F1 of the default baseline on these 20 garments: 0.821 (precision 0.836, recall
# 0.809); 3D proximity alone: 0.434.
F1_BOUND = 0.78


@pytest.fixture(scope="module")
def garments():
    return [sample_garment(np.random.default_rng([2026, i]))[0] for i in range(20)]


@pytest.fixture(scope="module")
def predicted(garments):
    import sewnb

    sewnb.setup(0, verbose=False)  # flushes denormals: the body's smooth-union SDF is ~10x faster
    return [predict_stitches(p) for p in garments]


# ---------------------------------------------------------------- the baseline
def test_heuristic_f1_on_generated_garments(garments, predicted):
    m = mean_stitch_scores([stitch_scores(q, p) for q, p in zip(predicted, garments)])
    assert m["garments"] == 20
    assert m["f1"] > F1_BOUND, m
    assert m["orientation"] > 0.95, m  # right_wrong of the correct pairs
    plain = HeuristicConfig(layers=False, w_gap=0, w_end=0, w_length=0, use_body=False, threshold=10)
    m3 = mean_stitch_scores([stitch_scores(predict_stitches(p, plain), p) for p in garments])
    assert m3["f1"] < m["f1"] - 0.2, (m3, m)  # 3D proximity alone misses the side seams


def test_predicted_patterns_are_valid(garments, predicted):
    for p, q in zip(garments, predicted):
        assert validate_pattern(q) == [], q.name
        sides = [s for st in q.stitches for s in st.sides]
        assert len(sides) == len(set(sides))  # no edge in two stitches
        assert all(0 <= e < q.panels[n].n_edges for n, e in sides)
        assert q.panels.keys() == p.panels.keys()
        assert all(np.array_equal(q.panels[n].vertices, p.panels[n].vertices) for n in p.panels)


def test_side_seams_are_found_across_the_layer_gap():
    """A plain front/back skirt: the side seams are 45 cm apart in depth, the hems coincide in
    the frontal plane; the layers and the body tell them apart."""
    p, d, _ = next(g for g in (sample_garment(np.random.default_rng([2026, i])) for i in range(50))
                   if g[1]["meta"]["family"] == "skirt" and g[0].n_panels == 2)
    q = predict_stitches(p)
    s = stitch_scores(q, p)
    assert s["recall"] == 1.0 and s["precision"] == 1.0, (q.stitches, p.stitches)


def test_same_panel_pairs_are_darts_only():
    # a 7-edge panel whose edges 1, 2 form a 20° dart (tip at (5, 6)) and whose edges 4, 5 meet
    # at 90°
    half = np.tan(np.radians(10)) * 6.0
    v = np.array([[0, 0], [5 - half, 0], [5, 6], [5 + half, 0], [10, 0], [10, 10], [0, 10]])
    panel = Panel("p", v, [Edge(i, (i + 1) % len(v)) for i in range(len(v))])
    from sewnb.stitching.heuristic import allowed_pairs

    ok = allowed_pairs(edge_set(Pattern("x", {"p": panel})))
    assert ok[1, 2] and not ok[4, 5] and not ok[0, 3]


# ---------------------------------------------------------------- edge samples
def test_edge_set_points_lie_on_the_placed_outline():
    quad = Edge(1, 2, "quadratic", ((0.5, 0.3),))
    panel = Panel("a", [[0, 0], [10, 0], [10, 8], [0, 8]], [Edge(0, 1), quad, Edge(2, 3), Edge(3, 0)],
                  translation=[1.0, 2.0, 3.0], rotation=[0.0, 90.0, 0.0])
    es = edge_set(Pattern("x", {"a": panel}), n=5)
    assert es.keys == [("a", i) for i in range(4)] and es.points.shape == (4, 5, 3)
    # by hand: Ry(90°) maps [x, y, 0] to [0, y, -x]; edge 0 runs (0, 0) -> (10, 0)
    want = np.array([[1.0, 2.0, 3.0 - x] for x in (0.0, 2.5, 5.0, 7.5, 10.0)])
    assert np.allclose(es.points[0], want)
    assert np.allclose(es.lengths, panel.edge_lengths())
    assert np.allclose(es.normals[0], [1.0, 0.0, 0.0], atol=1e-12)
    # the curved edge: on the curve, uniform in arc length
    dense = panel.to_world(panel.edge_points(1, np.linspace(0, 1, 4001)))
    d = np.linalg.norm(es.points[1][:, None] - dense[None], axis=-1).min(1)
    assert d.max() < 0.01
    steps = np.linalg.norm(np.diff(es.points[1], axis=0), axis=1)
    assert steps.max() - steps.min() < 0.02 * steps.mean()
    assert es.adjacent()[0, 1] and es.adjacent()[0, 3] and not es.adjacent()[0, 2]


# ---------------------------------------------------------------- metrics
def _square_pattern():
    panels = {n: Panel(n, [[0, 0], [1, 0], [1, 1], [0, 1]], [Edge(i, (i + 1) % 4) for i in range(4)])
              for n in ("a", "b", "c")}
    true = [Stitch(("a", 0), ("b", 2)), Stitch(("a", 1), ("c", 3)), Stitch(("b", 1), ("c", 0), True)]
    return Pattern("t", panels, true)


def test_metrics_perfect_swapped_and_wrong():
    p = _square_pattern()
    s = stitch_scores(p, p)
    assert (s["precision"], s["recall"], s["f1"], s["orientation"]) == (1.0, 1.0, 1.0, 1.0)
    swapped = [Stitch(st.b, st.a, st.right_wrong) for st in p.stitches]
    assert stitch_scores(swapped, p)["f1"] == 1.0
    wrong = p.stitches[:2] + [Stitch(("b", 3), ("c", 1))]
    s = stitch_scores(wrong, p)
    assert s["precision"] == pytest.approx(2 / 3) and s["recall"] == pytest.approx(2 / 3)
    extra = p.stitches + [Stitch(("a", 2), ("b", 0))]
    s = stitch_scores(extra, p)
    assert s["precision"] == pytest.approx(3 / 4) and s["recall"] == 1.0
    flipped = p.stitches[:2] + [Stitch(("b", 1), ("c", 0), False)]
    assert stitch_scores(flipped, p)["orientation"] == pytest.approx(2 / 3)
    assert stitch_scores([], p)["f1"] == 0.0
    m = mean_stitch_scores([stitch_scores(p, p), stitch_scores(wrong, p)])
    assert m["garments"] == 2 and m["f1"] == pytest.approx((1 + 2 / 3) / 2)


def test_metrics_edge_map():
    p = _square_pattern()
    # predicted edges named differently, mapped onto the true ones; an unmapped edge is wrong
    pred = [Stitch(("A", 5), ("B", 7)), Stitch(("A", 6), ("C", 9)), Stitch(("B", 8), ("X", 0))]
    emap = {("A", 5): ("a", 0), ("B", 7): ("b", 2), ("A", 6): ("a", 1), ("C", 9): ("c", 3), ("B", 8): ("b", 1)}
    s = stitch_scores(pred, p, edge_map=emap)
    assert s["n_correct"] == 2 and s["precision"] == pytest.approx(2 / 3) and s["recall"] == pytest.approx(2 / 3)
    # an edge split in two and sewn part by part: both parts are right, the true pair is hit once
    split = [Stitch(("A", 5), ("B", 7)), Stitch(("A", 4), ("B", 7)), Stitch(("A", 6), ("C", 9))]
    s = stitch_scores(split, p, edge_map={**emap, ("A", 4): ("a", 0)})
    assert s["precision"] == 1.0 and s["recall"] == pytest.approx(2 / 3) and s["n_pred_correct"] == 3


# ---------------------------------------------------------------- flattening
def _rect(name, x0, x1, y0, y1, z):
    """A front-layer rectangle (CCW): bottom, right, top (travelling -X), left."""
    return Panel(name, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]], [Edge(i, (i + 1) % 4) for i in range(4)],
                 translation=[0.0, 0.0, z])


def _waistband_case():
    """A 40 cm waistband at z = 20 over two skirt panels (15 and 25 cm wide) at z = 25."""
    wb = _rect("wb", -20, 20, 100, 105, 20.0)
    left = _rect("skirt_l", -20, -5, 40, 100, 25.0)
    right = _rect("skirt_r", -5, 20, 40, 100, 25.0)
    return Pattern("wb", {"wb": wb, "skirt_l": left, "skirt_r": right}, [Stitch(("skirt_l", 1), ("skirt_r", 3))])


def test_flatten_waistband_onto_two_skirt_panels():
    p = _waistband_case()
    q, new = flatten_match(p, ("wb", 0), [("skirt_r", 2), ("skirt_l", 2)])
    wb = q.panels["wb"]
    assert wb.n_edges == 5 and validate_pattern(q) == []
    # cut at 15 / 40 of the 40 cm bottom edge, a straight split of a straight edge
    assert np.allclose(wb.vertices[wb.edges[0].end], [-5.0, 100.0])
    assert [e.kind for e in wb.edges] == ["line"] * 5
    assert np.allclose(wb.edge_lengths()[:2], [15.0, 25.0])
    assert {(st.a, st.b) for st in new} == {(("wb", 0), ("skirt_l", 2)), (("wb", 1), ("skirt_r", 2))}
    assert not any(st.right_wrong for st in new)  # the parts run +X, the skirt tops -X
    # sewn points meet in the frontal plane (the 5 cm depth gap is the placement's)
    pts = q.stitch_points(7)[[q.stitches.index(st) for st in new]]
    assert np.allclose(pts[..., 0, :2], pts[..., 1, :2], atol=1e-9)
    # the older stitch is kept, and later edges of the cut panel were renumbered
    assert Stitch(("skirt_l", 1), ("skirt_r", 3)) in q.stitches
    assert q.panels["wb"].edges[4].end == 0


def test_predict_with_flatten_finds_the_many_to_one_match():
    p = _waistband_case()
    p.stitches = []
    (key, partners), = find_many_to_one(p)
    assert key == ("wb", 0) and sorted(partners) == [("skirt_l", 2), ("skirt_r", 2)]
    q = predict_stitches(p, flatten=True)
    assert validate_pattern(q) == []
    pairs = {frozenset((st.a, st.b)) for st in q.stitches}
    assert frozenset({("wb", 0), ("skirt_l", 2)}) in pairs and frozenset({("wb", 1), ("skirt_r", 2)}) in pairs
    assert frozenset({("skirt_l", 1), ("skirt_r", 3)}) in pairs


@pytest.mark.parametrize("edge", [Edge(0, 1, "quadratic", ((0.3, 0.4),)),
                                  Edge(0, 1, "cubic", ((0.2, -0.3), (0.7, 0.5))),
                                  Edge(0, 1, "circle", (7.0, False, True))])
def test_split_keeps_the_curve(edge):
    panel = Panel("p", [[0, 0], [10, 0], [5, -8]], [edge, Edge(1, 2), Edge(2, 0)])
    p = Pattern("x", {"p": panel}, [Stitch(("p", 1), ("p", 2))])
    q, parts = split_edge(p, ("p", 0), [0.3, 0.55])
    new = q.panels["p"]
    assert parts == [("p", 0), ("p", 1), ("p", 2)] and new.n_edges == 5
    assert all(e.kind == edge.kind for e in new.edges[:3])
    assert new.edge_lengths()[:3].sum() == pytest.approx(panel.edge_length(0), rel=1e-4)
    assert np.allclose(new.edge_lengths()[:3] / panel.edge_length(0), [0.3, 0.25, 0.45], atol=1e-3)
    dense = panel.edge_points(0, np.linspace(0, 1, 20001))
    for i in range(3):
        pts = new.edge_points(i, np.linspace(0, 1, 50))
        assert np.linalg.norm(pts[:, None] - dense[None], axis=-1).min(1).max() < 2e-3
    assert np.allclose(new.vertices[new.edges[1].start], panel.edge_at_fractions(0, [0.3])[0], atol=1e-3)
    assert q.stitches == [Stitch(("p", 3), ("p", 4))]  # renumbered past the cut
    assert G.polygon_signed_area(new.polygon()) == pytest.approx(G.polygon_signed_area(panel.polygon()), rel=1e-3)

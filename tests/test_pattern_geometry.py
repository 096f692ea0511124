"""Geometry of edges and panels: arc lengths, curvature sign conventions, areas, sampling,
self-intersection and world placement (docs/ARCHITECTURE.md §3–4)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from shapely.geometry import Polygon

from sewnb.pattern import Edge, Panel
from sewnb.pattern import geometry as G
from sewnb.pattern.examples import example_pattern

S, E = np.array([0.0, 0.0]), np.array([10.0, 0.0])


def test_circle_arc_length_matches_analytic():
    # chord 10, radius 10: the small arc spans 60 degrees, the large one 300
    small = G.curve_length("circle", [10.0, 0, 1], S, E)
    large = G.curve_length("circle", [10.0, 1, 1], S, E)
    assert small == pytest.approx(10 * np.pi / 3, rel=1e-12)
    assert large == pytest.approx(10 * 5 * np.pi / 3, rel=1e-12)
    pts = G.curve_points("circle", [10.0, 0, 1], S, E, np.linspace(0, 1, 50))
    c, r, _, _ = G.arc_center([10.0, 0, 1], S, E)
    assert np.allclose(np.linalg.norm(pts - c, axis=1), 10.0)
    assert np.allclose(pts[0], S) and np.allclose(pts[-1], E)


def test_circle_right_flag_bulges_right_of_travel_and_small_radius_scales_up():
    mid_right = G.curve_points("circle", [10.0, 0, 1], S, E, [0.5])[0]
    mid_left = G.curve_points("circle", [10.0, 0, 0], S, E, [0.5])[0]
    assert mid_right[1] < -1.0 and mid_left[1] > 1.0  # travel +x: right is -y
    # radius 2 < half chord 5: SVG scales it to 5 -> a half circle
    assert G.curve_length("circle", [2.0, 0, 1], S, E) == pytest.approx(5 * np.pi, rel=1e-12)
    assert G.curve_points("circle", [2.0, 0, 1], S, E, [0.5])[0] == pytest.approx([5.0, -5.0])


def test_quadratic_control_point_sign_and_length():
    # control = s + u d + v d_perp = (5, 2): v > 0 is left of travel (+y for +x travel)
    ctrl = G.bezier_controls("quadratic", [[0.5, 0.2]], S, E)
    assert ctrl[1] == pytest.approx([5.0, 2.0])
    assert G.curve_points("quadratic", [[0.5, 0.2]], S, E, [0.5])[0] == pytest.approx([5.0, 1.0])
    # analytic length of the parabola y = 0.4 x (1 - x/10) on [0, 10]
    x = np.linspace(0, 10, 200001)
    y = 0.4 * x * (1 - x / 10)
    ref = np.sum(np.hypot(np.diff(x), np.diff(y)))
    assert G.curve_length("quadratic", [[0.5, 0.2]], S, E) == pytest.approx(ref, rel=1e-9)


def test_cubic_length_and_relative_roundtrip():
    assert G.curve_length("cubic", [[1 / 3, 0], [2 / 3, 0]], S, E) == pytest.approx(10.0, rel=1e-12)
    params = np.array([[0.2, 0.5], [0.9, -0.4]])
    pts = G.curve_points("cubic", params, S + 3, E * 2, np.linspace(0, 1, 20001))
    ref = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert G.curve_length("cubic", params, S + 3, E * 2) == pytest.approx(ref, rel=1e-7)
    absolute = G.rel_to_abs(params, S + 3, E * 2)
    assert np.allclose(G.abs_to_rel(absolute, S + 3, E * 2), params)


def test_batched_curve_functions_match_single_calls():
    rng = np.random.default_rng(0)
    s, e = rng.normal(size=(5, 2)) * 10, rng.normal(size=(5, 2)) * 10
    params = rng.normal(size=(5, 2, 2)) * 0.3
    batch = G.curve_points("cubic", params, s, e, [0.0, 0.3, 1.0])
    lengths = G.curve_length("cubic", params, s, e)
    assert batch.shape == (5, 3, 2) and lengths.shape == (5,)
    for k in range(5):
        assert np.allclose(batch[k], G.curve_points("cubic", params[k], s[k], e[k], [0.0, 0.3, 1.0]))
        assert lengths[k] == pytest.approx(float(G.curve_length("cubic", params[k], s[k], e[k])))


def test_area_matches_shapely_and_sign_follows_loop():
    front, back = example_pattern().panels["front"], example_pattern().panels["back"]
    dense = Polygon(front.polygon(spacing=0.02)).area
    assert front.area() == pytest.approx(dense, rel=1e-5)
    assert front.signed_area() > 0 and front.is_ccw
    assert back.signed_area() == pytest.approx(-front.signed_area(), rel=1e-12) and not back.is_ccw
    square = Panel("sq", [(0, 0), (3, 0), (3, 2), (0, 2)], [Edge(0, 1), Edge(1, 2), Edge(2, 3), Edge(3, 0)])
    assert square.signed_area() == pytest.approx(6.0)
    assert square.bbox() == pytest.approx((0, 0, 3, 2))


@pytest.mark.parametrize("i", range(4))
def test_edge_sample_is_uniform_in_arc_length(i):
    front = example_pattern().panels["front"]
    pts = front.edge_sample(i, n=41)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.allclose(pts[[0, -1]], front.edge_ends(i))
    assert steps.std() / steps.mean() < 2e-3
    assert steps.sum() == pytest.approx(front.edge_length(i), rel=1e-3)
    assert len(front.edge_sample(i, spacing=2.0)) == int(np.ceil(front.edge_length(i) / 2.0)) + 1


def test_reversed_edge_is_the_same_curve():
    front = example_pattern().panels["front"]
    t = np.linspace(0, 1, 9)
    for e in front.edges:
        s, t_end = front.vertices[e.start], front.vertices[e.end]
        fwd = G.curve_points(e.kind, e.params_array(), s, t_end, t)
        r = e.reversed()
        bwd = G.curve_points(r.kind, r.params_array(), t_end, s, t)
        assert np.allclose(fwd, bwd[::-1], atol=1e-12)


def test_polygon_and_boundary_sample():
    front = example_pattern().panels["front"]
    poly = front.polygon(spacing=1.0)
    assert not np.allclose(poly[0], poly[-1])
    assert np.allclose(poly[0], front.vertices[0])
    pts, idx = front.boundary_sample(400)
    lengths = front.edge_lengths()
    assert pts.shape == (400, 2) and idx.shape == (400,)
    counts = np.bincount(idx, minlength=4)
    assert np.abs(counts - 400 * lengths / lengths.sum()).max() <= 1
    ring = Polygon(front.polygon(spacing=0.05)).exterior
    from shapely.geometry import Point

    assert max(ring.distance(Point(p)) for p in pts) < 1e-3
    a, ia = front.boundary_sample(100, rng=3)
    b, ib = front.boundary_sample(100, rng=3)
    assert np.array_equal(a, b) and np.array_equal(ia, ib)
    assert not np.allclose(a, front.boundary_sample(100, rng=4)[0])


def test_self_intersection_detects_a_bowtie_and_a_curve_crossing():
    edges = [Edge(0, 1), Edge(1, 2), Edge(2, 3), Edge(3, 0)]
    bowtie = Panel("bow", [(0, 0), (10, 10), (10, 0), (0, 10)], edges)
    assert bowtie.self_intersects()
    square = Panel("sq", [(0, 0), (10, 0), (10, 10), (0, 10)], list(edges))
    assert not square.self_intersects()
    # a quadratic bulging far to the left of its travel crosses the opposite side
    crossing = Panel("x", [(0, 0), (10, 0), (10, 10), (0, 10)],
                     [Edge(0, 1, "quadratic", ((0.5, 3.0),)), Edge(1, 2), Edge(2, 3), Edge(3, 0)])
    assert crossing.self_intersects()
    assert not example_pattern().panels["front"].self_intersects()


def test_world_placement_uses_rz_ry_rx_like_scipy():
    rng = np.random.default_rng(1)
    for _ in range(20):
        deg = rng.uniform(-180, 180, 3)
        ref = Rotation.from_euler("xyz", deg, degrees=True)
        assert np.allclose(G.euler_xyz_matrix(deg), ref.as_matrix(), atol=1e-12)
        p = Panel("p", [(0, 0), (1, 0), (0, 1)], [Edge(0, 1), Edge(1, 2), Edge(2, 0)],
                  translation=rng.normal(size=3) * 50, rotation=deg)
        x, y, z, w = ref.as_quat()
        assert G.quaternion_distance(p.quaternion(), [w, x, y, z]) < 1e-12
        assert p.quaternion()[0] >= 0
        pts = rng.normal(size=(7, 2)) * 20
        expect = ref.apply(np.c_[pts, np.zeros(7)]) + p.translation
        assert np.allclose(p.to_world(pts), expect, atol=1e-9)
    # GarmentCode: right_* panels at -x; a sleeve turned about z by the arm angle
    sleeve = Panel("s", [(0, 0), (1, 0), (0, 1)], [Edge(0, 1), Edge(1, 2), Edge(2, 0)], rotation=(0, 0, 45.48))
    assert sleeve.to_world([[1.0, 0.0]])[0] == pytest.approx([np.cos(np.radians(45.48)), np.sin(np.radians(45.48)), 0])


def test_turning_angles_see_corners_collinear_splits_and_smooth_curve_joins():
    # a unit square whose bottom edge is split in two (a collinear vertex at (0.5, 0))
    sq = Panel("sq", [[0, 0], [0.5, 0], [1, 0], [1, 1], [0, 1]], [Edge(i, (i + 1) % 5) for i in range(5)])
    np.testing.assert_allclose(sq.turning_angles(), [90, 0, 90, 90, 90], atol=1e-6)
    # two quadratics meeting at the top with mirrored controls join tangent-continuously;
    # the same pair with one control pushed away meets at a visible angle
    def lens(c2):  # controls (0, 1) and c2: collinear with the join (1, 1) when c2 = (2, 1)
        v = np.array([[0, 0], [1, 1], [2, 0]], float)
        ctrl = [G.abs_to_rel(np.array([c]), v[i], v[i + 1])[0] for i, c in enumerate([(0, 1), c2])]
        return Panel("lens", v, [Edge(0, 1, "quadratic", (tuple(ctrl[0]),)),
                                 Edge(1, 2, "quadratic", (tuple(ctrl[1]),)), Edge(2, 0)])
    a = lens((2, 1)).turning_angles()
    assert a[1] < 0.05 and a[0] > 30 and a[2] > 30  # a 1e-4 chord stands for the tangent
    assert lens((2, 1.3)).turning_angles()[1] > 5

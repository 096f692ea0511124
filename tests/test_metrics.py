"""Panel metrics in cm: IoU (shapely), boundary Chamfer, endpoint error, edge-count accuracy, Hungarian."""
import numpy as np
import pytest

from sewnb.pattern import metrics as M


def square(side=10.0, x0=0.0, y0=0.0):
    return np.array([[x0, y0], [x0 + side, y0], [x0 + side, y0 + side], [x0, y0 + side]], float)


def test_iou_of_shifted_squares():
    assert M.polygon_iou(square(), square()) == pytest.approx(1.0)
    # shifted by half a side: intersection 50, union 150
    assert M.polygon_iou(square(), square(x0=5.0)) == pytest.approx(1 / 3)
    assert M.polygon_iou(square(), square(x0=20.0)) == 0.0
    # orientation does not matter
    assert M.polygon_iou(square()[::-1], square(x0=5.0)) == pytest.approx(1 / 3)


def test_iou_repairs_a_bow_tie_instead_of_crashing():
    bow = np.array([[0, 0], [10, 10], [10, 0], [0, 10]], float)
    v = M.polygon_iou(bow, square())
    assert 0.0 < v < 1.0


def test_chamfer_of_offset_squares_and_resampling():
    assert M.boundary_chamfer(square(), square()) == pytest.approx(0.0, abs=1e-9)
    # concentric squares 10 and 12 cm: every point of either is ~1 cm from the other (corners a bit more)
    big = square(12.0, -1.0, -1.0)
    c = M.boundary_chamfer(square(), big)
    assert 1.0 <= c < 1.1
    r = M.resample_closed(square(), n=40)
    assert len(r) == 40
    assert np.allclose(np.linalg.norm(np.diff(np.vstack([r, r[:1]]), axis=0), axis=1), 1.0)


def test_endpoint_error_uses_a_one_to_one_matching():
    true = square()
    pred = true[[2, 0, 3, 1]] + np.array([0.3, 0.4])  # permuted, each 0.5 cm off
    assert M.endpoint_error(pred, true) == pytest.approx(0.5)
    # a missing endpoint does not count; an extra one far away is not matched
    assert M.endpoint_error(pred[:3], true) == pytest.approx(0.5)
    assert M.endpoint_error(np.vstack([pred, [[100, 100]]]), true) == pytest.approx(0.5)
    assert np.isnan(M.endpoint_error(np.zeros((0, 2)), true))


def test_edge_count_accuracy_and_hungarian():
    assert M.edge_count_accuracy([4, 5, 3, 4], [4, 4, 3, 4]) == pytest.approx(0.75)
    r, c = M.hungarian(np.array([[5.0, 1.0], [1.0, 5.0], [3.0, 3.0]]))
    assert sorted(zip(r.tolist(), c.tolist())) == [(0, 1), (1, 0)]


def test_match_panels_by_iou():
    true = [square(), square(x0=30.0)]
    pred = [square(x0=31.0), square(x0=1.0)]
    pairs, iou = M.match_panels(pred, true)
    assert sorted(pairs) == [(0, 1), (1, 0)]
    assert iou.shape == (2, 2) and iou[0, 1] == pytest.approx(0.9 / 1.1)


@pytest.mark.parametrize("name,family", [
    ("left_ftorso", "torso"), ("right_btorso", "torso"), ("left_sleeve_f", "sleeve"),
    ("sl_left_cuff_skirt_b", "cuff"), ("pant_r_cuff_f", "cuff"), ("pant_f_l", "pant"),
    ("wb_back", "wb"), ("skirt_panel_12", "skirt"), ("skirt_front_0", "skirt"),
    ("ins_skirt_back_3", "insert"), ("left_collar_front", "collar"), ("right_hood", "hood"), ("zzz", "other"),
])
def test_panel_family(name, family):
    assert M.panel_family(name) == family


def test_length_ratio_is_one_for_the_same_outline_and_grows_with_ripples():
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    circle = np.stack([np.cos(t), np.sin(t)], 1) * 10
    assert abs(M.outline_length(circle) - 2 * np.pi * 10) < 0.01
    assert abs(M.length_ratio(circle, circle) - 1.0) < 1e-12
    comb = circle * (1 + 0.1 * np.sin(40 * t))[:, None]  # fingers: IoU stays high, the outline doubles
    assert M.length_ratio(comb, circle) > 2.5 and M.polygon_iou(comb, circle) > 0.85

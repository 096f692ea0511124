"""canonicalize: deterministic start vertex and orientation, with stitches remapped so that the
set of sewn 3D point pairs and every placed boundary stay the same."""
import numpy as np
import pytest

from sewnb.core.config import shared_data_dir
from sewnb.pattern import Stitch, load_pattern, pattern_from_dict, pattern_to_dict
from sewnb.pattern.canonical import canonicalize, start_index
from sewnb.pattern.examples import example_pattern


def sewn_pair_distance(p, q, n=7) -> float:
    """Largest distance (cm) from a sewn 3D point pair of ``p`` to the nearest pair of ``q``
    (pairs unordered), in both directions."""
    a = p.stitch_points(n).reshape(-1, 2, 3)
    b = q.stitch_points(n).reshape(-1, 2, 3)
    same = np.abs(a[:, None] - b[None]).max(axis=(2, 3))
    swapped = np.abs(a[:, None] - b[None, :, ::-1]).max(axis=(2, 3))
    d = np.minimum(same, swapped)
    return float(max(d.min(1).max(), d.min(0).max()))


def boundary_distance(p, q) -> float:
    """Largest distance from a placed boundary point of ``p`` to ``q``'s boundary (same panel)."""
    worst = 0.0
    for name, a in p.panels.items():
        wa = a.to_world(a.polygon(spacing=0.5))
        wb = q.panels[name].to_world(q.panels[name].polygon(spacing=0.05))
        d = np.linalg.norm(wa[:, None] - wb[None], axis=-1).min(1).max()
        worst = max(worst, float(d))
    return worst


@pytest.mark.parametrize("orientation", ["keep", "ccw"])
def test_example_geometry_and_sewing_are_unchanged(orientation):
    p = example_pattern()
    c = canonicalize(p, orientation)
    assert sewn_pair_distance(p, c) < 1e-6
    assert boundary_distance(p, c) < 0.05
    for name, panel in c.panels.items():
        assert panel.edge_loop == [(i, (i + 1) % panel.n_edges) for i in range(panel.n_edges)]
        assert start_index(panel.endpoints()) == 0
        assert panel.signed_area() == pytest.approx(
            abs(p.panels[name].signed_area()) if orientation == "ccw" else p.panels[name].signed_area())
        assert sorted(panel.edge_lengths()) == pytest.approx(sorted(p.panels[name].edge_lengths()))
    rec = c.meta["canonical"]["panels"]
    assert rec["back"]["reversed"] is (orientation == "ccw") and rec["front"]["reversed"] is False
    assert c.validate() == []


def test_ccw_reversal_toggles_right_wrong_and_a_wrong_remap_is_caught():
    p = example_pattern()
    p.stitches.append(Stitch(("back", 1), ("strap", 3)))  # a reversed side without right_wrong
    c = canonicalize(p, "ccw")
    assert sewn_pair_distance(p, c) < 1e-6
    (st,) = [s for s in c.stitches if "back" in (s.a[0], s.b[0]) and "strap" in (s.a[0], s.b[0])]
    assert st.right_wrong  # back was reversed: start now meets start
    broken = c.copy()
    broken.stitches = [Stitch(s.a, s.b, not s.right_wrong) if s == st else s for s in c.stitches]
    assert sewn_pair_distance(p, broken) > 1.0  # the test can fail


def test_canonical_is_idempotent_and_independent_of_the_input_start():
    p = example_pattern()
    c1 = canonicalize(p, "ccw")
    assert pattern_to_dict(canonicalize(c1, "ccw"))["pattern"] == pattern_to_dict(c1)["pattern"]
    # rotate every loop's start and shuffle nothing else: the canonical form is the same
    d = pattern_to_dict(p)
    for panel in d["pattern"]["panels"].values():
        n = len(panel["edges"])
        panel["vertices"] = panel["vertices"][1:] + panel["vertices"][:1]
        panel["edges"] = panel["edges"][1:] + panel["edges"][:1]
        for i, e in enumerate(panel["edges"]):
            e["endpoints"] = [i, (i + 1) % n]
    for st in d["pattern"]["stitches"]:
        for side in st[:2]:
            n = len(d["pattern"]["panels"][side["panel"]]["edges"])
            side["edge"] = (side["edge"] - 1) % n
    shifted = pattern_from_dict(d)
    assert sewn_pair_distance(p, shifted) < 1e-6
    c2 = canonicalize(shifted, "ccw")
    assert pattern_to_dict(c2)["pattern"] == pattern_to_dict(c1)["pattern"]


@pytest.mark.realdata
@pytest.mark.skipif(shared_data_dir() is None, reason="real GarmentCode data (../shared/data) is absent")
@pytest.mark.parametrize("orientation", ["keep", "ccw"])
def test_real_patterns_keep_their_sewing(orientation):
    shared = shared_data_dir()
    files = sorted((shared / "gcd_samples").glob("*/*_specification.json"))[:25] + \
        sorted((shared / "garmentcode_assets").glob("*.json"))
    for f in files:
        p = load_pattern(f)
        c = canonicalize(p, orientation)
        assert sewn_pair_distance(p, c, n=5) < 1e-6, f.name
        for name, panel in c.panels.items():
            assert start_index(panel.endpoints()) == 0
            if orientation == "ccw":
                assert panel.is_ccw, (f.name, name)
            else:
                assert panel.is_ccw == p.panels[name].is_ccw
        assert c.validate() == []

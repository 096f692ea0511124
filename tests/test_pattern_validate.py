"""Validation: one test per problem kind (broken JSON built in tmp_path), each naming the file,
panel and edge; all problems are collected; fuzzing lets only SewnbError escape."""
import copy
import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sewnb.core.config import shared_data_dir
from sewnb.core.errors import PatternError, SewnbError
from sewnb.pattern import Stitch, load_pattern, pattern_to_dict, save_pattern, validate_file
from sewnb.pattern.examples import example_pattern


def spec() -> dict:
    return pattern_to_dict(example_pattern())


def write(tmp_path, d, name="x_specification.json"):
    f = tmp_path / name
    f.write_text(d if isinstance(d, str) else json.dumps(d))
    return f


def edges(d, panel="front"):
    return d["pattern"]["panels"][panel]["edges"]


def expect_load_error(tmp_path, d, kind, panel=None, edge=None):
    """load_pattern raises PatternError(kind) naming file/panel/edge; validate_file lists it."""
    f = write(tmp_path, d)
    with pytest.raises(PatternError) as e:
        load_pattern(f)
    err = e.value
    assert (err.kind, err.file, err.panel, err.edge) == (kind, str(f), panel, edge)
    assert str(f) in str(err)
    if panel is not None:
        assert f"panel {panel!r}" in str(err)
    if edge is not None:
        assert f"edge {edge}" in str(err)
    assert any((p.kind, p.panel, p.edge) == (kind, panel, edge) for p in validate_file(f))


def expect_validate_problem(tmp_path, d, kind, panel, edge=None):
    """The file loads; validate() and validate_file() report (kind, panel, edge)."""
    f = write(tmp_path, d)
    problems = load_pattern(f).validate(file=f)
    assert [(p.kind, p.panel, p.edge) for p in problems] == [(kind, panel, edge)], problems
    assert str(f) in str(problems[0])
    assert [(p.kind, p.panel, p.edge, p.file) for p in validate_file(f)] == [(kind, panel, edge, str(f))]
    with pytest.raises(PatternError) as e:
        load_pattern(f).check(file=f)
    assert e.value.kind == kind


def test_the_example_is_valid(tmp_path):
    f = write(tmp_path, spec())
    assert validate_file(f) == [] and load_pattern(f).check() is not None


def test_malformed_json(tmp_path):
    text = json.dumps(spec())[:-20]
    expect_load_error(tmp_path, text, "malformed_json")


def test_unreadable_file(tmp_path):
    with pytest.raises(PatternError) as e:
        load_pattern(tmp_path / "absent_specification.json")
    assert e.value.kind == "unreadable" and "absent_specification.json" in str(e.value)


def test_missing_key_vertices(tmp_path):
    d = spec()
    del d["pattern"]["panels"]["back"]["vertices"]
    expect_load_error(tmp_path, d, "missing_key", "back")


def test_missing_key_edge_endpoints(tmp_path):
    d = spec()
    del edges(d)[2]["endpoints"]
    expect_load_error(tmp_path, d, "missing_key", "front", 2)


def test_missing_key_pattern(tmp_path):
    expect_load_error(tmp_path, {"properties": {}}, "missing_key")


def test_bad_type_panels(tmp_path):
    d = spec()
    d["pattern"]["panels"] = [1, 2]
    expect_load_error(tmp_path, d, "bad_type")


def test_unknown_curvature(tmp_path):
    d = spec()
    edges(d)[1]["curvature"] = {"type": "spline", "params": [[0.1, 0.2]]}
    expect_load_error(tmp_path, d, "unknown_curvature", "front", 1)


def test_bad_params(tmp_path):
    d = spec()
    edges(d, "back")[3]["curvature"]["params"] = [[0.5, 0.1], [0.2, 0.3]]  # two points for a quadratic
    expect_load_error(tmp_path, d, "bad_params", "back", 3)
    d = spec()
    edges(d, "back")[1]["curvature"]["params"] = [40.0, 0]  # circle needs 3 numbers
    expect_load_error(tmp_path, d, "bad_params", "back", 1)
    p = example_pattern()  # in memory: the same kind from Pattern.validate()
    p.panels["front"].edges[0].params = ((0.5, 0.1), (0.2, 0.3))
    assert [(q.kind, q.panel, q.edge) for q in p.validate()] == [("bad_params", "front", 0)]


def test_bad_number_nan_vertex(tmp_path):
    d = spec()
    d["pattern"]["panels"]["strap"]["vertices"][2] = [float("nan"), 1.0]
    expect_load_error(tmp_path, d, "bad_number", "strap")


def test_bad_number_string(tmp_path):
    d = spec()
    edges(d)[0]["curvature"]["params"] = [["a", 0.1]]
    expect_load_error(tmp_path, d, "bad_number", "front", 0)


def test_bad_index(tmp_path):
    d = spec()
    edges(d)[3]["endpoints"] = [3, 9]
    expect_load_error(tmp_path, d, "bad_index", "front", 3)


def test_open_loop(tmp_path):
    d = spec()
    edges(d, "strap")[1]["endpoints"] = [1, 3]  # 0->1, 1->3, 2->3, 3->0: edge 1 does not reach 2
    f = write(tmp_path, d)
    with pytest.raises(PatternError) as e:
        load_pattern(f)
    assert (e.value.kind, e.value.panel, e.value.edge) == ("open_loop", "strap", 1)
    kinds = {(p.kind, p.edge) for p in validate_file(f)}
    assert ("open_loop", 1) in kinds


def test_not_a_single_loop(tmp_path):
    d = spec()
    p = d["pattern"]["panels"]["strap"]
    p["vertices"] = p["vertices"] + [[10, 0], [14, 0], [14, 5]]
    p["edges"] = p["edges"] + [{"endpoints": [4, 5]}, {"endpoints": [5, 6]}, {"endpoints": [6, 4]}]
    f = write(tmp_path, d)
    with pytest.raises(PatternError) as e:
        load_pattern(f)
    assert (e.value.kind, e.value.panel) == ("open_loop", "strap")  # edge 3 returns to 0, edge 4 starts at 4
    d = spec()
    p = d["pattern"]["panels"]["strap"]  # a figure of eight through vertex 0
    p["vertices"] = p["vertices"] + [[-4, 0], [-4, -5]]
    p["edges"] = p["edges"] + [{"endpoints": [0, 4]}, {"endpoints": [4, 5]}, {"endpoints": [5, 0]}]
    expect_load_error(tmp_path, d, "multiple_loops", "strap", 0)


def test_zero_length_edge(tmp_path):
    d = spec()
    p = d["pattern"]["panels"]["strap"]
    p["vertices"].insert(2, list(p["vertices"][1]))
    p["edges"] = [{"endpoints": [i, (i + 1) % 5]} for i in range(5)]
    expect_validate_problem(tmp_path, d, "zero_length_edge", "strap", 1)


def test_zero_area(tmp_path):
    d = spec()
    d["pattern"]["panels"]["strap"]["vertices"] = [[0, 0], [4, 0], [8, 0], [2, 0]]
    expect_validate_problem(tmp_path, d, "zero_area", "strap")


def test_self_intersection(tmp_path):
    d = spec()
    d["pattern"]["panels"]["strap"]["vertices"] = [[0, 0], [4, 30], [4, 0], [0, 20]]  # a bow tie
    expect_validate_problem(tmp_path, d, "self_intersection", "strap", 0)  # edges 0 and 2 cross
    (problem,) = validate_file(write(tmp_path, d))
    assert "crosses itself at edge 0 (edges 0, 2 cross)" in problem.message


def test_a_symmetric_bow_tie_is_self_crossing_not_zero_area(tmp_path):
    d = spec()
    d["pattern"]["panels"]["strap"]["vertices"] = [[0, 0], [4, 10], [4, 0], [0, 10]]  # lobes of equal area
    expect_validate_problem(tmp_path, d, "self_intersection", "strap", 0)


def _reference_geometry(panel) -> list[tuple]:
    """The geometric checks one panel at a time, with the Panel's own methods (the definition the
    batched checks of validate_pattern must agree with): (kind, edge) of each problem."""
    from sewnb.pattern.validate import MAX_EXTENT_CM, ZERO_AREA_CM2, ZERO_LENGTH_CM, _flat

    short = [("zero_length_edge", i) for i in range(panel.n_edges)
             if np.linalg.norm(np.subtract(*panel.edge_ends(i))) < ZERO_LENGTH_CM]
    if short:
        return short
    lengths = panel.edge_lengths()
    if not np.all(lengths < MAX_EXTENT_CM) or np.abs(panel.vertices).max() >= MAX_EXTENT_CM:
        return [("out_of_range", int(np.argmax(np.nan_to_num(lengths, nan=np.inf))))]
    if panel.area() < ZERO_AREA_CM2 and _flat(panel):
        return [("zero_area", None)]
    if panel.area() < ZERO_AREA_CM2 or panel.self_intersects():
        crossing = panel.crossing_edges()
        return [("self_intersection", crossing[0] if crossing else None)]
    return []


def _batched_matches_reference(pattern) -> int:
    """Assert that validate_pattern's geometric problems are the per-panel reference's; returns
    how many panels have one."""
    from sewnb.pattern.validate import validate_pattern

    geometric = {"zero_length_edge", "out_of_range", "zero_area", "self_intersection"}
    got = {}
    for p in validate_pattern(pattern):
        if p.kind in geometric:
            got.setdefault(p.panel, []).append((p.kind, p.edge))
    want = {n: r for n, q in pattern.panels.items() if (r := _reference_geometry(q))}
    assert got == want, pattern.name
    return len(want)


def _bent(panel, rng):
    """A copy of ``panel`` with one geometric fault or none: two vertices swapped (a bow-tie), a
    vertex moved onto the next (a zero-length edge), all flattened onto a line (zero area), blown up
    past 100 m, the curves' bulges flipped and exaggerated (curves crossing their neighbours), or
    just noise."""
    from sewnb.pattern import Edge

    q = panel.copy()
    v, n = q.vertices, len(q.vertices)
    op = int(rng.integers(6))
    if op == 0 and n >= 3:
        i, j = rng.choice(n, 2, replace=False)
        v[[i, j]] = v[[j, i]]
    elif op == 1:
        i = int(rng.integers(n))
        v[(i + 1) % n] = v[i]
    elif op == 2:
        v[:, 1] = 0.0
        q.edges = [Edge(e.start, e.end, "line", (), e.label) for e in q.edges]
    elif op == 3:
        q.vertices = v * 10.0 ** float(rng.uniform(2, 4))
    elif op == 4:
        def bulge(e):
            if e.kind in ("quadratic", "cubic"):
                return Edge(e.start, e.end, e.kind, tuple((u, -4 * w) for u, w in e.params), e.label)
            if e.kind == "circle":
                return Edge(e.start, e.end, e.kind, (e.params[0] * 0.3, not e.params[1], e.params[2]), e.label)
            return e
        q.edges = [bulge(e) for e in q.edges]
    else:
        q.vertices = v + rng.normal(0.0, 3.0, v.shape)
    return q


def test_the_batched_geometry_checks_agree_with_the_per_panel_tests():
    """Garments with a geometric fault in some of their panels: the checks of all panels at once
    give each panel the problem its own methods give it, naming the same edge."""
    from test_fuzz import _seeds

    from sewnb.pattern.gcio import pattern_from_dict

    rng = np.random.default_rng(31)
    counts = {}
    for d in _seeds() * 6:
        pattern = pattern_from_dict(d)
        pattern.panels = {n: _bent(q, rng) if rng.random() < 0.5 else q for n, q in pattern.panels.items()}
        _batched_matches_reference(pattern)
        for p in pattern.validate():
            counts[p.kind] = counts.get(p.kind, 0) + 1
    assert {"self_intersection", "zero_length_edge", "zero_area", "out_of_range"} <= set(counts), counts
    assert counts["self_intersection"] >= 10, counts


def test_missing_stitch_panel(tmp_path):
    d = spec()
    d["pattern"]["stitches"][1][0]["panel"] = "sleeve"
    expect_validate_problem(tmp_path, d, "missing_stitch_panel", "sleeve", 3)


def test_missing_stitch_edge(tmp_path):
    d = spec()
    d["pattern"]["stitches"][0][1]["edge"] = 7
    expect_validate_problem(tmp_path, d, "missing_stitch_edge", "back", 7)


def test_edge_in_two_stitches(tmp_path):
    d = spec()
    d["pattern"]["stitches"].append([{"panel": "back", "edge": 2}, {"panel": "strap", "edge": 3}])
    expect_validate_problem(tmp_path, d, "edge_in_two_stitches", "back", 2)


def test_all_problems_are_collected(tmp_path):
    d = spec()
    edges(d)[1]["curvature"] = {"type": "spline", "params": []}             # unknown_curvature
    d["pattern"]["panels"]["strap"]["vertices"][0] = [float("inf"), 0.0]   # bad_number
    d["pattern"]["stitches"].append([{"panel": "nope", "edge": 0}, {"panel": "back", "edge": 9}])
    del d["pattern"]["panels"]["back"]["edges"][0]["endpoints"]             # missing_key
    f = write(tmp_path, d)
    kinds = sorted(p.kind for p in validate_file(f))
    assert kinds == ["bad_number", "missing_key", "missing_stitch_panel", "unknown_curvature"]
    with pytest.raises(PatternError) as e:
        load_pattern(f)
    assert "(and 2 more problem(s))" in str(e.value) and len(e.value.problems) == 3
    p = example_pattern()
    p.stitches += [Stitch(("front", 9), ("ghost", 0)), Stitch(("back", 0), ("strap", 0))]
    kinds = sorted(q.kind for q in p.validate())
    assert kinds == ["edge_in_two_stitches", "missing_stitch_edge", "missing_stitch_panel"]


# ------------------------------------------------------------------------------ fuzzing
JUNK = st.one_of(st.none(), st.booleans(), st.integers(-5, 50), st.floats(allow_nan=True, allow_infinity=True),
                 st.text(max_size=4), st.lists(st.integers(-2, 9), max_size=3), st.just({}), st.just([[0.1]]))


def paths(obj, prefix=()):
    """Every (container path) in a JSON tree, for mutation."""
    out = [prefix]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += paths(v, prefix + (i,))
    return out


def mutate(d, path, action, junk):
    d = copy.deepcopy(d)
    if not path:
        return junk
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    if action == "delete":
        del parent[key]
    elif action == "replace":
        parent[key] = junk
    else:  # scale a number or duplicate a list item
        v = parent[key]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            parent[key] = v * (junk if isinstance(junk, (int, float)) and not isinstance(junk, bool) else 0)
        elif isinstance(v, list) and v:
            v.append(copy.deepcopy(v[0]))
    return d


def check_only_sewnb_errors(tmp_path, d, text=None):
    f = tmp_path / "fuzz_specification.json"
    try:
        f.write_text(text if text is not None else json.dumps(d))
    except (TypeError, ValueError):
        return
    out = tmp_path / "out" / "w_specification.json"
    problems = validate_file(f)
    assert all(isinstance(p.kind, str) and p.file == str(f) for p in problems)
    try:
        p = load_pattern(f)
    except SewnbError:
        return
    p.validate()
    try:
        save_pattern(p, out)
    except SewnbError:
        assert not out.exists()
        assert not out.parent.exists() or list(out.parent.iterdir()) == []
        return
    q = load_pattern(out)
    assert list(q.panels) == list(p.panels)
    out.unlink()


BASE = spec()
BASE_PATHS = paths(BASE)
FUZZ_N = int(os.environ.get("SEWNB_FUZZ_EXAMPLES", 150))


@settings(max_examples=FUZZ_N, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(BASE_PATHS), st.sampled_from(["delete", "replace", "scale"]), JUNK)
def test_fuzz_mutated_example_only_raises_sewnb_errors(tmp_path, path, action, junk):
    if not path and action == "delete":
        return
    check_only_sewnb_errors(tmp_path, mutate(BASE, path, action, junk))


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 10_000), st.integers(1, 40))
def test_fuzz_truncated_text_is_malformed_json(tmp_path, cut, drop):
    text = json.dumps(BASE)
    cut = cut % len(text)
    broken = text[:cut] + text[cut + drop:]
    check_only_sewnb_errors(tmp_path, None, text=broken)


@pytest.mark.realdata
@pytest.mark.skipif(shared_data_dir() is None, reason="real GarmentCode data (../shared/data) is absent")
def test_fuzz_mutated_real_specs(tmp_path):
    rng = np.random.default_rng(0)
    files = sorted((shared_data_dir() / "gcd_samples").glob("*/*_specification.json"))[:10]
    junk = [None, True, -1, 1e9, math.nan, "x", [], {}, [[0.5]], [1, 2, 3]]
    for f in files:
        d = json.loads(f.read_text())
        ps = paths(d)
        for _ in range(12):
            path = ps[rng.integers(1, len(ps))]
            action = ["delete", "replace", "scale"][rng.integers(3)]
            check_only_sewnb_errors(tmp_path, mutate(d, path, action, junk[rng.integers(len(junk))]))


@pytest.mark.realdata
@pytest.mark.skipif(shared_data_dir() is None, reason="real GarmentCode data (../shared/data) is absent")
def test_every_real_spec_loads_as_valid_and_the_batched_checks_agree_on_the_first_ones():
    """All sample specs pass the checked load; on the first 40 (about 400 panels) every panel's
    batched result is its own methods' (no problem)."""
    from sewnb.pattern.gcio import load_valid_pattern

    files = sorted((shared_data_dir() / "gcd_samples").glob("*/*_specification.json"))
    assert len(files) >= 300
    patterns = [load_valid_pattern(f) for f in files]
    assert sum(_batched_matches_reference(p) for p in patterns[:40]) == 0

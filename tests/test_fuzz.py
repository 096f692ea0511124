"""Fuzzing the loading path: mutated GarmentCode specs may give a result or a sewnb error, nothing else.

Specs from the generator and the shipped samples are mutated at the JSON level (a key removed, a
value replaced by junk, an index pushed out of range, numbers blown up, an edge duplicated, the
text cut short, the nesting made deep) and fed to what every command reads through: ``validate_file``
(validate), ``load_pattern`` and ``load_valid_pattern`` (reconstruct, stats, drape's guard), and,
for specs that load as valid, ``stats``' record and the stitch edge sampling. Allowed: a result or a
:class:`~sewnb.core.errors.SewnbError`; a valid load must pass ``validate()`` again and be written
back by ``save_pattern``. Each case has a
time bound. ``SEWNB_FUZZ_CASES`` sets the number of cases (300 by default; the longer run of
benchmarks/RESULTS.md uses 10,000).
"""
import copy
import json
import math
import os
import time

import numpy as np
import pytest

from sewnb.core.errors import SewnbError
from sewnb.garments import sample_garment
from sewnb.pattern import load_pattern, pattern_to_dict, validate_file
from sewnb.pattern.examples import example_pattern
from sewnb.pattern.gcio import load_valid_pattern

CASES = int(os.environ.get("SEWNB_FUZZ_CASES", "300"))
SECONDS_PER_CASE = 20.0
JUNK = [None, "abc", -1, 0, 1e308, -1e9, [], {}, [1, 2, 3], {"a": 1}, True, "", 2**63, [[0, 0]], "nan"]


def _seeds():
    specs = [pattern_to_dict(example_pattern())]
    specs += [pattern_to_dict(sample_garment(np.random.default_rng([4242, i]))[0]) for i in range(6)]
    return specs


def _paths(d, prefix=()):
    """Every (path, value) in a JSON tree."""
    out = [(prefix, d)]
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += _paths(v, prefix + (i,))
    return out


def _set(d, path, value):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value


def _delete(d, path):
    for k in path[:-1]:
        d = d[k]
    del d[path[-1]]


def mutate(spec: dict, rng) -> str:
    """One mutated spec as JSON text."""
    d = copy.deepcopy(spec)
    for _ in range(int(rng.integers(1, 4))):
        paths = [p for p, _ in _paths(d) if p]
        if not paths:
            break
        path = paths[int(rng.integers(len(paths)))]
        op = int(rng.integers(7))
        try:
            if op == 0:
                _delete(d, path)
            elif op == 1:
                _set(d, path, copy.deepcopy(JUNK[int(rng.integers(len(JUNK)))]))
            elif op == 2:  # an index or a number pushed far out
                _set(d, path, int(rng.integers(-5, 100)))
            elif op == 3:  # blow up every vertex of one panel
                panels = d.get("pattern", {}).get("panels", {})
                if isinstance(panels, dict) and panels:
                    p = panels[list(panels)[int(rng.integers(len(panels)))]]
                    if isinstance(p, dict) and isinstance(p.get("vertices"), list):
                        p["vertices"] = [[float(x) * 10.0 ** float(rng.uniform(3, 9)) for x in v]
                                         if isinstance(v, list) else v for v in p["vertices"]]
            elif op == 4:  # duplicate an edge or a stitch
                parent = d
                for k in path[:-1]:
                    parent = parent[k]
                if isinstance(parent, list):
                    parent.append(copy.deepcopy(parent[path[-1]]))
            elif op == 5:
                _set(d, path, float(rng.choice([math.inf, -math.inf, math.nan, 1e-300])))
            else:  # swap two vertices of a panel: a bow-tie or a flipped loop
                panels = d.get("pattern", {}).get("panels", {})
                if isinstance(panels, dict) and panels:
                    p = panels[list(panels)[int(rng.integers(len(panels)))]]
                    v = p.get("vertices") if isinstance(p, dict) else None
                    if isinstance(v, list) and len(v) >= 2:
                        i, j = rng.choice(len(v), 2, replace=False)
                        v[i], v[j] = v[j], v[i]
        except (KeyError, IndexError, TypeError, AttributeError, ValueError):  # met an earlier mutation
            pass
    text = json.dumps(d)
    r = rng.random()
    if r < 0.05:
        text = text[: int(rng.integers(1, max(2, len(text))))]  # cut short
    elif r < 0.07:
        text = "[" * 50_000 + "]" * 50_000
    return text


def check_one(path) -> str:
    """Run the loading path on one file; returns the outcome ('valid' or 'refused')."""
    problems = validate_file(path)
    assert isinstance(problems, list)
    try:
        load_pattern(path)
    except SewnbError:
        pass
    try:
        p = load_valid_pattern(path)
    except SewnbError:
        assert problems, "load_valid_pattern refused a spec that validate_file accepts"
        return "refused"
    assert not problems and p.validate() == []
    from sewnb.pattern import save_pattern

    save_pattern(p, path.with_name("written_specification.json"))  # a sound pattern can be written back
    from sewnb.garments.stats import pattern_record
    from sewnb.stitching.edges import edge_set

    pattern_record(p)
    edge_set(p, 4)
    return "valid"


@pytest.fixture(scope="module")
def seeds():
    return _seeds()


def test_mutated_specs_give_a_result_or_a_sewnb_error(tmp_path, seeds):
    rng = np.random.default_rng(20261224)
    outcomes = {"valid": 0, "refused": 0}
    slowest = 0.0
    for k in range(CASES):
        f = tmp_path / f"case_{k % 50}_specification.json"
        f.write_text(mutate(seeds[k % len(seeds)], rng))
        t0 = time.perf_counter()
        try:
            outcomes[check_one(f)] += 1
        except SewnbError:
            raise
        except Exception as e:  # a traceback a user would see: keep the case for the report
            keep = tmp_path / "failing_specification.json"
            keep.write_text(f.read_text())
            raise AssertionError(f"case {k}: {type(e).__name__}: {e} (spec kept in {keep})") from e
        slowest = max(slowest, time.perf_counter() - t0)
        assert slowest < SECONDS_PER_CASE, f"case {k} took {slowest:.1f} s"
    print(f"fuzz: {CASES} cases, outcomes {outcomes}, slowest {slowest:.2f} s")
    assert outcomes["refused"] > CASES // 10  # the mutations do break specs

"""benchmarks/bench_dsr.py: per-family DSR from `sewnb drape --json` reports."""
import json


def test_families_kinds_regions_and_later_reports_override(tmp_path, bench_dsr):
    panels = {"a": ["skirt_front", "skirt_back"], "b": ["left_ftorso", "skirt_front"], "c": ["pant_f_l"]}
    for name, names in panels.items():
        (tmp_path / "data" / name).mkdir(parents=True)
        (tmp_path / "data" / name / f"{name}_specification.json").write_text(
            json.dumps({"pattern": {"panels": {n: {} for n in names}}}))
    first = {"sample/a/failures": "-", "sample/a/seconds": 2.0,
             "sample/b/failures": "body_penetration,seams_open", "sample/b/seconds": 10.0,
             "sample/b/body_edges_armpit": 20, "sample/b/body_edges_legs": 3,
             "sample/c/failures": "self_intersection", "sample/c/seconds": 4.0}
    again = {"sample/c/failures": "-", "sample/c/seconds": 6.0}  # c re-draped
    for f, d in (("one.json", first), ("two.json", again)):
        (tmp_path / f).write_text(json.dumps(d))
    out = tmp_path / "fam.json"
    assert bench_dsr.main(["--data", str(tmp_path / "data"), "--json", str(tmp_path / "one.json"),
                              "--json", str(tmp_path / "two.json"), "--out", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["all/samples"] == 3 and r["all/succeeded"] == 2 and r["all/self_intersection"] == 0
    assert r["dress/body_penetration"] == 1 and r["dress/seams_open"] == 1 and r["dress/pen_armpit"] == 1
    assert r["all/pen_legs"] == 0 and r["pants/succeeded"] == 1 and r["skirt/dsr"] == 1.0
    assert r["all/seconds_median"] == 6.0


def test_paired_counts_gains_losses_and_an_exact_mcnemar_p(bench_dsr):
    run = {"a": True, "b": True, "c": False, "d": True, "e": True}
    base = {"a": True, "b": False, "c": True, "d": False, "x": True}  # e and x are in one run only
    fam = {"a": "skirt", "b": "skirt", "c": "top", "d": "top"}
    t = {r["family"]: r for r in bench_dsr.paired(run, base, fam)}
    assert (t["all"]["samples"], t["all"]["both"], t["all"]["gained"], t["all"]["lost"]) == (4, 1, 2, 1)
    assert t["skirt"]["gained"] == 1 and t["top"]["lost"] == 1 and t["top"]["gained"] == 1
    assert abs(t["all"]["mcnemar_p"] - 1.0) < 1e-12  # 2 vs 1 discordant pairs: p = 1
    lopsided = bench_dsr.paired({str(i): True for i in range(10)}, {str(i): False for i in range(10)}, {})
    assert abs(lopsided[-1]["mcnemar_p"] - 2 * 0.5 ** 10) < 1e-12


def test_dsr_by_start_crossings_bins_the_samples(bench_dsr):
    res = {"sample/a/failures": "-", "sample/a/self_edges_start": 0,
           "sample/b/failures": "self_intersection", "sample/b/self_edges_start": 40,
           "sample/c/failures": "-", "sample/c/self_edges_start": 50,
           "sample/d/failures": "body_penetration", "sample/d/self_edges_start": 151,
           "sample/e/failures": "-"}  # no start count: left out
    t = {r["start_crossings"]: r for r in bench_dsr.by_start_crossings(res)}
    assert list(t) == ["0", "1-50", "51-150", ">= 151"]
    assert (t["0"]["samples"], t["0"]["succeeded"]) == (1, 1)
    assert (t["1-50"]["samples"], t["1-50"]["succeeded"], t["1-50"]["dsr"]) == (2, 1, 0.5)
    assert t["51-150"]["samples"] == 0 and t[">= 151"]["succeeded"] == 0
    assert bench_dsr.by_start_crossings({"sample/a/failures": "-"}) == []

"""The learned stitch model: the network's set behaviour, the labels of true and decoded edges,
the inference (threshold, one-to-many flattening, one-to-one matching, orientation), training,
and the train / evaluate commands on a tiny folder."""
import json

import numpy as np
import pytest
import torch

from sewnb.garments import sample_garment
from sewnb.models.stitch import StitchConfig, build_stitch_model
from sewnb.pattern import Edge, Panel, Pattern, Stitch
from sewnb.pattern.validate import validate_pattern
from sewnb.stitching.data import EdgeDataset, collate_edges, edge_garment, stitched_pairs
from sewnb.stitching.edges import edge_overlap, edge_set, map_edges
from sewnb.stitching.flatten import split_edge
from sewnb.stitching.predict import PredictConfig, stitches_from_probabilities
from sewnb.stitching.train import partner_accuracy, preset_config, stitch_loss

TINY = dict(width=32, depth=1, heads=2, point_channels=16, point_blocks=1, k=4, pair_dim=16)


@pytest.fixture(scope="module")
def garments():
    return [sample_garment(np.random.default_rng([2027, i]))[0] for i in range(8)]


def _batch(garments, n=2):
    ds = EdgeDataset([edge_garment(g) for g in garments[:n]], n_points=8, augment=False)
    return collate_edges([ds[i] for i in range(n)])


# ---------------------------------------------------------------- the network
def test_edges_are_a_set_and_padding_is_invisible(garments):
    torch.manual_seed(0)
    model = build_stitch_model(TINY).eval()
    b = _batch(garments, 2)
    sew, pair = model(b["points"], b["frac"], b["normals"], b["lengths"], b["mask"])
    # garment 0 alone (no padding) gives the same outputs as inside the padded batch
    e0 = int(b["mask"][0].sum())
    one = {k: v[:1, :e0] for k, v in b.items() if k != "pair"}
    s1, p1 = model(one["points"], one["frac"], one["normals"], one["lengths"], one["mask"])
    assert torch.allclose(s1[0], sew[0, :e0], atol=1e-5) and torch.allclose(p1[0], pair[0, :e0, :e0], atol=1e-5)
    # shuffling the edges shuffles the outputs the same way (no positional encoding)
    perm = torch.randperm(e0)
    sh = {k: v[:, perm] for k, v in one.items()}
    s2, p2 = model(sh["points"], sh["frac"], sh["normals"], sh["lengths"], sh["mask"])
    assert torch.allclose(s2[0], s1[0, perm], atol=1e-5)
    assert torch.allclose(p2[0], p1[0][perm][:, perm], atol=1e-5)


def test_primal_dual_logits_start_from_identity_and_are_not_symmetric(garments):
    torch.manual_seed(0)
    model = build_stitch_model({"model": TINY})
    assert torch.equal(model.A, torch.eye(TINY["pair_dim"]))
    b = _batch(garments, 1)
    _, pair = model(b["points"], b["frac"], b["normals"], b["lengths"], b["mask"])
    assert not torch.allclose(pair[0], pair[0].T, atol=1e-4)  # G_prime != G_dual


def test_bad_model_config_is_a_clear_error():
    from sewnb.core.errors import ConfigError

    with pytest.raises(ConfigError, match="divisible"):
        StitchConfig(width=30, heads=4)
    with pytest.raises(ConfigError, match="unknown"):
        StitchConfig.from_dict({"widht": 3})


# ---------------------------------------------------------------- labels
def test_true_edge_labels_follow_the_stitches(garments):
    g = edge_garment(garments[0])
    p = garments[0]
    assert len(g.pairs) == 2 * len(p.stitches)
    sewn = {s for st in p.stitches for s in st.sides}
    assert {g.keys[i] for i in np.nonzero(g.sew)[0]} == sewn
    assert g.points.shape[1:] == (33, 3)


def _two_rects():
    a = Panel("a", [[0, 0], [40, 0], [40, 30], [0, 30]], [Edge(i, (i + 1) % 4) for i in range(4)])
    b = Panel("b", [[0, 0], [40, 0], [40, 30], [0, 30]], [Edge(i, (i + 1) % 4) for i in range(4)],
              translation=[0, 0, -10])
    return Pattern("g", {"a": a, "b": b}, [Stitch(("a", 1), ("b", 3)), Stitch(("a", 3), ("b", 1))])


def test_decoded_edge_split_in_two_is_sewn_half_by_half():
    truth = _two_rects()
    # the "decoded" pattern: a's edge 1 split at 0.5, b's edge 3 split at 0.3
    dec, _ = split_edge(truth, ("a", 1), [0.5])
    dec, _ = split_edge(dec, ("b", 3), [0.3])
    share = edge_overlap(truth.panels["a"], dec.panels["a"])
    assert share.shape == (5, 4) and np.allclose(share.sum(1), 1) and share[1, 1] == share[2, 1] == 1.0
    pairs = stitched_pairs(dec, truth)
    # a1 runs up the right side (y 0..15), a2 (y 15..30); b3 runs down b's left side: b3 (y 30..21), b4 (y 21..0)
    # default orientation: the end of a's edge meets the start of b's; a1 meets b4 and part of b3 ... by stretch
    assert (("a", 1), ("b", 4)) in pairs and (("a", 2), ("b", 3)) in pairs and (("a", 2), ("b", 4)) in pairs
    assert (("a", 1), ("b", 3)) not in pairs  # those stretches do not face each other
    assert (("a", 4), ("b", 1)) in pairs  # a's old edge 3, renumbered, keeps its partner
    assert map_edges(truth, dec)[("a", 2)] == ("a", 1) and map_edges(truth, dec)[("b", 4)] == ("b", 3)


def _dist(x):
    return torch.cdist(x, x, compute_mode="donot_use_mm_for_euclid_dist")


def test_garment_motion_keeps_the_seams_together(garments):
    from sewnb.stitching.data import model_inputs

    g = edge_garment(garments[1])
    still = model_inputs(g, 8)
    moved = model_inputs(g, 8, np.random.default_rng(0), jitter_cm=0.0, scale_jitter=0.1, yaw_deg=8.0, shift_cm=5.0)
    # the random interior samples differ; every edge's two ends are kept by both
    a, b = still["points"][:, [0, -1]].reshape(-1, 3), moved["points"][:, [0, -1]].reshape(-1, 3)
    s = float(moved["lengths"][0] / still["lengths"][0])
    assert 0.9 <= s <= 1.1 and not torch.allclose(a, b)
    # one rigid motion and one scale for the whole garment: every distance scales by s
    assert torch.allclose(_dist(b), s * _dist(a), rtol=1e-4, atol=1e-3)
    assert torch.allclose(moved["normals"].norm(dim=-1), torch.ones(len(g)), atol=1e-5)
    assert torch.equal(moved["pair"], still["pair"]) and torch.equal(moved["sew"], still["sew"])


# ---------------------------------------------------------------- inference
def _probabilities(pattern, pairs, sew_edges=None):
    es = edge_set(pattern, 16)
    row = es.index()
    P = np.zeros((len(es), len(es)))
    for a, b, p in pairs:
        P[row[a], row[b]] = P[row[b], row[a]] = p
    sew = np.zeros(len(es))
    for k in (sew_edges if sew_edges is not None else {x for a, b, _ in pairs for x in (a, b)}):
        sew[row[k]] = 0.9
    return es, sew, P


def test_matching_keeps_each_edge_in_one_stitch_and_orients_from_3d():
    p = _two_rects()
    p.stitches = []
    es, sew, P = _probabilities(p, [(("a", 1), ("b", 3), 0.9), (("a", 1), ("b", 1), 0.6),
                                    (("a", 3), ("b", 1), 0.8), (("a", 0), ("b", 0), 0.3)])
    q = stitches_from_probabilities(p, es, sew, P)
    got = {frozenset(st.sides): st.right_wrong for st in q.stitches}
    assert got == {frozenset({("a", 1), ("b", 3)}): False, frozenset({("a", 3), ("b", 1)}): False}
    assert validate_pattern(q) == []
    # a higher threshold drops the weaker pair
    q2 = stitches_from_probabilities(p, es, sew, P, PredictConfig(pair_threshold=0.85))
    assert [frozenset(st.sides) for st in q2.stitches] == [frozenset({("a", 1), ("b", 3)})]


def _waistband():
    def rect(name, x0, x1, y0, y1, z):
        return Panel(name, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]], [Edge(i, (i + 1) % 4) for i in range(4)],
                     translation=[0.0, 0.0, z])
    return Pattern("wb", {"wb": rect("wb", -20, 20, 100, 105, 20.0), "l": rect("l", -20, -5, 40, 100, 25.0),
                          "r": rect("r", -5, 20, 40, 100, 25.0)}, [])


def test_one_to_many_is_flattened_into_one_to_one_stitches():
    p = _waistband()
    es, sew, P = _probabilities(p, [(("wb", 0), ("l", 2), 0.8), (("wb", 0), ("r", 2), 0.9),
                                    (("l", 1), ("r", 3), 0.95)])
    q = stitches_from_probabilities(p, es, sew, P)
    assert q.panels["wb"].n_edges == 5 and validate_pattern(q) == []
    sides = [s for st in q.stitches for s in st.sides]
    assert len(sides) == len(set(sides))
    pairs = {frozenset(st.sides) for st in q.stitches}
    assert pairs == {frozenset({("wb", 0), ("l", 2)}), frozenset({("wb", 1), ("r", 2)}),
                     frozenset({("l", 1), ("r", 3)})}
    # partners much shorter than the edge are no one-to-many match: one pair is kept
    es, sew, P = _probabilities(p, [(("wb", 0), ("l", 2), 0.8), (("wb", 0), ("r", 1), 0.9)])
    q = stitches_from_probabilities(p, es, sew, P, length_tol=0.1)
    assert q.panels["wb"].n_edges == 4 and len(q.stitches) == 1


# ---------------------------------------------------------------- training and commands
def test_a_few_steps_fit_a_small_set(garments):
    from sewnb.learn.trainer import TrainConfig, Trainer

    torch.manual_seed(0)
    items = [edge_garment(g) for g in garments]
    ds = EdgeDataset(items, n_points=8, jitter_cm=0.5)
    model = build_stitch_model(TINY)
    full = collate_edges([EdgeDataset(items, 8, augment=False)[i] for i in range(len(items))])
    before = float(stitch_loss(model, full)[0].detach())
    Trainer(model, stitch_loss, ds, TrainConfig(steps=60, batch_size=4, lr=3e-3), collate_fn=collate_edges,
            progress=False).fit()
    model.eval()
    after = float(stitch_loss(model, full)[0].detach())
    acc = partner_accuracy(model, full)
    assert after < 0.5 * before, (before, after)
    assert 0.0 <= acc["partner_acc"] <= 1.0 and acc["sew_acc"] > 0.7, acc  # 77 % of edges are sewn


def test_train_and_evaluate_commands(tmp_path, monkeypatch, garments):
    from sewnb.cli import main
    from sewnb.learn import checkpoints
    from sewnb.pattern import save_pattern

    monkeypatch.setenv("SEWNB_DATA", str(tmp_path / "ds"))
    monkeypatch.setenv("SEWNB_CACHE", str(tmp_path / "cache"))
    cfg = preset_config("tutorial", steps=4)
    cfg["model"] = dict(TINY)
    cfg["train"].update(batch_size=2, val_every=4, ckpt_every=2)
    from sewnb.stitching import train as stitch_train

    monkeypatch.setitem(stitch_train.PRESETS, "tiny", {k: v for k, v in cfg.items() if k != "preset"})
    data = tmp_path / "g"
    names = []
    for i, p in enumerate(garments[:6]):
        names.append(f"g{i}")
        save_pattern(p, data / f"g{i}" / f"g{i}_specification.json")
    (data / "sewnb_split.json").write_text(json.dumps({"train": names[:4], "validation": names[4:5],
                                                       "test": names[5:]}))
    assert main(["train", "stitch", "--preset", "tiny", "--data", str(data), "--out", "st"]) == 0
    info = checkpoints.read_info("st")
    assert info.metrics["n_train_garments"] == 4 and "class_balance" in info.metrics
    out = tmp_path / "ev.json"
    written = tmp_path / "written"
    assert main(["evaluate", "stitch", "--data", str(data), "--checkpoint", "st", "--json", str(out),
                 "--write", str(written)]) == 0
    assert {p.name for p in written.iterdir()} == {"true", "model", "heuristic"}
    assert (written / "model" / "g5" / "g5_specification.json").is_file()
    ev = json.loads(out.read_text())
    assert ev["model/garments"] == 1 and ev["heuristic/garments"] == 1 and 0 <= ev["model/f1"] <= 1
    assert ev["model/stitch_valid"] == 1.0
    assert main(["evaluate", "stitch", "--data", str(data), "--checkpoint", "st", "--edges", "nope"]) == 2


def test_the_shipped_checkpoint_sews_held_out_garments(garments):
    """stitch_tutorial on generated garments it never saw: every stitch found (F1 1.000 on the
    test split, benchmarks/RESULTS.md), the result valid; the heuristic stitcher also works."""
    from sewnb.stitching import mean_stitch_scores, stitch_scores
    from sewnb.stitching.predict import stitcher

    sew = stitcher("stitch_tutorial")
    bare = []
    for g in garments[:4]:
        b = g.copy()
        b.stitches = []
        bare.append(b)
    preds = [sew(b) for b in bare]
    m = mean_stitch_scores([stitch_scores(q, g) for q, g in zip(preds, garments)])
    assert m["f1"] > 0.95, m
    assert all(validate_pattern(q) == [] for q in preds)
    q = stitcher("heuristic")(bare[0])
    assert q.stitches and validate_pattern(q) == []


def test_a_round_trip_folder_leaves_out_the_garments_reconstruct_did_not_write(tmp_path, garments):
    """reconstruct writes no garment that fails validate and lists it in its report: scoring on
    the folder leaves that garment out; a garment missing without a reason is still an error."""
    import json

    from sewnb.core.errors import ConfigError
    from sewnb.pattern import save_pattern
    from sewnb.stitching.evaluate import garments_to_score

    data, rt = tmp_path / "data", tmp_path / "rt"
    for g in garments[:2]:
        save_pattern(g, data / g.name / f"{g.name}_specification.json")
    kept, refused = garments[0].name, garments[1].name
    save_pattern(garments[0], rt / kept / f"{kept}_specification.json")
    with pytest.raises(ConfigError, match="not in the round-trip folder"):
        garments_to_score(data, "roundtrip", rt, progress=False)
    (rt / "reconstruct_report.json").write_text(json.dumps({"not_written": [
        {"pattern": refused, "panel": "p", "edge": 0, "error": "decoded garment not written: ..."}]}))
    assert [t.name for t, _ in garments_to_score(data, "roundtrip", rt, progress=False)] == [kept]


def test_roundtrip_edges_are_decoded_when_no_folder_is_given(tmp_path, garments):
    """--edges roundtrip without --roundtrip: the panels go through vae_tutorial here, keep their
    names and placements, and the stitches are scored through the edge map."""
    import sewnb
    from sewnb.pattern import save_pattern
    from sewnb.stitching.evaluate import evaluate_stitch, garments_to_score

    sewnb.setup(0, verbose=False)
    save_pattern(garments[2], tmp_path / "g2" / "g2_specification.json")
    ((truth, decoded),) = garments_to_score(tmp_path, "roundtrip", progress=False)
    assert decoded.panel_order == truth.panel_order and not decoded.stitches
    for n in truth.panel_order:
        assert np.allclose(decoded.panels[n].translation, truth.panels[n].translation)
    res = evaluate_stitch([(truth, decoded)], heuristic=True, progress=False)
    assert res["rows"][0]["method"] == "heuristic" and 0.0 <= res["rows"][0]["f1"] <= 1.0

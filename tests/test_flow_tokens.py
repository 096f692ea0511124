"""Flow tokens, the token cache, the set loss and decoding tokens back to patterns."""
import numpy as np
import pytest
import torch

from sewnb.core.errors import ConfigError
from sewnb.flow import data as FD
from sewnb.flow import tokens as TK
from sewnb.flow.decode import decode_tokens, outward_ccw
from sewnb.flow.train import set_loss
from sewnb.garments import sample_garment
from sewnb.learn import checkpoints
from sewnb.pattern import Edge, Panel

needs_vae = pytest.mark.skipif(not checkpoints.exists("vae_tutorial"), reason="data_samples has no vae_tutorial")


def garments(n, seed=3):
    return [sample_garment(np.random.default_rng([seed, i]))[0] for i in range(n)]


def raw_of(pattern, z_dim=4, seed=0):
    rng = np.random.default_rng(seed)
    panels = [pattern.panels[k] for k in pattern.panel_order]
    z = rng.normal(size=(len(panels), z_dim))
    frames = np.array([[rng.normal(), rng.normal(), rng.uniform(5, 60)] for _ in panels])
    T, q = (np.array(a) for a in zip(*(TK.panel_placement(p) for p in panels)))
    return TK.raw_tokens(z, frames, T, q), z, frames, T, q


def test_layout_slices_cover_the_token_once():
    lay = TK.TokenLayout(z_dim=32)
    covered = np.concatenate([np.arange(lay.dim)[lay.slice(p)] for p in TK.PARTS])
    assert lay.dim == 43 and sorted(covered) == list(range(43)) and lay.exist == 42
    with pytest.raises(ConfigError):
        lay.slice("colour")


def test_pack_unpack_round_trip_restores_every_part():
    pats = garments(3)
    raws, parts = [], []
    for i, p in enumerate(pats):
        raw, z, frames, T, q = raw_of(p, seed=i)
        raws.append(raw)
        parts.append((z, frames, T, q))
    stats = TK.TokenStats.fit(np.concatenate(raws))
    N = max(len(r) for r in raws) + 2
    x, mask = TK.pack(raws, stats, N)
    assert x.shape == (3, N, 4 + 11) and mask.sum() == sum(len(r) for r in raws)
    real = x[mask]
    varying = np.concatenate(raws)[:, :-1].std(0) > 1e-3  # constant channels (a rotation axis unused) stay 0
    assert varying.sum() > 8 and np.allclose(real[:, :-1].mean(0), 0, atol=1e-5)
    assert np.allclose(real[:, :-1][:, varying].std(0), 1, atol=1e-4) and np.allclose(real[:, :-1][:, ~varying], 0)
    assert np.all(x[~mask][:, -1] == -1) and np.all(x[~mask][:, :-1] == 0)
    back = TK.unpack(x, stats, TK.TokenLayout(4))
    for (z, frames, T, q), b in zip(parts, back):
        assert np.allclose(b["z"], z, atol=1e-4) and np.allclose(b["frame"], frames, rtol=1e-4, atol=1e-4)
        assert np.allclose(b["T"], T, atol=1e-3) and np.allclose(b["q"], q, atol=1e-4)
    with pytest.raises(ConfigError):
        TK.pack(raws, stats, 2)


def test_quaternions_have_w_nonnegative_and_map_back_to_the_same_rotation():
    from sewnb.pattern import geometry as G

    for deg in ([0, 0, 0], [0, 180, 0], [10, -30, 45], [180, 20, -180], [0, 0, -135]):
        q = TK.quaternion_of_euler(deg)
        assert q[0] >= 0 and np.isclose(np.linalg.norm(q), 1)
        back = TK.quaternion_to_euler_xyz(-q)  # q and -q are one rotation
        assert np.allclose(G.euler_xyz_matrix(back), G.euler_xyz_matrix(deg), atol=1e-9)


def test_loop_direction_follows_from_the_placement():
    """The decode rule gives GarmentCode's direction (front CCW, back CW) on generated garments."""
    n = agree = 0
    for p in garments(12, seed=5):
        for panel in p.panels.values():
            x0, y0, x1, y1 = panel.bbox()
            frame = [(x0 + x1) / 2, (y0 + y1) / 2, 1.0]
            agree += outward_ccw(frame, panel.translation, panel.rotation) == panel.is_ccw
            n += 1
    assert n > 50 and agree == n


def test_set_loss_is_zero_for_the_true_velocity_and_counts_real_slots_only():
    B, N, D = 4, 6, 7
    g = torch.Generator().manual_seed(0)
    x1, x0, t = torch.randn(B, N, D, generator=g), torch.randn(B, N, D, generator=g), torch.rand(B, generator=g)
    real = torch.zeros(B, N, dtype=torch.bool)
    real[:, :3] = True
    seen = {}

    def oracle(xt, tt, mask=None):
        seen["mask"] = mask
        return x1 - x0

    loss, _ = set_loss(oracle, x1, real, t=t, x0=x0)
    assert float(loss) < 1e-12 and torch.equal(seen["mask"], real)  # the model attends over real slots only

    def zero(xt, tt, mask=None):
        return torch.zeros_like(xt)

    loss, _ = set_loss(zero, x1, real, t=t, x0=x0)
    want = ((x1 - x0)[:, :3] ** 2).mean()
    assert torch.isclose(loss, want)
    x1_changed = x1.clone()
    x1_changed[:, 3:] += 100.0  # padding slots do not count
    assert torch.isclose(set_loss(zero, x1_changed, real, t=t, x0=x0)[0], want)


def test_untangle_straightens_a_curve_that_crosses_its_neighbour():
    from sewnb.implicit.meshing import untangle

    verts = np.array([[0, 0], [20, 0], [20, 20], [0, 20.0]])
    # the cubic from (20, 0) to (20, 20) swings far left, across the left side
    edges = [Edge(0, 1), Edge(1, 2, "cubic", ((0.3, 1.6), (0.7, 1.6))), Edge(2, 3), Edge(3, 0)]
    bad = Panel("p", verts, edges)
    assert bad.self_intersects()
    good, n = untangle(bad)
    assert n == 1 and not good.self_intersects() and good.n_edges == 4 and good.edges[1].kind == "line"
    same, n0 = untangle(good)
    assert n0 == 0 and same is good


@needs_vae
def test_token_cache_builds_resumes_and_refuses_other_data(tmp_path, monkeypatch):
    from sewnb.commands.generate import generate

    data = tmp_path / "gen"
    generate(data, 6, 2, workers=1, progress=False)
    monkeypatch.setattr(FD, "CHUNK", 4)
    out = FD.build_token_cache(data, tmp_path / "tok", progress=False)
    chunks = sorted(out.glob("chunk_*.npz"))
    assert [c.name for c in chunks] == ["chunk_00000.npz", "chunk_00001.npz"]
    first = FD.load_token_cache(out)
    assert len(first.tokens) == 6 and first.tokens[0].shape[1] == 32 + 11
    chunks[1].unlink()  # a run killed before its last chunk
    FD.build_token_cache(data, out, progress=False)
    again = FD.load_token_cache(out)
    assert all(np.array_equal(a, b) for a, b in zip(first.tokens, again.tokens)) and again.ids == first.ids
    other = tmp_path / "other"
    generate(other, 3, 9, workers=1, progress=False)
    with pytest.raises(ConfigError):
        FD.build_token_cache(other, out, progress=False)


@needs_vae
def test_round_trip_decodes_each_garment_with_its_panel_count():
    from sewnb.flow.generate import FlowBundle, tokens_of_patterns
    from sewnb.implicit.evaluate import encode_panels, load_vae

    vae, info = load_vae()
    pats = garments(2, seed=8)
    raws = []
    for p in pats:
        panels = [p.panels[k] for k in p.panel_order]
        z, frames = encode_panels(vae, panels, info.config)
        T, q = (np.array(a) for a in zip(*(TK.panel_placement(pn) for pn in panels)))
        raws.append(TK.raw_tokens(z, frames, T, q))
    stats = TK.TokenStats.fit(np.concatenate(raws))
    layout = TK.TokenLayout(vae.z_dim)
    N = max(len(r) for r in raws) + 3
    fake = FlowBundle(None, type("I", (), {"config": {"tokens": {"vae": "vae_tutorial"}}})(), vae, stats, layout, N)
    x = tokens_of_patterns(pats, fake)
    out = decode_tokens(x, vae, stats, layout, stitch=False)
    for p, o in zip(pats, out):
        assert o["n_slots"] == p.n_panels and o["pattern"].n_panels + len(o["failed"]) == p.n_panels
        for panel in o["pattern"].panels.values():
            assert panel.n_edges >= 3 and np.isfinite(panel.vertices).all()

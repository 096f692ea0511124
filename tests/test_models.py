"""Point transformer and panel VAE: shapes, invariances, conditioning, checkpoint rebuild."""
import numpy as np
import pytest
import torch

import sewnb
from sewnb.core.errors import ConfigError
from sewnb.models import (
    PanelVAE,
    PointTransformerEncoder,
    PointTransformerLayer,
    VAEConfig,
    build_vae,
    farthest_point_sample,
    knn,
)
from sewnb.models.vae import fourier_features, kl_divergence


@pytest.fixture(autouse=True)
def _setup():
    """Seeds, threads and flush-denormal (Softplus(beta=100) is ~10x slower on denormals)."""
    sewnb.setup(0, verbose=False)


SMALL = dict(z_dim=8, enc_channels=[16, 32], enc_k=8, dec_hidden=32, dec_layers=3, n_freq=4)


def _circle(n=64, r=0.5, c=(0.0, 0.0)):
    t = torch.linspace(0, 2 * np.pi, n + 1)[:-1]
    return torch.stack([c[0] + r * torch.cos(t), c[1] + r * torch.sin(t)], -1)


def test_knn_finds_self_first_and_true_neighbours():
    p = torch.rand(2, 50, 2)
    idx = knn(p, p, 5)
    assert idx.shape == (2, 50, 5)
    assert torch.equal(idx[..., 0], torch.arange(50).expand(2, 50))
    d = torch.cdist(p, p)
    ref = d.sort(-1).values[..., :5]
    got = torch.gather(d, 2, idx)
    assert torch.allclose(got, ref)


def test_farthest_point_sampling_spreads_points():
    torch.manual_seed(0)
    cluster = torch.rand(1, 40, 2) * 0.01
    corners = torch.tensor([[[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]])
    p = torch.cat([cluster, corners], 1)
    idx = farthest_point_sample(p, 5)
    assert idx[0, 0] == 0
    assert set(idx[0, 1:].tolist()) == {40, 41, 42, 43}  # the four far corners, before any cluster point
    assert len(set(idx[0].tolist())) == 5


def test_vector_attention_is_permutation_equivariant():
    torch.manual_seed(0)
    layer = PointTransformerLayer(16, k=6)
    x, p = torch.randn(1, 30, 16), torch.rand(1, 30, 2)
    perm = torch.randperm(30)
    y = layer(x, p)
    y_perm = layer(x[:, perm], p[:, perm])
    assert torch.allclose(y[:, perm], y_perm, atol=1e-5)


def test_encoder_is_permutation_invariant_and_translation_sensitive():
    torch.manual_seed(0)
    enc = PointTransformerEncoder(8, channels=(16, 32), k=8, stride=4)
    p = _circle(64)[None] + 0.01 * torch.randn(1, 64, 2)  # no distance ties in FPS
    perm = torch.randperm(64)
    # FPS starts at index 0: keep point 0 first so the sampled centres are identical
    perm = torch.cat([torch.tensor([0]), perm[perm != 0]])
    a, b = enc(p), enc(p[:, perm])
    assert torch.allclose(a, b, atol=1e-5)
    c = enc(p + 0.3)
    assert (a - c).abs().max() > 1e-3


def test_fourier_features_shape_and_values():
    x = torch.tensor([[0.25, -0.5]])
    f = fourier_features(x, 3)
    assert f.shape == (1, 2 + 12)
    assert torch.allclose(f[0, :2], x[0])
    assert torch.allclose(f[0, 2], torch.sin(torch.tensor(np.pi * 0.25)))  # l = 0, x-coordinate


def test_fourier_features_coarse_to_fine_weights():
    x = torch.tensor([[0.3, -0.7]])
    full = fourier_features(x, 3)
    assert torch.equal(fourier_features(x, 3, None), full) and torch.allclose(fourier_features(x, 3, 3.0), full)
    assert torch.equal(fourier_features(x, 3, 0.0)[0, 2:], torch.zeros(12))  # only x itself
    f = fourier_features(x, 3, 1.5)  # octave 0 open, octave 1 half (w = 0.5), octave 2 shut
    w = torch.tensor([1.0, 0.5, 0.0]).repeat(2)  # per coordinate
    assert torch.allclose(f[0, 2:8], full[0, 2:8] * w) and torch.allclose(f[0, 8:], full[0, 8:] * w)


def test_vae_shapes_field_fn_and_conditioning():
    torch.manual_seed(0)
    vae = PanelVAE(SMALL).eval()
    bd = torch.stack([_circle(64, 0.5), _circle(64, 0.2, (0.3, 0.1))])
    mu, logvar = vae.encode(bd)
    assert mu.shape == (2, 8) and logvar.shape == (2, 8)
    x = torch.rand(2, 100, 2) * 2 - 1
    out = vae.decode(x, mu)
    assert out.shape == (2, 100, 2)
    assert torch.allclose(vae.field_fn(mu)(x), out, atol=1e-6)
    # z must reach the decoder: a different latent gives a different field (FiLM in every layer)
    torch.nn.init.normal_(vae.decoder.film[-1].weight, std=0.1)
    assert (vae.decode(x, mu) - vae.decode(x, mu + 1.0)).abs().max() > 1e-3
    # field_fn folds FiLM into the weights: the same field, also for rows of queries of one panel each
    fn, out = vae.field_fn(mu), vae.decode(x, mu)
    assert fn.accepts_rows and torch.allclose(fn(x), out, atol=1e-5)
    rows = torch.tensor([1, 0, 1, 0])
    packed = fn(torch.stack([x[1, :50], x[0, :50], x[1, 50:], x[0, 50:]]), rows)
    assert torch.allclose(packed, torch.stack([out[1, :50], out[0, :50], out[1, 50:], out[0, 50:]]), atol=1e-5)
    pred, pred_grad, mu2, _ = vae(bd, x, x[:, :10])
    assert torch.allclose(mu2, mu) and torch.allclose(pred_grad, pred[:, :10], atol=1e-6)


def test_decoder_is_twice_differentiable_in_x():
    vae = PanelVAE(SMALL)
    x = torch.rand(1, 20, 2, requires_grad=True)
    y = vae.decode(x, torch.zeros(1, 8))[..., 0]
    g = torch.autograd.grad(y.sum(), x, create_graph=True)[0]
    (g.norm(dim=-1) ** 2).sum().backward()
    assert all(p.grad is not None for p in vae.decoder.layers.parameters())


def test_kl_zero_for_standard_normal():
    assert float(kl_divergence(torch.zeros(3, 4), torch.zeros(3, 4))) == pytest.approx(0.0)
    assert float(kl_divergence(torch.ones(1, 4), torch.zeros(1, 4))) == pytest.approx(2.0)


def test_config_roundtrip_and_errors():
    cfg = VAEConfig.from_dict(SMALL)
    assert VAEConfig.from_dict(cfg.to_dict()) == cfg
    m = build_vae({"model": cfg.to_dict()})
    m2 = build_vae(cfg.to_dict())
    m2.load_state_dict(m.state_dict())
    with pytest.raises(ConfigError):
        VAEConfig.from_dict({"z_dimm": 3})
    with pytest.raises(ConfigError):
        VAEConfig.from_dict({"act": "relu"})

"""The DiT over panel tokens (sewnb.models.dit) and flow matching's pieces (sewnb.flow.path, sewnb.flow.toy)."""
import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree

import sewnb
from sewnb.core.errors import ConfigError
from sewnb.flow.path import clean_estimate, flow_loss, interpolate, sample, target_velocity, trajectory
from sewnb.flow.toy import ToyVelocity, toy_data, train_toy
from sewnb.models.dit import DiT, DiTConfig, build_dit

B, N, D = 3, 7, 5


@pytest.fixture(autouse=True)
def _seeded():
    sewnb.setup(0, verbose=False)


def _dit(cond_dim=0, randomise=True):
    """A small DiT; ``randomise`` replaces its zero-initialised (adaLN-Zero) weights by random ones."""
    torch.manual_seed(0)
    model = DiT(DiTConfig(token_dim=D, width=32, depth=2, heads=4, cond_dim=cond_dim)).eval()
    if randomise:
        with torch.no_grad():
            for p in model.parameters():
                if not p.any():
                    p.normal_(0.0, 0.3)
    return model


def _inputs(cond_dim=0):
    g = torch.Generator().manual_seed(1)
    x = torch.randn(B, N, D, generator=g)
    t = torch.rand(B, generator=g)
    mask = torch.rand(B, N, generator=g) < 0.6
    mask[:, 0] = True
    cond = torch.randn(B, cond_dim, generator=g) if cond_dim else None
    return x, t, mask, cond


# -- the DiT -----------------------------------------------------------------------------------
@pytest.mark.parametrize("with_mask", [False, True])
def test_dit_is_permutation_equivariant(with_mask):
    model = _dit(cond_dim=4)
    x, t, mask, cond = _inputs(cond_dim=4)
    m = mask if with_mask else None
    perm = torch.randperm(N, generator=torch.Generator().manual_seed(5))
    with torch.no_grad():
        out = model(x, t, mask=m, cond=cond)
        out_p = model(x[:, perm], t, mask=None if m is None else m[:, perm], cond=cond)
    assert out.abs().max() > 1e-2                        # not trivially zero
    torch.testing.assert_close(out_p, out[:, perm], atol=1e-5, rtol=0)


def test_dit_ignores_padding_slots_only_when_masked():
    model = _dit()
    x, t, mask, _ = _inputs()
    x2 = x.clone()
    x2[~mask] = 10.0 * torch.randn(int((~mask).sum()), D)   # other values in the padding slots
    with torch.no_grad():
        a, b = model(x, t, mask=mask), model(x2, t, mask=mask)
        torch.testing.assert_close(a[mask], b[mask], atol=1e-5, rtol=0)
        assert (a[~mask] == 0).all()                     # padding slots do not move
        a, b = model(x, t), model(x2, t)
    assert (a[mask] - b[mask]).abs().max() > 1e-3        # without the mask they change the real slots


def test_dit_row_without_real_slots_is_finite():
    model = _dit()
    x, t, mask, _ = _inputs()
    mask[1] = False
    with torch.no_grad():
        out = model(x, t, mask=mask)
    assert torch.isfinite(out).all() and (out[1] == 0).all()


def test_dit_starts_at_zero_and_trains():
    model = _dit(cond_dim=4, randomise=False)
    x, t, mask, cond = _inputs(cond_dim=4)
    out = model(x, t, mask=mask, cond=cond)
    assert (out == 0).all()                              # adaLN-Zero: exactly zero at initialisation
    flow_loss(model, x, mask=mask, cond=cond).backward()
    assert model.final_layer.linear.weight.grad.abs().sum() > 0   # yet it has gradients to learn from
    assert model.n_params == sum(p.numel() for p in model.parameters())


def test_dit_config_round_trip_and_rejects_unknown_keys():
    cfg = DiTConfig(token_dim=45, depth=3, cond_dim=8)
    assert DiTConfig.from_dict(cfg.to_dict()) == cfg
    assert build_dit({"model": cfg.to_dict()}).cfg == cfg
    with pytest.raises(ConfigError, match="unknown DiT config keys"):
        DiTConfig.from_dict({**cfg.to_dict(), "patch_size": 2})
    with pytest.raises(ConfigError, match="token_dim"):
        DiTConfig.from_dict({"width": 64})
    with pytest.raises(ConfigError, match="divisible"):
        DiTConfig(token_dim=4, width=30, heads=4)
    with pytest.raises(ConfigError, match="cond_dim = 0"):
        _dit()(*_inputs()[:2], cond=torch.zeros(B, 3))


# -- the path and the loss ---------------------------------------------------------------------
def _pair(dtype=torch.float64):
    g = torch.Generator().manual_seed(2)
    return (torch.randn(B, N, D, generator=g, dtype=dtype), torch.randn(B, N, D, generator=g, dtype=dtype),
            torch.rand(B, generator=g, dtype=dtype))


def test_path_pieces():
    x0, x1, t = _pair()
    x_t = interpolate(x0, x1, t)
    torch.testing.assert_close(interpolate(x0, x1, 0.0), x0)
    torch.testing.assert_close(interpolate(x0, x1, 1.0), x1)
    torch.testing.assert_close(x_t[1], (1 - t[1]) * x0[1] + t[1] * x1[1])
    torch.testing.assert_close(clean_estimate(x_t, target_velocity(x0, x1), t), x1)


def test_flow_loss_of_an_oracle_is_zero_and_of_zeros_is_the_mse():
    x0, x1, t = _pair()
    oracle = lambda x_t, tt, mask=None, cond=None: target_velocity(x0, x1)
    assert float(flow_loss(oracle, x1, x0=x0, t=t)) < 1e-10
    # the same oracle from x_t alone: x1 - x0 = (x_t - x0) / t, exact up to rounding in float64
    from_x_t = lambda x_t, tt, mask=None, cond=None: (x_t - x0) / tt.view(-1, 1, 1)
    assert float(flow_loss(from_x_t, x1, x0=x0, t=t)) < 1e-10
    zero = lambda x_t, tt, mask=None, cond=None: torch.zeros_like(x_t)
    err = (x1 - x0) ** 2
    torch.testing.assert_close(flow_loss(zero, x1, x0=x0, t=t), err.mean())
    mask = torch.ones(B, N, dtype=torch.bool)
    mask[:, 4:] = False
    torch.testing.assert_close(flow_loss(zero, x1, x0=x0, t=t, mask=mask), err[:, :4].mean())
    w = torch.zeros(B, N, 1, dtype=x1.dtype)
    w[0, 2] = 3.0
    w[2, 5] = 1.0                                          # per-slot weights count once per channel
    torch.testing.assert_close(flow_loss(zero, x1, x0=x0, t=t, weight=w),
                               (3 * err[0, 2].sum() + err[2, 5].sum()) / (4 * D))
    torch.testing.assert_close(flow_loss(zero, x1, x0=x0, t=t, weight=w, mask=mask), err[0, 2].mean())
    # entries with weight 0 do not count, whatever the model outputs there
    spoil = lambda x_t, tt, mask=None, cond=None: torch.where(w > 0, target_velocity(x0, x1), 1e3)
    assert float(flow_loss(spoil, x1, x0=x0, t=t, weight=w)) < 1e-10


def test_flow_loss_draws_t_and_noise_from_the_generator():
    _, x1, _ = _pair()
    zero = lambda x_t, tt, mask=None, cond=None: torch.zeros_like(x_t)
    a = flow_loss(zero, x1, generator=torch.Generator().manual_seed(4))
    b = flow_loss(zero, x1, generator=torch.Generator().manual_seed(4))
    c = flow_loss(zero, x1, generator=torch.Generator().manual_seed(5))
    assert float(a) == float(b) != float(c)


# -- the samplers ------------------------------------------------------------------------------
def _point_mass(x1_star):
    """The exact velocity field that carries every point to ``x1_star`` by t = 1."""
    return lambda x, t, mask=None, cond=None: (x1_star - x) / (1 - t).view(-1, *([1] * (x.dim() - 1)))


@pytest.mark.parametrize("method", ["euler", "midpoint"])
def test_samplers_reach_a_point_mass(method):
    x1_star = torch.tensor([[1.5, -2.0], [0.25, 3.0]])
    calls = []
    x = sample(_point_mass(x1_star), (2, 2), steps=8, method=method, generator=torch.Generator().manual_seed(0),
               callback=lambda i, t, x_t, v, x1_hat: calls.append((i, t, x1_hat)))
    torch.testing.assert_close(x, x1_star, atol=1e-5, rtol=0)
    assert [c[0] for c in calls] == list(range(8))
    ts = [c[1] for c in calls]
    assert ts[0] == 0.0 and all(a < b for a, b in zip(ts, ts[1:])) and ts[-1] < 1.0
    for _, _, x1_hat in calls:
        torch.testing.assert_close(x1_hat, x1_star, atol=1e-5, rtol=0)


def test_trajectory_and_bad_method():
    x1_star = torch.tensor([[1.0, 2.0]])
    x0 = torch.zeros(1, 2)
    traj = trajectory(_point_mass(x1_star), (1, 2), steps=4, x0=x0)
    assert len(traj) == 5 and [round(e[0], 6) for e in traj] == [0.0, 0.25, 0.5, 0.75, 1.0]
    torch.testing.assert_close(traj[2][1], 0.5 * x1_star)   # the straight line, halfway
    torch.testing.assert_close(traj[-1][1], x1_star)
    with pytest.raises(ConfigError, match="unknown sampling method"):
        sample(_point_mass(x1_star), (1, 2), method="rk4")


def test_dit_sampling_with_a_mask_keeps_padding_fixed():
    model = _dit()
    _, _, mask, _ = _inputs()
    x0 = torch.randn(B, N, D, generator=torch.Generator().manual_seed(3))
    x = sample(model, (B, N, D), steps=3, method="midpoint", x0=x0, mask=mask)
    assert torch.isfinite(x).all() and torch.equal(x[~mask], x0[~mask]) and not torch.equal(x[mask], x0[mask])


# -- the 2D toy --------------------------------------------------------------------------------
def test_toy_data_and_velocity_signature():
    for kind in ("moons", "gaussians"):
        a = toy_data(500, kind, seed=3)
        assert a.shape == (500, 2) and np.array_equal(a, toy_data(500, kind, seed=3))
        assert np.abs(a).max() < 3.0 and a.std() > 0.5
    with pytest.raises(ConfigError):
        toy_data(5, "spirals")
    v = ToyVelocity()(torch.zeros(4, 3, 2), torch.rand(4))   # any leading shape, t per sample
    assert v.shape == (4, 3, 2)


@pytest.mark.parametrize("kind", ["moons", "gaussians"])
def test_train_toy_learns_the_data(kind):
    model, losses = train_toy(kind, steps=400, seed=0)
    assert len(losses) == 400 and np.mean(losses[-50:]) < np.mean(losses[:50])
    x0 = torch.randn(1000, 2, generator=torch.Generator().manual_seed(1))
    x = sample(model, (1000, 2), steps=30, x0=x0)
    tree = cKDTree(toy_data(5000, kind, seed=7))
    before, after = tree.query(x0.numpy())[0].mean(), tree.query(x.numpy())[0].mean()
    assert after < 0.5 * before, (before, after)

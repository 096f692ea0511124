"""Notebook 03 (the panel VAE): the KL term of a diagonal Gaussian, the reparameterisation, d_p from a heatmap."""
from __future__ import annotations

from .base import Exercise, Mistake, close_to, register


def _gauss_given():
    import torch

    g = torch.Generator().manual_seed(3)
    mu = torch.randn(4, 6, generator=g, dtype=torch.float64)
    logvar = 0.8 * torch.randn(4, 6, generator=g, dtype=torch.float64)
    return {"mu": mu, "logvar": logvar}


def _kl(mu, logvar):
    from ..models.vae import kl_divergence

    return float(kl_divergence(mu, logvar))


def _kl_terms(mu, logvar):
    return -0.5 * (1 + logvar - mu ** 2 - logvar.exp())


register(Exercise(
    "03.1", "KL(N(μ, σ²) ‖ N(0, I)) of a diagonal Gaussian: summed over the latent dims, averaged over the batch.",
    _gauss_given, _kl, close_to("the KL divergence", rtol=1e-9),
    mistakes=(
        Mistake("A KL divergence is never negative: check the overall sign.", lambda mu, logvar: -_kl(mu, logvar)),
        Mistake("logvar is log σ², not log σ: σ² = exp(logvar).",
                lambda mu, logvar: float((-0.5 * (1 + 2 * logvar - mu ** 2 - (2 * logvar).exp())).sum(-1).mean())),
        Mistake("Sum over the latent dimensions, then average over the batch (not the other way round).",
                lambda mu, logvar: float(_kl_terms(mu, logvar).mean())),
        Mistake("Average over the batch instead of summing over it.",
                lambda mu, logvar: float(_kl_terms(mu, logvar).sum())),
        Mistake("Mind the factor ½ in front of the sum.", lambda mu, logvar: 2 * _kl(mu, logvar)),
    ),
    note="sewnb.models.vae.kl_divergence is the same line; the VAE weights it by λ_kl = 1e-5.",
))


def _reparam_given():
    import torch

    d = _gauss_given()
    with torch.random.fork_rng():
        torch.manual_seed(11)
        d["eps"] = torch.randn_like(d["mu"])
    return d


def _reparam(mu, logvar, eps):
    import torch

    from ..models.vae import PanelVAE

    with torch.random.fork_rng():
        torch.manual_seed(11)          # the same draw as eps
        return PanelVAE.reparameterize(mu, logvar)


register(Exercise(
    "03.2", "The reparameterisation trick: a latent sample z from μ, log σ² and a standard normal draw ε.",
    _reparam_given, _reparam, close_to("z", rtol=1e-9, atol=1e-12),
    mistakes=(
        Mistake("ε is scaled by the standard deviation σ, not by the variance σ².",
                lambda mu, logvar, eps: mu + eps * logvar.exp()),
        Mistake("σ = exp(½ logvar): you used ½ logvar itself.", lambda mu, logvar, eps: mu + eps * 0.5 * logvar),
        Mistake("ε is scaled and then added to μ.", lambda mu, logvar, eps: mu * eps * (0.5 * logvar).exp()),
    ),
    note="z stays differentiable in μ and log σ²: the randomness sits in ε alone.",
))


def _heat_given():
    import torch

    g = torch.Generator().manual_seed(5)
    return {"logit": 4.0 * torch.randn(12, generator=g, dtype=torch.float64) - 2.0, "sigma": 0.025}


def _log_sigmoid(x):
    import torch

    return torch.nn.functional.logsigmoid(x)


def _heat_dp(logit, sigma):
    from ..models.vae import heatmap_distance

    return heatmap_distance(logit, sigma)


register(Exercise(
    "03.3", "The grid decoder's endpoint distance: d_p from heatmap logits ℓ, where h = sigmoid(ℓ) = exp(-d_p² / 2σ²).",
    _heat_given, _heat_dp, close_to("d_p", rtol=1e-6, atol=1e-7),
    mistakes=(
        Mistake("h is sigmoid(ℓ), not ℓ itself: apply the sigmoid first.",
                lambda logit, sigma: sigma * (2 * logit.abs()).sqrt()),
        Mistake("Solve h = exp(-d²/2σ²) for d: d = σ √(−2 ln h) — the square root is missing.",
                lambda logit, sigma: -2 * sigma * _log_sigmoid(logit)),
        Mistake("Mind the factor 2 inside the root: d² = −2σ² ln h.",
                lambda logit, sigma: sigma * (-_log_sigmoid(logit)).sqrt()),
    ),
    note="−ln sigmoid(ℓ) = softplus(−ℓ) is the stable form: sewnb.models.vae.heatmap_distance is σ √(2 softplus(−ℓ)).",
))

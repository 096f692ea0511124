"""Point Transformer (Zhao et al. 2021), pure torch, CPU friendly.

The paper encodes each panel's boundary points with a point transformer [Sec. 3.1]; the
stitch model encodes edge point sets with one [Sec. 3.3]. The pieces:

* :class:`PointTransformerLayer` -- *vector* self-attention over the k nearest neighbours
  ``y_i = sum_j softmax_j(gamma(phi(x_i) - psi(x_j) + delta_ij)) * (alpha(x_j) + delta_ij)``
  with the relative position encoding ``delta_ij = theta(p_i - p_j)`` (an MLP). The softmax
  runs over the k neighbours *per channel* (vector, not scalar, attention).
* :class:`PointTransformerBlock` -- linear in, the layer, linear out, residual.
* :class:`TransitionDown` -- farthest-point sampling to N/stride centres, an MLP on
  ``[p_j - p_i, x_j]`` for the k nearest input points of each centre, max-pooled.
* :class:`PointTransformerEncoder` -- embed, blocks and transitions, global mean+max pool.

Everything works on batches ``(B, N, D)`` of equal-size point sets; kNN is a dense ``cdist``
+ ``topk`` (fine for the few hundred points per set used here), FPS is a loop over centres
vectorised over the batch. Points may be 2D or 3D (``dim``).
"""
from __future__ import annotations

import torch
from torch import nn


def gather_points(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """``x`` (B, N, C), ``idx`` (B, M) or (B, M, k) -> (B, M, C) or (B, M, k, C)."""
    b = torch.arange(x.shape[0], device=x.device).view(-1, *([1] * (idx.dim() - 1)))
    return x[b, idx]


def knn(query: torch.Tensor, points: torch.Tensor, k: int) -> torch.Tensor:
    """Indices (B, M, k) of the k nearest ``points`` (B, N, D) of each ``query`` (B, M, D),
    nearest first (a query that is also a point finds itself first)."""
    k = min(k, points.shape[1])
    d = torch.cdist(query, points)
    return d.topk(k, dim=-1, largest=False).indices


def farthest_point_sample(p: torch.Tensor, m: int) -> torch.Tensor:
    """Indices (B, m) of ``m`` farthest-point samples of ``p`` (B, N, D), starting at index 0
    (deterministic)."""
    B, N, _ = p.shape
    m = min(m, N)
    idx = torch.zeros(B, m, dtype=torch.long, device=p.device)
    dist = torch.full((B, N), float("inf"), device=p.device, dtype=p.dtype)
    far = torch.zeros(B, dtype=torch.long, device=p.device)
    ar = torch.arange(B, device=p.device)
    for i in range(m):
        idx[:, i] = far
        c = p[ar, far].unsqueeze(1)  # (B,1,D)
        dist = torch.minimum(dist, ((p - c) ** 2).sum(-1))
        far = dist.argmax(-1)
    return idx


def mlp(*sizes: int, act=nn.ReLU, last_act: bool = False) -> nn.Sequential:
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or last_act:
            layers.append(act())
    return nn.Sequential(*layers)


class PointTransformerLayer(nn.Module):
    """Vector attention over k nearest neighbours (Zhao et al. 2021, Eq. 3-4)."""

    def __init__(self, channels: int, k: int = 16, dim: int = 2):
        super().__init__()
        self.k = k
        self.phi = nn.Linear(channels, channels)    # query
        self.psi = nn.Linear(channels, channels)    # key
        self.alpha = nn.Linear(channels, channels)  # value
        self.theta = mlp(dim, channels, channels)    # delta = theta(p_i - p_j)
        self.gamma = mlp(channels, channels, channels)  # attention-weight MLP

    def forward(self, x: torch.Tensor, p: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        if idx is None:
            idx = knn(p, p, self.k)
        q = self.phi(x).unsqueeze(2)                          # (B,N,1,C)
        kj = gather_points(self.psi(x), idx)                  # (B,N,k,C)
        vj = gather_points(self.alpha(x), idx)                # (B,N,k,C)
        delta = self.theta(p.unsqueeze(2) - gather_points(p, idx))  # (B,N,k,C)
        w = torch.softmax(self.gamma(q - kj + delta), dim=2)  # per channel over the k neighbours
        return (w * (vj + delta)).sum(2)


class PointTransformerBlock(nn.Module):
    """Linear -> vector attention -> Linear, with a residual connection (Zhao et al. Fig. 4a)."""

    def __init__(self, channels: int, k: int = 16, dim: int = 2):
        super().__init__()
        self.lin_in = nn.Linear(channels, channels)
        self.attn = PointTransformerLayer(channels, k, dim)
        self.lin_out = nn.Linear(channels, channels)
        self.norm1 = nn.LayerNorm(channels)
        self.norm2 = nn.LayerNorm(channels)

    def forward(self, x, p, idx=None):
        h = torch.relu(self.norm1(self.lin_in(x)))
        h = torch.relu(self.norm2(self.attn(h, p, idx)))
        return x + self.lin_out(h)


class TransitionDown(nn.Module):
    """FPS to ``N // stride`` centres, kNN grouping, MLP on ``[p_j - p_i, x_j]``, max pool."""

    def __init__(self, c_in: int, c_out: int, stride: int = 4, k: int = 16, dim: int = 2):
        super().__init__()
        self.stride, self.k = stride, k
        self.mlp = mlp(dim + c_in, c_out, c_out, last_act=True)

    def forward(self, x, p):
        m = max(1, p.shape[1] // self.stride)
        centres = farthest_point_sample(p, m)
        pc = gather_points(p, centres)                        # (B,m,D)
        idx = knn(pc, p, self.k)                              # (B,m,k)
        rel = gather_points(p, idx) - pc.unsqueeze(2)
        h = self.mlp(torch.cat([rel, gather_points(x, idx)], dim=-1))
        return h.max(dim=2).values, pc


class PointTransformerEncoder(nn.Module):
    """Point set (B, N, dim + in_features) -> global feature (B, out_dim).

    The first ``dim`` numbers of a point are its position (neighbourhoods, relative positions);
    ``in_features`` more (default none) enter the first embedding only.

    ``channels`` lists the width of each stage; between stages a :class:`TransitionDown`
    reduces the points by ``stride``. Each stage has ``blocks_per_stage`` blocks (sharing one
    kNN graph). The global feature is ``[mean, max]`` over the last stage's points, then an MLP.
    """

    def __init__(self, out_dim: int, channels=(32, 64, 128), k: int = 16, stride: int = 4,
                 blocks_per_stage: int = 1, dim: int = 2, in_features: int = 0):
        super().__init__()
        self.k, self.dim = k, dim
        self.embed = mlp(dim + in_features, channels[0], channels[0], last_act=True)
        self.stages = nn.ModuleList()
        self.downs = nn.ModuleList()
        for i, c in enumerate(channels):
            if i > 0:
                self.downs.append(TransitionDown(channels[i - 1], c, stride, k, dim))
            self.stages.append(nn.ModuleList(PointTransformerBlock(c, k, dim) for _ in range(blocks_per_stage)))
        self.head = mlp(2 * channels[-1], channels[-1], out_dim)

    def forward(self, p: torch.Tensor) -> torch.Tensor:
        x = self.embed(p)
        p = p[..., : self.dim]
        for i, blocks in enumerate(self.stages):
            if i > 0:
                x, p = self.downs[i - 1](x, p)
            idx = knn(p, p, self.k)
            for blk in blocks:
                x = blk(x, p, idx)
        g = torch.cat([x.mean(1), x.max(1).values], dim=-1)
        return self.head(g)

"""Pattern completion end to end: given panels → recovered latents → guided flow → decoded,
stitched sewing pattern (paper §4.3).

:func:`complete_pattern` keeps the named panels of a GarmentCode pattern (their outlines, corners,
frames and 3D placements are all known) and any drawn outlines (a mask: only the shape and size
are known, the flow places the panel), and completes the rest. It returns :class:`Completion`
objects; :func:`complete` is the core that takes given tokens.

The written pattern holds the given panels and the completed ones. ``keep="original"`` (the
default) puts the user's own panels into it unchanged: a designer's panels are not redrawn by the
decoder (the stitcher may still split one of their edges in two where it sews that edge to two
others, notebook 06; the outline stays the same). ``keep="decoded"`` writes what the flow's given
slots decode to, the number that ``evaluate complete`` reports as given-panel fidelity. Completed panels are named
``added_00``, ``added_01``, …; stitches come from the flow bundle's stitcher (the stitch model).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from ..core.errors import ConfigError, PatternError
from ..flow.tokens import panel_placement
from .guide import Given, GuideConfig, candidate_counts, guided_sample
from .recover import RecoverConfig, contour_of_panel, recover_latents

KEEP = ("original", "decoded")


@dataclass
class Completion:
    """One completed garment: ``pattern`` (None when no panel decoded), ``given`` (slot → given
    panel name for the first m slots), ``count`` (slots sampled), ``residual`` (the count rule's
    score), ``tokens`` (max_panels, D) standardised, ``failed`` (panels that did not decode)."""

    pattern: object
    given: list
    count: int
    residual: float
    tokens: np.ndarray
    failed: list = field(default_factory=list)
    recovered: object = None
    raw: object = None  # the decoded pattern as the flow drew it: slot j is panel_{j:02d}, no stitches


def mean_latent(bundle) -> np.ndarray:
    """The mean latent of the flow's training panels (the token statistics' mean of the z channels)."""
    return np.asarray(bundle.stats.mean[bundle.layout.slice("z")], np.float64)


def given_tokens(bundle, z, frames=None, placements=None, centre_known: bool = True) -> Given:
    """Standardised tokens of m given panels and their known channels: ``z`` (m, z_dim) always;
    ``frames`` (m, 3) ``[cx, cy, scale]`` (the centre only when ``centre_known``: a drawn outline
    has a size but no position in a garment); ``placements``: None, or ``(T (m, 3), q (m, 4))``."""
    L, st = bundle.layout, bundle.stats
    z = np.asarray(z, np.float64)
    m = len(z)
    raw = np.tile(st.mean, (m, 1))
    known = np.zeros((m, L.dim))
    raw[:, L.slice("z")] = z
    known[:, L.slice("z")] = 1.0
    if frames is not None:
        f = np.asarray(frames, np.float64)
        fs = L.slice("frame")
        raw[:, fs.start + 2] = np.log(f[:, 2])
        known[:, fs.start + 2] = 1.0
        if centre_known:
            raw[:, fs.start:fs.start + 2] = f[:, :2]
            known[:, fs.start:fs.start + 2] = 1.0
    if placements is not None:
        T, q = (np.asarray(a, np.float64) for a in placements)
        raw[:, L.slice("T")], raw[:, L.slice("q")] = T, q
        known[:, L.slice("T")] = known[:, L.slice("q")] = 1.0
    x = (raw - st.mean) / st.std
    x[:, -1] = 1.0
    return Given(torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(known, dtype=torch.float32))


def complete(bundle, given: Given, names, n: int = 1, seed: int = 0, guide: GuideConfig | None = None,
             originals: dict | None = None, prefix: str = "completed", guided: bool = True,
             count: int | None = None) -> list[Completion]:
    """``n`` completions of the given tokens; ``names`` are the given panels' names (slot order),
    ``originals`` maps a name to the user's own Panel (written instead of its decoded slot).
    ``count`` fixes the panel count instead of the count rule (the evaluation's oracle row)."""
    from ..flow.decode import add_stitches, decode_tokens

    cfg = guide or GuideConfig()
    hist = bundle.info.config["tokens"]["panel_counts"]
    rng = np.random.default_rng([int(seed), 23])
    out = []
    for k in range(int(n)):
        if count is not None:
            counts = np.array([int(count)])
        elif cfg.count == "learned":
            from .count import count_distribution, load_count

            p = count_distribution(*load_count(cfg.count_checkpoint), bundle, given, given.m)
            counts = np.array([1 + rng.choice(len(p), p=p)])
        else:
            counts = candidate_counts(hist, given.m, bundle.max_panels, cfg.count, cfg.max_candidates, rng)
        if not len(counts):
            raise ConfigError(f"{given.m} given panels fill every one of the flow's {bundle.max_panels} slots")
        g = torch.Generator().manual_seed(int(seed) * 1000 + k)
        x, residual = guided_sample(bundle.model, given, counts, bundle.max_panels, cfg, generator=g, guide=guided)
        best = int(torch.argmin(residual))
        d, = decode_tokens(x[best:best + 1].numpy(), bundle.vae, bundle.stats, bundle.layout,
                           bundle.sampling.get("threshold", 0.0), stitch=False, names=[f"{prefix}_{seed}_{k:02d}"])
        pattern = _named(d["pattern"], list(names), originals, int(counts[best])) if d["pattern"] is not None else None
        if pattern is not None and bundle.stitcher:  # True: the geometric baseline, as in decode_tokens
            pattern = bundle.stitcher(pattern) if callable(bundle.stitcher) else add_stitches(pattern)
        out.append(Completion(pattern, list(names), int(counts[best]), float(residual[best]), x[best].numpy(),
                              d["failed"], raw=d["pattern"]))
    return out


def _named(pattern, names: list, originals: dict | None, n_slots: int):
    """Slot j < m → the given name (the user's panel when ``originals`` has it), later slots → added_XX.
    A slot whose panel did not decode is left out (it is listed in ``Completion.failed``)."""
    from ..pattern import Pattern

    panels, added = {}, 0
    for j in range(n_slots):
        key = f"panel_{j:02d}"
        if j < len(names) and originals is not None and names[j] in originals:
            panels[names[j]] = originals[names[j]].copy()
        elif key in pattern.panels:
            name = names[j] if j < len(names) else f"added_{added:02d}"
            panels[name] = pattern.panels[key]
            panels[name].name = name
        added += j >= len(names)
    return Pattern(pattern.name, panels, [], dict(pattern.meta))


def given_of_pattern(bundle, pattern, keep_names, recover: RecoverConfig | None = None, use_placement: bool = True):
    """``(Given, Recovered, panels)`` of the panels ``keep_names`` of a pattern: latents recovered
    from their outlines and corners, frames from their outlines, placements from the spec."""
    keep_names = list(dict.fromkeys(keep_names))
    missing = [k for k in keep_names if k not in pattern.panels]
    if missing:
        raise PatternError(f"pattern {pattern.name!r} has no panel {missing[0]!r} (it has "
                           f"{', '.join(pattern.panel_order)})", panel=missing[0])
    if not keep_names:
        raise ConfigError("completion needs at least one given panel")
    panels = [pattern.panels[k] for k in keep_names]
    rec = recover_latents(bundle.vae, [contour_of_panel(p) for p in panels], mean_latent(bundle),
                          [p.endpoints() for p in panels], recover)
    placements = None
    if use_placement:
        T, q = (np.array(a) for a in zip(*(panel_placement(p) for p in panels)))
        placements = (T, q)
    return given_tokens(bundle, rec.z, rec.frames, placements), rec, panels


def given_of_drawn(bundle, contours, recover: RecoverConfig | None = None):
    """``(Given, Recovered)`` of panels given by outlines alone (cm): their shape and size are known,
    the flow chooses their position in the panel frame and their 3D placement."""
    rec = recover_latents(bundle.vae, list(contours), mean_latent(bundle), None, recover)
    return given_tokens(bundle, rec.z, rec.frames, None, centre_known=False), rec


def complete_pattern(bundle, pattern=None, keep_names=(), drawn=(), n: int = 1, seed: int = 0,
                     keep: str = "original", recover: RecoverConfig | None = None,
                     guide: GuideConfig | None = None) -> list[Completion]:
    """Complete a garment ``n`` times (different noise) around the panels ``keep_names`` of a
    :class:`sewnb.pattern.Pattern` (outline, corners, frame and placement known) and the ``drawn``
    outlines (cm; shape and size known), named ``drawn_00``, ``drawn_01``, …"""
    if keep not in KEEP:
        raise ConfigError(f"keep must be one of {KEEP}, got {keep!r}")
    parts, names, originals, recovered = [], [], {}, []
    if pattern is not None and len(keep_names):
        given, rec, panels = given_of_pattern(bundle, pattern, keep_names, recover)
        parts.append(given)
        names += [p.name for p in panels]
        recovered.append(rec)
        if keep == "original":
            originals = {p.name: p for p in panels}
    drawn = list(drawn)
    if drawn:
        given, rec = given_of_drawn(bundle, drawn, recover)
        parts.append(given)
        names += [f"drawn_{i:02d}" for i in range(len(drawn))]
        recovered.append(rec)
    if not parts:
        raise ConfigError("completion needs at least one given panel (kept or drawn)")
    given = Given(torch.cat([g.x for g in parts]), torch.cat([g.w for g in parts]))
    prefix = f"{pattern.name}_completed" if pattern is not None else "drawn_completed"
    out = complete(bundle, given, names, n, seed, guide, originals or None, prefix=prefix)
    for c in out:
        c.recovered = recovered
    return out


__all__ = ["Completion", "KEEP", "mean_latent", "given_tokens", "given_of_pattern", "given_of_drawn", "complete",
           "complete_pattern"]

"""Source of notebooks/08_image_estimation.ipynb: `python -m tools.notebooks.make_08_image_estimation`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 08 · Sewing patterns from an image (Sec. 4.1)

    **Aim.** Given a picture of a garment on a body, recover its sewing pattern: the panels, where
    they sit on the body and how they are sewn. The flow model of notebook 05 already knows what
    garments look like as sets of panel tokens; here it learns to read an image and generate the
    garment *in that image*. The estimate is a distribution, so one image can give several
    patterns; we score the most likely one against a direct regressor (in the spirit of
    Sewformer) and against what a perfect latent estimate would score.
    """),
    code("""
    import sewnb; env = sewnb.setup(seed=0)
    """),
    code("""
    %matplotlib inline
    import json
    import numpy as np
    import matplotlib.pyplot as plt
    import torch
    from sewnb.estimation import evaluate as EV
    from sewnb.estimation.estimate import count_probabilities, estimate_patterns, estimate_tokens, load_estimator
    from sewnb.estimation.pairs import VIEWS, load_pairs, sheet_channels
    from sewnb.pattern import load_pattern
    from sewnb.widgets.estimate import draw_flat, shaded_views
    from sewnb.widgets.table import show
    """),
    md(r"""
    ## Theory

    ### Conditional flow matching

    $$\mathcal L(\theta) = \mathbb E_{t,\,X_0,\,(X_1, I)} \big\| U_\theta(X_t, t \mid I) - (X_1 - X_0) \big\|^2,
    \qquad X_t = (1 - t) X_0 + t X_1$$

    The loss of notebook 05 with one change: every velocity evaluation also sees the image $I$ of
    the garment $X_1$. Pairs $(X_1, I)$ come from draping generated garments and rendering them, so
    the true pattern of every training image is known. Sampling is unchanged: integrate from noise
    $X_0$ to $t = 1$, now with the image fixed.
    """),
    md(r"""
    ### How the image enters the DiT

    $$h^{(\ell+1)} = \mathrm{Block}\big([\,h_{\text{panels}}^{(\ell)};\ h_{\text{patches}}^{(\ell)}\,]\big),
    \qquad h_{\text{panels}} \mathrel{+}= \mathrm{softmax}\!\Big(\tfrac{Q K_g^\top}{\sqrt d}\Big) V_g$$

    Two routes, as in the paper. *Pixel-level patch tokens* (a 8 × 8 grid of image features) are
    concatenated with the noisy panel tokens, so self-attention lets every panel look at every
    part of the image. A *global embedding* (a few tokens summarising the whole image: which kind
    of garment) is read by a cross-attention branch in every block. The paper uses frozen DINOv3
    and CLIP features; here a small convolutional encoder is trained with the flow, behind the same
    interface, so a user with local foundation weights can swap them in
    (`sewnb.models.image_encoder`).
    """),
    md(r"""
    ### The panel count, and how a garment is scored

    $$n^\star = \arg\max_n\, p_\phi(n \mid I), \qquad
    \text{IoU}(\hat G, G) = \frac{1}{\max(|\hat G|, |G|)} \sum_{(i, j) \in \text{match}} \text{IoU}(\hat P_i, P_j)$$

    An image fixes how many panels the garment has, so a small head on the global embedding
    predicts it; the flow then generates that many panels. Predicted and true panels are matched by
    the Hungarian assignment; dividing by the larger count makes an extra or a missing panel count
    as IoU 0. The *ceiling* decodes the true garment's own tokens with the same VAE: the score a
    perfect estimate of the latents would get.
    """),
    md("""
    ## Practical 1: an (image, pattern) pair

    `python -m sewnb pairs --data DIR --out OUT` drapes every garment of a folder on the default
    body, leaves out those that fail the draping checks of notebook 07, and renders the rest from
    the front and the back, shaded and as normal maps, into one *view sheet*. A few test pairs ship
    in `data_samples/pairs/`.
    """),
    code("""
    pairs = load_pairs(sewnb.data_dir() / "pairs", "test")
    i = 0
    sheet, truth = pairs.sheets[i], load_pattern(pairs.specs[i])
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.6))
    ax[0].imshow(sheet); ax[0].set_axis_off()
    ax[0].set_title("view sheet: " + ", ".join(f"{m} {v}" for m, v in VIEWS), fontsize=8)
    draw_flat(truth, ax[1], f"its pattern: {truth.n_panels} panels, {len(truth.stitches)} stitches", colour="0.35")
    plt.tight_layout(); plt.show()
    x = sheet_channels(sheet)
    assert x.shape == (12, 128, 128) and 0.0 <= x.min() and x.max() <= 1.0
    """),
    md("""
    ## Practical 2: what the model reads from the image

    The shipped `estimate_tutorial` checkpoint (its training command is in its `metrics.json`).
    First the count head: a probability for every panel count.
    """),
    code("""
    est = load_estimator("estimate_tutorial")
    probs = count_probabilities(est, pairs.sheets[:1])[0]
    plt.figure(figsize=(6, 2.6))
    plt.bar(np.arange(len(probs)), probs); plt.axvline(truth.n_panels, color="tab:red", ls="--", label="true count")
    plt.xlabel("panel count n"); plt.ylabel(r"$p(n \\mid I)$"); plt.legend(); plt.show()
    assert abs(probs.sum() - 1) < 1e-5
    """),
    md("""
    ## Practical 3: estimate a pattern, drape it, compare

    One estimate with the most likely count, decoded by the VAE and sewn by the stitch model of
    notebook 06. Draping it on the body and rendering it the same way closes the loop: the render
    of the estimate should look like the input.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    import time
    t0 = time.perf_counter()
    d, = estimate_patterns(est, pairs.sheets[:1], pairs.names[:1])
    seconds = time.perf_counter() - t0
    estimate = d["pattern"]
    score = EV.score_garment(estimate, truth)
    show([{"": "estimate", "panels": estimate.n_panels, "stitches": len(estimate.stitches), "Panel IoU": score["iou"],
           "Trans L2 (cm)": score["trans_cm"], "stitch F1": score["f1"], "seconds": seconds},
          {"": "true", "panels": truth.n_panels, "stitches": len(truth.stitches)}])
    sewnb.key("estimate Panel IoU (one image)", score["iou"], "{:.3f}");
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.estimation.pairs import render_sheet
    from sewnb.sim import dsr
    from sewnb.sim.body import drape_body
    from sewnb.sim.config import DrapeConfig
    from sewnb.sim.drape import place_and_drape
    from sewnb.sim.panel_mesh import garment_mesh
    from sewnb.widgets import drape as dd
    res_cm = 3.0
    gm = garment_mesh(estimate, res_cm)
    body = drape_body(gm.panel_names)
    grid = body.grid(1.0)
    gm, result = place_and_drape(gm, body, grid, DrapeConfig(resolution=res_cm))
    row = dsr.check(gm, result, grid, dsr.Thresholds(resolution=res_cm), body=body)
    again = render_sheet(dd.garment_trimesh(gm, result.x), body.mesh(2.0), 128)
    fig, ax = plt.subplots(1, 2, figsize=(10, 2.8))
    ax[0].imshow(shaded_views(sheet)); ax[0].set_title("input"); ax[0].axis("off")
    ax[1].imshow(shaded_views(again)); ax[1].set_title("the estimate, draped and rendered"); ax[1].axis("off")
    plt.tight_layout(); plt.show()
    print("draping failures of the estimate:", row["failures"] or "none")
    """),
    md("""
    ## Practical 4: the estimate is a distribution

    Drawing the panel count from $p(n \\mid I)$ and the noise from other seeds gives other
    patterns for the same image. Where the image is unambiguous they agree; where it is not (a
    back view hides a slit, a cuff is small), they differ.
    """),
    code("""
    samples = estimate_patterns(est, pairs.sheets[:1], pairs.names[:1], 3, seed=1, count="sample", stitch=False)
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.4))
    for a, s in zip(ax, samples):
        sc = EV.score_garment(s["pattern"], truth)
        draw_flat(s["pattern"], a, f"{s['pattern'].n_panels if s['pattern'] else 0} panels, IoU {sc['iou']:.2f}")
    plt.tight_layout(); plt.show()
    assert len(samples) == 3
    """),
    md("""
    ## Widget: pick an image, estimate

    Choose a test image and a seed and press **estimate**: the input, the estimate (the count drawn
    from the count head) and the true pattern.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.widgets.estimate import estimate_widget
    w, explorer = estimate_widget(est, pairs)
    w
    """),
    code("""
    explorer.run(min(1, len(pairs) - 1), seed=3)
    assert explorer.n_updates == 2 and explorer.state["panels"] > 0
    """),
    md("""
    ## Measured: ours, the baseline and the ceiling

    `python -m sewnb evaluate estimate --data DIR` scores every test image with the three methods
    on the same images. Here it runs on the shipped test pairs; below it, the stored run on the
    held-out pairs (`benchmarks/RESULTS.md` has its command, and the run on real GarmentCode
    garments).
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    reg = load_estimator("regressor_tutorial")
    live = EV.evaluate_estimate(est, reg, sewnb.data_dir() / "pairs", "test", limit=sewnb.by_mode(quick=2, full=6),
                                progress=False)
    cols = ("method", "garments", "panel_iou", "trans_l2_cm", "rot_l2", "panel_acc", "edge_acc", "stitch_f1")
    show([{c: r[c] for c in cols} for r in live["rows"]])
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.core.config import REPO_DIR
    stored = REPO_DIR / "benchmarks" / "results" / "estimate" / "eval_test.json"
    if stored.exists():
        d = json.loads(stored.read_text())
        cols = ("garments", "panel_iou", "trans_l2_cm", "rot_l2", "panel_acc", "edge_acc", "stitch_f1", "dsr")
        show([{"method": m, **{c: d.get(f"{m}/{c}") for c in cols}} for m in ("ours", "baseline", "ceiling")])
    else:
        print("no stored evaluation")
    """),
    md(r"""
    ## Discussion

    **What to take away.**

    * Estimation is *conditional generation*: the same token space, the same decoder and the same
      stitch model as unconditional sampling; only the velocity sees the image. Starting from the
      unconditional flow's weights, the image has only to narrow the distribution down.
    * The ceiling separates two errors: what the representation loses (the VAE round trip, notebook
      03) and what the estimate loses. No estimator can beat the ceiling's edge counts.
    * A direct regressor outputs one average answer; where an image is ambiguous, the average of
      two plausible patterns is often neither.
    """),
    md(r"""
    **What fails, and why.**

    * *Data.* Every training image costs a drape; on a laptop the set holds a few hundred garments,
      not the paper's hundred thousand, so the count head and the panel shapes are learnt from
      little. The image encoder is small and trained from scratch, where the paper reads images
      with frozen foundation encoders.
    * *Edge counts* inherit the VAE's limits: a panel decoded with a corner too few is wrong
      whatever the image says.
    * *Rendered, not photographed*: the images are clean renders on one body. Real photographs need
      other bodies, poses, textures and lighting in the training pairs.
    """),
    md(r"""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done.

    **Exercise 08.1 · A garment's Panel IoU.** The Hungarian matching paired some predicted panels
    with true ones; `matched_iou` holds their IoUs. The estimate has `n_pred` panels, the true
    garment `n_true`. Compute the garment's Panel IoU as defined above.
    """),
    code("""
    from sewnb import exercises

    g = exercises.given("08.1")
    matched_iou, n_pred, n_true = g["matched_iou"], g["n_pred"], g["n_true"]
    answer = None  # your code: one number
    answer = exercises.fill("08.1", answer)
    """),
    code("""
    exercises.check("08.1", answer)
    """),
    md(r"""
    **Exercise 08.2 · Rot L2.** `q_pred` and `q_true` (P × 4) are the unit quaternions of P matched
    panels' 3D rotations. Compute the mean over the panels of the sign-invariant distance
    $\min(\|q - q'\|, \|q + q'\|)$.
    """),
    code("""
    g = exercises.given("08.2")
    q_pred, q_true = g["q_pred"], g["q_true"]
    answer = None  # your code: one number
    answer = exercises.fill("08.2", answer)
    """),
    code("""
    exercises.check("08.2", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/08_image_estimation.ipynb", CELLS)

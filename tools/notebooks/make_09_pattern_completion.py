"""Source of notebooks/09_pattern_completion.ipynb: `python -m tools.notebooks.make_09_pattern_completion`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 09 · Pattern completion from partial panels (Sec. 4.3)

    **Aim.** A designer has drawn a front bodice and a sleeve and wants the rest of the garment.
    The flow model of notebook 05 knows which panels go together; here we make it generate a
    garment *around given panels*. Two steps: recover each given panel's latent from its outline
    (an optimisation through the VAE decoder), then steer the flow's sampling so that some of its
    slots end at those latents while the other slots fill in the rest of the garment. The stitch
    model of notebook 06 sews the result, and the drape of notebook 07 checks that it is a garment.
    """),
    code("""
    import sewnb; env = sewnb.setup(seed=0)
    """),
    code("""
    %matplotlib inline
    import json
    from pathlib import Path
    import numpy as np
    import matplotlib.pyplot as plt
    import torch
    from sewnb.completion import evaluate as CE
    from sewnb.completion.guide import Given, GuideConfig, guided_sample
    from sewnb.completion.pipeline import complete_pattern, mean_latent
    from sewnb.completion.recover import RecoverConfig, contour_of_mask, recover_latents
    from sewnb.flow.generate import load_flow
    from sewnb.learn.data import GCDDataset
    from sewnb.widgets.complete import draw_completion
    from sewnb.widgets.table import show
    """),
    md(r"""
    ## Theory

    ### Latent recovery

    $$\mathbf z^* = \arg\min_{\mathbf z} \sum_{\mathbf x \in \mathcal C} d_c(\mathbf x, \mathbf z)^2
     + \sum_{\mathbf q \in Q} \big(d_c(\mathbf q, \mathbf z) - s_{\mathcal C}(\mathbf q)\big)^2 + \lambda_z \|\mathbf z\|_2$$

    A given panel is an outline $\mathcal C$ (a polyline in cm, or the border of a drawn mask). Its
    latent is the one whose decoded signed distance vanishes on the outline (the first term, the
    paper's), found by Adam from the mean training latent. Points *on* $\mathcal C$ do not say which
    side is inside, so sewnb adds the outline's own signed distance $s_{\mathcal C}$ at points $Q$
    around it (the second term): no information beyond $\mathcal C$, only its inside. When the
    panel's corners are known, the endpoint field $d_p$ gets the same kind of term.
    """),
    md(r"""
    ### Guided sampling (FlowChef, Patel et al. 2025)

    $$\hat X_1 = X_t + (1 - t)\, v, \qquad X_t^* = \arg\min_{X_t} \sum_{i=1}^m \| z_{i,\hat X_1} - \mathbf z_i^* \|_2,
    \qquad X_{t+\Delta t} = X_t^* + \Delta t\, v$$

    The given panels sit in the first $m$ slots of a garment of $n$ slots (the DiT has no positional
    encoding, so which slots does not matter). At every Euler step the velocity
    $v = U_\theta(X_t, t)$ is evaluated once and held fixed; because $v$ is fixed,
    $\partial \hat X_1 / \partial X_t = I$, so the gradient steps need no backpropagation through the
    network. Only the given slots are moved; the free slots respond through attention at the next
    velocity evaluation. When a given panel's frame and 3D placement are known (a panel of a
    GarmentCode spec), they are guided the same way; a drawn mask gives only its shape and size.
    """),
    md(r"""
    ### The panel count

    $$n \sim p(n \mid \text{given panels})$$

    A subset of panels does not give the count: a sleeve belongs to a top of 6 panels or a dress of
    14. The flow model draws its count before it samples, so completion needs the distribution above:
    a small permutation-invariant network (DeepSets) trained on random subsets of the flow's training
    garments reads the given panels' frames and 3D placements and returns it
    (`sewnb.completion.count`, `python -m sewnb train count`). The evaluation compares it with two
    rules that need no training.
    """),
    md("""
    ## Practical 1: recover a panel's latent from its outline

    The shipped flow (`flow_tutorial`), its VAE and the stitch model; garments from `data_samples/`
    (generated with another seed than the flow's training garments).
    """),
    code("""
    bundle = load_flow("flow_tutorial")
    ds = GCDDataset(sewnb.data_dir() / "patterns")
    garment = next(p for p in (ds.load(i) for i in ds.ids) if 6 <= p.n_panels <= 10)
    print(garment.name, garment.n_panels, "panels:", ", ".join(garment.panel_order))
    """),
    code("""
    panels = [garment.panels[n] for n in garment.panel_order[:3]]
    rec = recover_latents(bundle.vae, [p.polygon(spacing=0.5) for p in panels], mean_latent(bundle),
                          [p.endpoints() for p in panels], RecoverConfig())
    from sewnb.implicit.evaluate import encode_panels
    from sewnb.flow.generate import _vae_config
    z_enc, frames_enc = encode_panels(bundle.vae, panels, _vae_config(bundle))
    iou_rec = CE.latent_ious(bundle.vae, rec.z, rec.frames, panels)
    iou_enc = CE.latent_ious(bundle.vae, z_enc, frames_enc, panels)
    iou_mean = CE.latent_ious(bundle.vae, np.tile(mean_latent(bundle), (3, 1)), rec.frames, panels)
    show([{"panel": p.name, "IoU, mean latent": a, "IoU, recovered": b, "IoU, encoder": c}
          for p, a, b, c in zip(panels, iou_mean, iou_rec, iou_enc)])
    assert rec.loss[-1] < 0.5 * rec.loss[0] and np.mean(iou_rec) > np.mean(iou_mean)
    sewnb.key("recovered IoU (3 panels)", float(np.mean(iou_rec)), "{:.3f}");
    """),
    code("""
    from sewnb.implicit.fields import PanelFrame
    meshes = CE._decode_one_each(bundle.vae, rec.z)
    fig, ax = plt.subplots(1, 4, figsize=(12, 3.2))
    ax[0].plot(rec.loss); ax[0].set_yscale("log"); ax[0].set_title("recovery objective"); ax[0].set_xlabel("Adam step")
    for a, p, m, f in zip(ax[1:], panels, meshes, rec.frames):
        g = p.polygon(spacing=0.5); a.fill(*g.T, color="0.85", label="given")
        d = PanelFrame.from_array(f).to_cm(m.boundary()); a.plot(*np.vstack([d, d[:1]]).T, "tab:red", label="decoded z*")
        a.set_aspect("equal"); a.set_title(p.name, fontsize=9); a.axis("off")
    ax[1].legend(fontsize=7); plt.tight_layout(); plt.show()
    """),
    md("""
    ## Practical 2: a drawn mask

    A mask is a binary image; its outline is the border of its largest region (marching squares),
    scaled by the drawing's centimetres per pixel. Here, a skirt panel drawn with numpy: 60 cm at
    the hem, 40 cm at the waist, 55 cm long, at 0.5 cm per pixel.
    """),
    code("""
    H, W = 130, 140
    yy, xx = np.mgrid[0:H, 0:W]
    top, bottom = 10, 120                     # rows (row 0 is the top of the image)
    half = 40 + (60 - 40) * (yy - top) / (bottom - top)   # half-width in pixels: 40 cm -> 60 cm
    mask = (yy >= top) & (yy < bottom) & (np.abs(xx - W / 2) < half)
    outline = contour_of_mask(mask, cm_per_px=0.5)
    print(f"outline: {len(outline)} points, {np.ptp(outline[:, 0]):.1f} x {np.ptp(outline[:, 1]):.1f} cm")
    assert abs(np.ptp(outline[:, 1]) - 55) < 1.5 and abs(np.ptp(outline[:, 0]) - 60) < 1.5
    fig, ax = plt.subplots(1, 2, figsize=(7, 3))
    ax[0].imshow(mask, cmap="gray"); ax[0].set_title("the mask (image rows down)")
    ax[1].plot(*np.vstack([outline, outline[:1]]).T); ax[1].set_aspect("equal"); ax[1].set_title("its outline (cm, y up)")
    plt.tight_layout(); plt.show()
    """),
    md("""
    ## Practical 3: guided against unguided sampling

    Keep two panels of the garment and sample with the same noise twice: with guidance and without.
    The plot follows how far the clean estimate $\\hat X_1$ of the given slots is from the targets
    during sampling.
    """),
    code("""
    from sewnb.completion.pipeline import given_of_pattern
    from sewnb.flow.decode import decode_tokens
    keep = garment.panel_order[:2]
    given, rec2, kept = given_of_pattern(bundle, garment, keep)
    cfg = GuideConfig()
    x0 = torch.randn(1, bundle.max_panels, bundle.layout.dim, generator=torch.Generator().manual_seed(4))
    runs = {}
    for guided in (True, False):
        dist = []
        cb = lambda i, t, x, x1: dist.append(float((given.w * (x1[0, :2] - given.x)).norm()))
        x, _ = guided_sample(bundle.model, given, [garment.n_panels], bundle.max_panels, cfg, x0=x0, guide=guided,
                             callback=cb)
        runs[guided] = (x, dist)
    plt.figure(figsize=(5, 3))
    for guided, (_, dist) in runs.items():
        plt.plot(np.arange(len(dist)) / len(dist), dist, label="guided" if guided else "unguided")
    plt.xlabel("t"); plt.ylabel(r"$\\|w \\odot (\\hat X_1 - X^*)\\|$ (given slots)"); plt.legend(); plt.show()
    assert runs[True][1][-1] < 0.2 * runs[False][1][-1]
    """),
    code("""
    fig = plt.figure(figsize=(12, 8))
    for row, guided in enumerate((True, False)):
        d, = decode_tokens(runs[guided][0].numpy(), bundle.vae, bundle.stats, bundle.layout, 0.0, stitch=False)
        ax2, ax3 = fig.add_subplot(2, 2, 2 * row + 1), fig.add_subplot(2, 2, 2 * row + 2, projection="3d")
        draw_completion(d["pattern"], ["panel_00", "panel_01"], ax2, ax3,
                        ("guided" if guided else "unguided") + f": slots 0 and 1 should be {keep[0]}, {keep[1]}")
    plt.tight_layout(); plt.show()
    """),
    md("""
    ## Practical 4: several completions of the same panels

    The completion is a distribution: other noise gives other garments around the same given
    panels. `complete_pattern` writes the given panels unchanged (`keep="original"`) and names the
    completed ones `added_00`, `added_01`, …; where the stitch model sews one given edge to two
    completed ones, the edge is split in two (notebook 06), the outline stays the same.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    import time
    t0 = time.perf_counter()
    completions = complete_pattern(bundle, garment, keep, n=3, seed=0)
    seconds = (time.perf_counter() - t0) / 3
    fig = plt.figure(figsize=(12, 11))
    for k, c in enumerate(completions):
        draw_completion(c.pattern, keep, fig.add_subplot(3, 2, 2 * k + 1), fig.add_subplot(3, 2, 2 * k + 2, projection="3d"),
                        f"seed {k}: {c.pattern.n_panels} panels ({c.count} slots), {len(c.pattern.stitches)} stitches")
    plt.tight_layout(); plt.show()
    print(f"{seconds:.1f} s per completion (recovery + guided sampling + decoding + stitches)")
    """),
    code("""
    from sewnb.stitching.evaluate import stitch_valid
    for c in completions:
        assert set(keep) <= set(c.pattern.panels) and stitch_valid(c.pattern)
        # the user's panels are written as given: the same outline (the stitcher may split an edge in two)
        assert all(CE.outline_iou(c.pattern.panels[k], garment.panels[k]) > 0.999 for k in keep)
    """),
    md("""
    ## Widget: tick panels, complete

    Tick the panels to keep (at least one, not all), choose a seed and press **complete**. Given
    panels are drawn in colour, completed ones in grey.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.widgets.complete import completion_widget
    w, explorer = completion_widget(bundle, garment, keep=keep)
    w
    """),
    code("""
    explorer.run(garment.panel_order[:1], seed=2)
    assert explorer.state["keep"] == garment.panel_order[:1] and explorer.n_updates == 2
    """),
    md("""
    ## Drape a completion

    The completed garment is a GarmentCode pattern with stitches, so it drapes like any other
    (notebook 07), here at a coarse 3 cm triangle size to keep the notebook quick; quick mode also
    stops after 300 frames (full mode: GarmentCodeData's 2,400), so a drape still moving then
    counts as not static.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.sim import dsr
    from sewnb.sim.body import drape_body
    from sewnb.sim.config import DrapeConfig
    from sewnb.sim.drape import place_and_drape
    from sewnb.sim.panel_mesh import garment_mesh
    from sewnb.sim.render import render
    from sewnb.widgets import drape as dd
    res_cm = 3.0
    pattern = completions[0].pattern
    gm = garment_mesh(pattern, res_cm)
    body = drape_body(gm.panel_names)
    grid = body.grid(1.0)
    cfg = DrapeConfig(resolution=res_cm, max_frames=sewnb.by_mode(quick=300, full=2400))
    gm, result = place_and_drape(gm, body, grid, cfg)
    row = dsr.check(gm, result, grid, dsr.Thresholds(resolution=res_cm), body=body)
    print("draping failures:", row["failures"] or "none")
    fig, ax = plt.subplots(1, 2, figsize=(6, 3.2))
    for a, view in zip(ax, ("front", "back")):
        a.imshow(render([body.mesh(2.0), dd.garment_trimesh(gm, result.x)], view, 192)); a.set_title(view); a.axis("off")
    plt.show()
    """),
    md("""
    ## Measured: completion on held-out garments

    `python -m sewnb evaluate complete --data DIR` keeps random subsets of m panels of test
    garments and completes them on the same cases: the guided flow with the learned count, with
    the two untrained count rules (`guided_residual`, `guided_prior`), the same flow unguided (the
    given panels matched to its panels afterwards), retrieval of the nearest training garment,
    and — not a method, a measure — the guided flow told the true panel count (`guided_true_n`). `fidelity` is the IoU of the given panels as the output decodes them,
    `missing_iou` the completed panels matched to the true missing ones (a missing or an extra
    panel counts 0). Here it runs on the 3 test garments of `data_samples/`; below it, the stored
    run on held-out garments (`benchmarks/RESULTS.md` has its command).
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    live = CE.evaluate_complete(bundle, sewnb.data_dir() / "patterns", n=sewnb.by_mode(quick=1, full=3), ms=(2,),
                                progress=False)
    cols = ("method", "cases", "fidelity", "count", "missing_iou", "valid", "seconds")
    show([{c: r[c] for c in cols} for r in live["rows"] if r["m"] == "all"])
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.core.config import REPO_DIR
    stored = REPO_DIR / "benchmarks" / "results" / "complete" / "eval_test.json"
    if stored.exists():
        d = json.loads(stored.read_text())
        groups = list(dict.fromkeys(k.split("/")[0] for k in d if k.startswith("m=")))
        cols = ("cases", "fidelity", "count", "missing_iou", "valid", "dsr", "seconds")
        show([{"group": g, **{c: d.get(f"{g}/{c}") for c in cols}} for g in groups])
    else:
        print("no stored evaluation")
    """),
    md(r"""
    ## Discussion

    **What to take away.**

    * Completion needs no new network for the panels: the unconditional flow, steered at every step
      through its clean estimate, keeps the given panels and fills in the rest.
    * *Recovery is bounded by the VAE.* The recovered latent decodes about as well as the encoder's
      own: both are limited by what the decoder can draw (notebook 03). A latent recovered from the
      outline alone can grow a second zero level elsewhere in the square; the outline's signed
      distance around it removes that.
    * *Guidance holds the given panels*, by construction of the last step, where $\hat X_1$ *is* the
      sample. Whether the *rest* of the garment fits them is up to the flow: the free slots see the
      given ones only through attention.
    """),
    md(r"""
    **What fails, and why.**

    * *The panel count* is the hardest part: a front bodice belongs to a top, a dress or a jumpsuit,
      and one given panel rarely says which. The learned count beats the untrained rules; the
      `guided_true_n` rows show how much is left to gain.
    * *A completion is not yet a garment.* The completed panels do not line up edge to edge with the
      given ones, so the stitch model finds about one seam per panel, and the draped completions
      slide off the body. Flows conditioned on subsets during training, on more data, are the remedy.
    * *Retrieval is a strong baseline* on generated data, whose garments come from a few parametric
      designs: the nearest training garment often *is* a close copy. It cannot make anything new: a
      panel it has never seen gets the nearest old garment.
    """),
    md(r"""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done. Write your own
    code, not calls to `sewnb.completion`.

    **Exercise 09.1 · One guided Euler step.** From the state `x_t` (1 × 5 slots × 4 channels), the
    velocity `v` (held fixed), the time `t`, the targets `target` of the first two slots and their
    known channels `w`: compute $\hat X_1 = X_t + (1 - t)\,v$, take `K` gradient steps of size `eta`
    on $\tfrac12\|w \odot (\hat X_1 - X^*)\|^2$ with respect to $X_t$ (first two slots only), then
    the Euler step of length `dt`.
    """),
    code("""
    from sewnb import exercises

    g = exercises.given("09.1")
    x_t, v, target, w, t, K, eta, dt = (g[k] for k in ("x_t", "v", "target", "w", "t", "K", "eta", "dt"))
    answer = None  # your code: the (1, 5, 4) state after the step
    answer = exercises.fill("09.1", answer)
    """),
    code("""
    exercises.check("09.1", answer)
    """),
    md(r"""
    **Exercise 09.2 · The token of a drawn panel.** A drawn panel has a recovered latent `z`
    (z_dim = 2 here) and a size `scale` (cm per normalised unit) but no position and no 3D
    placement. Build its standardised token — 13 channels $[z, c_x, c_y, \log s, T, q, \text{exist}]$
    with the training `mean` and `std` — and the 0/1 vector of the channels guidance may pull
    (`exist` is never guided; unknown channels sit at the training mean). Answer a tuple
    `(token, known)`.
    """),
    code("""
    g = exercises.given("09.2")
    z, scale, mean, std = g["z"], g["scale"], g["mean"], g["std"]
    answer = None  # your code: (token (13,), known (13,))
    answer = exercises.fill("09.2", answer)
    """),
    code("""
    exercises.check("09.2", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/09_pattern_completion.ipynb", CELLS)

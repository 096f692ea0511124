"""Source of notebooks/10_refitting.ipynb: `python -m tools.notebooks.make_10_refitting`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 10 · Refitting a garment to a new body (Sec. 4.2)

    **Aim.** A skirt fits the default body. A customer is two to three sizes slimmer: what pattern gives
    *the same fit* on her? We build the garment she should wear — the skirt's drape carried onto her
    body — and then change the pattern until its drape on her body matches it. The pattern can be
    changed in two ways: through the panels' VAE latents (notebook 03), meshed afresh at every step
    (notebook 04), or through its vertices and curve control points directly. Both get the same
    loss and the same number of drapes; we compare how close they get and how good their meshes stay.
    """),
    code("""
    import sewnb; env = sewnb.setup(seed=0)
    """),
    code("""
    %matplotlib inline
    import json
    import numpy as np
    import matplotlib.pyplot as plt
    from sewnb.implicit.evaluate import load_vae
    from sewnb.learn.data import GCDDataset
    from sewnb.refit import loss as RL
    from sewnb.refit import targets as RT
    from sewnb.refit.control import ControlPoints
    from sewnb.refit.latent import Latents
    from sewnb.refit.optimize import RefitConfig, drape_cold, refit, scores
    from sewnb.refit.drape_step import StepConfig
    from sewnb.widgets import drape as dd
    from sewnb.widgets.refit import draw_refit, target_widget
    from sewnb.widgets.table import show
    """),
    md(r"""
    ## Theory

    $$\mathcal L = \lambda_c\, \mathcal L_{CD}(\mathcal M, \mathcal M_t) + \lambda_l\, \mathcal L_{lap}(\mathcal M)
    + \lambda_s\, \mathcal L_{seam}$$

    $\mathcal M$ is the drape of the pattern on the target body, $\mathcal M_t$ the target garment.
    $\mathcal L_{CD}$ is the Chamfer distance between the two surfaces (both sampled on their
    triangles), $\mathcal L_{lap}$ the Laplacian of the drape (a smooth surface costs little), and
    $\mathcal L_{seam}$ keeps the two sides of every seam in the length ratio they had (1 for a plain
    seam): $\sum_{\text{stitches}} ((L_a - r_0 L_b)/L_{a,0})^2$.

    **The gradient** runs backwards through three links. The drape ends in an equilibrium
    $\nabla_x E(x^*; X) = 0$ of its energy, so
    $\partial x^*/\partial X = -H^{-1}\, \partial^2 E/\partial x\,\partial X$: one linear solve per step
    (notebook 07). The rest shape $X$ comes from the parameters: for the latent refit the mesh
    vertices on the zero level move with the latent by Eq. 7,
    $v = v_0 - n_0\,(d_c(v_0; z) - \bar d_c(v_0; z))$ (notebook 04); for the control-point refit the
    boundary samples are Bézier points of the control points and the interior follows them.
    """),
    md(r"""
    $$p' = s' + R\,(p - s), \qquad s' = \sum_i w_i(s)\,\phi_i(s)$$

    **The target garment** (de Goes et al. 2020). A garment point $p$ sits over its closest body point
    $s$; it moves with $s$ and keeps its offset there. The parametric body is a blend of primitives
    (a lofted torso, round cones, an ellipsoid) that
    exist in every body, so each primitive $i$ has an exact map $\phi_i$ from the source body to the
    target body (a round cone: the same fraction along the axis, the radial offset turned with the
    axis and scaled by the radius); $w_i$ weighs the primitives whose surface $s$ is on, and $R$ turns
    the source normal at $s$ into the target normal at $s'$.

    **Two representations, one budget.** The latent refit optimises every panel's latent and its
    frame (centre and scale: the latent describes a normalised shape, a larger body needs larger
    panels) and meshes the decoded fields afresh at every step. The control-point refit optimises the
    vertices and Bézier control points; its mesh is the starting triangulation, carried along.
    """),
    md("""
    ## Practical 1: the source garment and its target on another body

    A two-panel skirt from `data_samples/`, draped on the default body at a coarse tutorial
    resolution. Move the sliders (factors on the default body's measurements): the blue points are
    the source drape, the red ones the target garment $\\mathcal M_t$ on the new body.
    """),
    code("""
    res = sewnb.by_mode(quick=6.0, full=4.0)       # cm: the panel triangles
    steps = sewnb.by_mode(quick=2, full=10)        # outer steps (drapes) per refit
    ds = GCDDataset(sewnb.data_dir() / "patterns")
    skirt = next(p for p in (ds.load(i) for i in ds.ids) if p.n_panels == 2)
    print(skirt.name, "panels:", ", ".join(skirt.panel_order), "| stitches:", len(skirt.stitches))
    target = RT.make_target(skirt, RT.target_body("smaller"), res)
    gm_s, r_s = target.source
    v_s, f_s, _ = gm_s.welded(r_s.x)
    print(f"source drape: {gm_s.n_vertices} vertices, {r_s.frames} frames, static: {r_s.static}")
    assert r_s.static
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    w, explorer = target_widget(target.source_body, v_s, {"waist": 0.82, "hips": 0.85, "bust": 0.85})
    w
    """),
    code("""
    state = explorer.update(height=1.0, bust=1.0, waist=1.0, hips=1.0)
    assert state["mean_move_cm"] < 0.5     # the same body: the garment stays where it is
    state = explorer.update(height=1.1, bust=1.0, waist=1.0, hips=1.0)
    assert state["mean_move_cm"] > 3.0     # a taller body: it moves up and lengthens with her
    show([state])
    """),
    md("""
    ## Practical 2: refit, latent against control points

    The target body is one of the evaluation's, `smaller` (circumferences about 15 % smaller), made
    above. Before any refit,
    the *unrefitted* skirt draped on her body is compared with $\\mathcal M_t$; each refit starts from
    that drape. The progress bar shows the loss of every step; the best step is kept.
    """),
    code("""
    vae, info = load_vae("vae_tutorial")
    cfg = RefitConfig(steps=steps, step=StepConfig(resolution=res))
    before = scores(*target.baseline, target)
    runs = {}
    for rep in (Latents(skirt, vae, info.config, res), ControlPoints(skirt, res)):
        r = refit(rep, target, cfg, progress=True)
        r.gm, r.drape = drape_cold(skirt, r.meshes, target, cfg.step.drape_config())
        runs[rep.name] = r
    show([{"refit": "none (unrefitted)", **before}]
         + [{"refit": k, **scores(r.gm, r.drape, target), "best step": r.best, "seconds": r.seconds}
            for k, r in runs.items()])
    """),
    code("""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3))
    for k, r in runs.items():
        ax[0].plot([h["chamfer_cm"] for h in r.history], "o-", label=k)
        ax[1].plot([100 * h["seam_mismatch"] for h in r.history], "o-", label=k)
    ax[0].axhline(before["chamfer_cm"], color="0.5", ls="--", label="unrefitted")
    ax[0].set_ylabel("Chamfer to M_t (cm)"); ax[1].set_ylabel("largest seam mismatch (%)")
    for a in ax:
        a.set_xlabel("outer step"); a.legend(fontsize=8)
    plt.tight_layout(); plt.show()
    for r in runs.values():
        assert len(r.history) == steps and set(r.pattern.panels) == set(skirt.panels)
        assert len(r.pattern.stitches) == len(skirt.stitches)
    """),
    md("""
    ## Before and after

    Left, the flat patterns (grey: the source, red: refitted); right, the drapes on the target body.
    The refitted patterns are ordinary GarmentCode patterns: `python -m sewnb refit` writes them as
    JSON and as a 1:1 SVG.
    """),
    code("""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    draw_refit(skirt, {k: r.pattern for k, r in runs.items()}, ax)
    plt.tight_layout(); plt.show()
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.sim.render import render
    views = {"unrefitted": target.baseline, **{k: (r.gm, r.drape) for k, r in runs.items()}}
    fig, ax = plt.subplots(1, len(views), figsize=(3.2 * len(views), 3.4))
    for a, (k, (gm, dr)) in zip(ax, views.items()):
        a.imshow(render([target.body.mesh(2.0), dd.garment_trimesh(gm, dr.x)], "front", 192))
        a.set_title(k, fontsize=9); a.axis("off")
    plt.show()
    """),
    md(r"""
    ## Practical 3: triangle quality

    $q = 4\sqrt3\,A / (l_1^2 + l_2^2 + l_3^2)$ is 1 for an equilateral triangle, $\sqrt3/2 \approx 0.87$
    for the right isosceles triangles of a square grid, near 0 for a sliver. Each refit's panels are
    measured as that representation meshes them: the latent refit traces the zero level of every
    decoded field and triangulates it afresh at every step; the control-point refit carries its
    starting triangulation along. Both are also measured triangulated afresh from the written pattern.
    """),
    code("""
    from sewnb.refit.optimize import remeshed_quality
    from sewnb.sim.panel_mesh import triangle_quality
    rows, fig, ax = [], plt.figure(figsize=(5, 3)), plt.gca()
    for k, r in runs.items():
        q = np.concatenate([triangle_quality(m.vertices, m.faces) for m in r.meshes.values()])
        ax.hist(q, bins=30, range=(0, 1), alpha=0.5, label=k)
        rows.append({"refit": k, "mean q": q.mean(), "q < 0.5 (%)": 100 * (q < 0.5).mean(),
                     "mean q, remeshed": remeshed_quality(r.pattern, res)})
    ax.set_xlabel("q"); ax.legend(fontsize=8); plt.show()
    show(rows)
    assert all(0 < row["mean q"] <= 1 for row in rows)
    """),
    md("""
    ## Measured: latent against control points over garment × body pairs

    `python -m sewnb evaluate refit` runs both refits on held-out garments of several families and
    several target bodies, with the same budget, and reports the Chamfer distance to the target
    before and after, the largest seam-length mismatch, the mean triangle quality and whether the
    refitted garment drapes. The stored run (`benchmarks/RESULTS.md` has its command):
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.core.config import REPO_DIR
    stored = REPO_DIR / "benchmarks" / "results" / "refit" / "eval.json"
    if stored.exists():
        d = json.loads(stored.read_text())
        show(d["summary"])
    else:
        print("no stored evaluation")
    """),
    md(r"""
    ## Discussion

    **What to take away.**

    * *Refitting is an inverse problem through a simulator.* The drape's equilibrium gives the gradient
      of any loss on the draped garment with respect to the flat pattern, at the price of one linear
      solve; a few dozen drapes refit a pattern.
    * *The representation decides what a step can do.* A latent step changes the panel's whole outline
      at once and stays among the shapes the VAE has seen; a control-point step moves single points.
    * *The target is a choice.* Deformation transfer says what "the same fit" means: every point keeps
      its offset from the body. A pattern cannot always reach it — cloth does not stretch like a
      body does — so the Chamfer distance after a refit has a floor.
    """),
    md(r"""
    **What fails, and why.**

    * *The latent starts behind.* The recovered latents decode to the source panels only up to the VAE's
      error (notebook 03): the latent refit's first drape is farther from the target than the true
      pattern's, and the refit must first win that back.
    * *Which mesh is measured matters.* The implicit grid mesh of notebook 04 scores about 0.82 at this
      cell size (a square grid's interior, cells cut by the zero level, and a boundary loop that zigzags
      through inside vertices), so sewnb's latent refit triangulates the traced zero level afresh; the
      control-point refit keeps good triangles as long as its points move little.
    * *Drapes are chaotic* near contact: two nearly equal patterns can settle differently, so the
      loss of a step is noisy and the best step, not the last, is kept.
    """),
    md(r"""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done. Write your own
    code, not calls to `sewnb.refit` or `sewnb.sim`.

    **Exercise 10.1 · Triangle quality.** For the 2D `vertices` (12 × 2) and `faces` (6 × 3), compute
    $q = 4\sqrt3\,A/(l_1^2 + l_2^2 + l_3^2)$ of every face. Some faces run clockwise.
    """),
    code("""
    from sewnb import exercises

    g = exercises.given("10.1")
    vertices, faces = g["vertices"], g["faces"]
    answer = None  # your code: an array of 6 qualities
    answer = exercises.fill("10.1", answer)
    """),
    code("""
    exercises.check("10.1", answer)
    """),
    md(r"""
    **Exercise 10.2 · A point carried along a limb.** A forearm of the source body is the round cone
    from `a` (radius `r1`) to `b` (radius `r2`); on the target body it runs from `A` (`R1`) to `B` (`R2`).
    Carry the point `p`: its fraction $u$ along the axis stays, its radial offset $w$ is turned by the
    rotation that takes $b - a$ to $B - A$ and scaled by the ratio of the radii at $u$. Answer the point (3,).
    """),
    code("""
    g = exercises.given("10.2")
    p, a, b, r1, r2, A, B, R1, R2 = (g[k] for k in ("p", "a", "b", "r1", "r2", "A", "B", "R1", "R2"))
    answer = None  # your code: the carried point
    answer = exercises.fill("10.2", answer)
    """),
    code("""
    exercises.check("10.2", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/10_refitting.ipynb", CELLS)

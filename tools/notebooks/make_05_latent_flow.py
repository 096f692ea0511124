"""Source of notebooks/05_latent_flow.ipynb: `python -m tools.notebooks.make_05_latent_flow`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 05 · Latent flow matching over sets of panels (Sec. 3.2)

    **Aim.** Learn to *generate* sewing patterns. Every panel of a garment is a token — its VAE
    latent $\\mathbf z$ (notebook 03), its normalisation frame and its 3D placement $T, R$ — and a
    garment is an unordered *set* of such tokens. A transformer without positional encoding (a
    DiT) learns a velocity field that carries Gaussian noise to such sets; integrating it draws new
    garments, which the decoder of notebooks 03–04 turns back into GarmentCode patterns.

    We first watch flow matching on a 2D toy, where every path can be drawn, then build tokens,
    train a few steps of the DiT, and load the shipped `flow_tutorial` checkpoint to sample and
    scrub through the trajectory of a garment.
    """),
    code("""
    import sewnb; env = sewnb.setup(seed=0)
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import matplotlib.pyplot as plt
    import torch
    from sewnb.flow import path, toy
    """),
    md(r"""
    ## Theory

    ### The path and the loss

    $$\mathbf x_t = (1 - t)\,\mathbf x_0 + t\,\mathbf x_1, \qquad
    \mathcal L = \mathbb E_{t, \mathbf x_0, \mathbf x_1}\, \| U_\theta(\mathbf x_t, t) - (\mathbf x_1 - \mathbf x_0) \|^2$$

    Draw noise $\mathbf x_0 \sim \mathcal N(0, I)$ and a data sample $\mathbf x_1$. The conditional
    optimal-transport path joins them by the straight line $\mathbf x_t$, $t \in [0, 1]$, travelled at
    the constant velocity $\dot{\mathbf x}_t = \mathbf x_1 - \mathbf x_0$. A network
    $U_\theta(\mathbf x_t, t)$ regresses that velocity. Averaged over all pairs through a point, the
    regression target is the velocity of the *marginal* flow, which carries the whole noise
    distribution to the whole data distribution.
    """),
    md(r"""
    ### Sampling and the clean estimate

    $$\mathbf x \leftarrow \mathbf x + \Delta t\, U_\theta(\mathbf x, t), \qquad
    \hat{\mathbf x}_1 = \mathbf x_t + (1 - t)\, U_\theta(\mathbf x_t, t)$$

    Sampling integrates $\dot{\mathbf x} = U_\theta(\mathbf x, t)$ from $t = 0$ to 1: Euler steps as
    above, or the midpoint rule (two calls per step, second-order). At any step the **clean
    estimate** $\hat{\mathbf x}_1$ is where the sample would land if the velocity stayed constant:
    the model's current guess of the final garment. Completion (notebook 09) guides sampling
    through it.
    """),
    md(r"""
    ### Garments as sets

    $$U_\theta(P\,\mathbf x, t) = P\,U_\theta(\mathbf x, t) \quad \text{for every permutation } P \text{ of the slots}$$

    A garment is a set of panel tokens padded to a fixed number of slots. The DiT has no positional
    encoding, so permuting the slots permutes its output the same way: the order of the panels means
    nothing. A sample first draws its panel count from the training garments' distribution;
    attention is masked to that many slots, and the flow generates the panels, which must fit
    together as one garment.
    """),
    md("""
    ## Practical 1: flow matching on two moons

    A small MLP learns the velocity field of the two-moons distribution (a few seconds).
    """),
    code("""
    steps = sewnb.by_mode(quick=600, full=2000)
    model, losses = toy.train_toy("moons", steps=steps, seed=0)
    data = toy.toy_data(2000, "moons", seed=1)
    g = torch.Generator().manual_seed(0)
    x0 = torch.randn(400, 2, generator=g)
    traj = path.trajectory(model, (400, 2), steps=24, method="midpoint", x0=x0)
    x1 = traj[-1][1]

    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6))
    ax[0].plot(losses, lw=0.6); ax[0].set_yscale("log"); ax[0].set_title("toy flow loss"); ax[0].set_xlabel("step")
    xs = torch.stack([s[1] for s in traj]).numpy()
    for k in range(60):
        ax[1].plot(xs[:, k, 0], xs[:, k, 1], "-", lw=0.6, color="tab:blue", alpha=0.6)
    ax[1].scatter(*x0[:60].T, s=8, c="k", label="noise x0")
    ax[1].scatter(*x1[:60].T, s=8, c="tab:red", label="sample x1")
    ax[1].legend(fontsize=7); ax[1].set_title("sampling paths (nearly straight)")
    ax[2].scatter(*data.T, s=2, c="lightgray", label="data"); ax[2].scatter(*x1.T, s=4, c="tab:red", label="samples")
    ax[2].legend(fontsize=7); ax[2].set_title("samples vs data")
    for a in ax[1:]:
        a.set_aspect("equal")
    plt.tight_layout()

    def nearest(a, b):
        return float(np.linalg.norm(a[:, None] - b[None], axis=-1).min(1).mean())

    before, after = nearest(x0.numpy(), data), nearest(x1.numpy(), data)
    print(f"mean distance to the nearest data point: noise {before:.3f} -> samples {after:.3f}")
    assert after < 0.5 * before
    sewnb.key("toy: sample-to-data distance over noise-to-data", after / before, "{:.3f}");
    """),
    md("""
    The paths of the *learned* flow bend a little where paths of different pairs cross (the
    marginal velocity averages them), but most are close to straight, which is why a few dozen
    steps suffice.

    ## Practical 2: garments as sets of tokens

    Each panel is encoded by the VAE of notebook 03 (its posterior mean), and its frame and
    placement are appended; the last channel marks real slots (+1) and empty ones (−1).
    `TokenLayout` says where each part sits.
    """),
    code("""
    from sewnb.core import config
    from sewnb.flow import tokens as TK
    from sewnb.flow.generate import load_flow, tokens_of_patterns
    from sewnb.pattern import load_pattern
    from sewnb.pattern.folders import find_specs
    from sewnb.widgets.table import show

    bundle = load_flow("flow_tutorial")     # the flow, its token statistics and its VAE
    lay = bundle.layout
    show([{"part": p, "channels": f"{lay.slice(p).start}..{lay.slice(p).stop - 1}", "size": lay.sizes[p]}
          for p in TK.PARTS])
    print(f"{lay.dim} channels per token, {bundle.max_panels} slots per garment "
          "(the largest garment of the training data)")
    garments = [load_pattern(f) for f in find_specs(config.patterns_dir())[:6]]
    x = tokens_of_patterns(garments, bundle)
    print("token sets:", x.shape, "| real slots per garment:", (x[..., -1] > 0).sum(1).tolist())
    assert ((x[..., -1] > 0).sum(1) == [g.n_panels for g in garments]).all()
    """),
    md("""
    **Order does not matter.** Shuffling the slots of a garment shuffles the DiT's output the same
    way (no positional encoding):
    """),
    code("""
    xt = torch.as_tensor(x[:2], dtype=torch.float32)
    t = torch.tensor([0.3, 0.7])
    perm = torch.randperm(xt.shape[1], generator=torch.Generator().manual_seed(1))
    mask = xt[..., -1] > 0
    with torch.no_grad():
        v, v_perm = bundle.model(xt, t, mask=mask), bundle.model(xt[:, perm], t, mask=mask[:, perm])
    err = float((v[:, perm] - v_perm).abs().max())
    print(f"max |U(P x) - P U(x)| = {err:.2e}")
    assert err < 1e-4
    """),
    md("""
    ## Practical 3: training, a few steps here

    The shipped checkpoint was trained by `python -m sewnb train flow --preset tutorial --tokens
    .cache/flow_tokens` on 2,820 generated garments (its `metrics.json` has the command, the wall time and
    the loss curve). Here a fresh DiT of the same size trains a few steps on the token sets above, to
    show the loop: the loss (the velocity error over the real slots) falls.
    """),
    code("""
    from sewnb.flow.train import set_loss
    from sewnb.models.dit import build_dit

    fresh = build_dit(bundle.info.config["model"])
    opt = torch.optim.AdamW(fresh.parameters(), lr=3e-4)
    batch = torch.as_tensor(x, dtype=torch.float32)
    real = torch.as_tensor(x[..., -1] > 0)
    g = torch.Generator().manual_seed(0)
    curve = []
    for step in range(sewnb.by_mode(quick=30, full=200)):
        loss, logs = set_loss(fresh, batch, real, generator=g)
        opt.zero_grad(); loss.backward(); opt.step()
        curve.append(float(loss))
    print(f"loss {curve[0]:.3f} -> {curve[-1]:.3f} in {len(curve)} steps")
    assert np.mean(curve[-5:]) < np.mean(curve[:5])
    hist = bundle.info.metrics
    steps_done = [h["step"] for h in hist["val"]]
    plt.figure(figsize=(5, 3)); plt.plot(steps_done, [h["val_loss"] for h in hist["val"]], "o-")
    plt.xlabel("step"); plt.ylabel("validation loss")
    plt.title(f"flow_tutorial ({hist['train_wall_s'] / 60:.0f} min of training)")
    plt.tight_layout()
    """),
    md("""
    ## Practical 4: drawing garments

    Draw a panel count, integrate the flow from noise over that many slots (the checkpoint's
    sampler: midpoint steps), and decode each slot into a panel: VAE fields → mesh → endpoints → fitted edges
    → cm → 3D placement. Stitches come from the stitch model of notebook 06, which reads the placed
    edges (`load_flow(..., stitch="heuristic")` sews with the geometric baseline instead).
    """),
    code("""
    from sewnb.flow.generate import sample_patterns
    from sewnb.flow.metrics import pattern_validity
    from sewnb.pattern.export import plot_pattern_3d

    samples = sample_patterns(bundle, 6, seed=0)
    fig = plt.figure(figsize=(12, 4.5))
    for k, s in enumerate(samples):
        ax = fig.add_subplot(1, 6, k + 1, projection="3d")
        if s["pattern"] is not None:
            plot_pattern_3d(s["pattern"], ax=ax, stitches=False)
        ok = s["pattern"] is not None and pattern_validity(s["pattern"])[0]
        ax.set_title(f"{s['n_slots']} panels, {'valid' if ok else 'invalid'}", fontsize=8); ax.set_axis_off()
    plt.tight_layout()
    n_valid = sum(s["pattern"] is not None and pattern_validity(s["pattern"])[0] for s in samples)
    print(f"{n_valid} of {len(samples)} samples are valid patterns;",
          "panels per sample:", [s["n_slots"] for s in samples])
    assert all(s["n_slots"] >= 2 for s in samples)
    sewnb.key("valid samples of 6 (seed 0)", n_valid, "{:d}");
    """),
    md("""
    ### The trajectory of one garment

    Scrub through the ODE steps: at each step the widget decodes the clean estimate
    $\\hat{\\mathbf x}_1$. Early on it is a blurred "average" garment; the panels sharpen and the count
    settles as $t \\to 1$ (the count is drawn first and stays fixed). Change the seed to draw another garment.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.widgets.flow import flow_widget

    w, scrub = flow_widget(bundle, steps=8, seed=3)
    w
    """),
    code("""
    first = dict(scrub.state)
    scrub.set_step(0)
    start = dict(scrub.state)
    scrub.set_step(8)
    print(f"t = {start['t']:.2f}: {start['n_slots']} panels decoded; t = 1: {scrub.state['n_slots']} panels")
    assert start["t"] == 0.0 and scrub.state["t"] == 1.0 and scrub.n_updates >= 3
    assert first["n_slots"] == scrub.state["n_slots"]    # step 8 was the first view, decoded from the cache
    """),
    md("""
    ## Practical 5: how good are the samples?

    `python -m sewnb evaluate flow --data DIR` compares 200 samples with 200 held-out test garments
    (and, in the same run, the test garments' own round trip through the VAE, and random tokens).
    Its table for the shipped checkpoint is stored with it; the notebook reads it back.
    """),
    code("""
    import json
    ev = bundle.info.path / "eval_flow.json"
    if ev.is_file():
        res = json.loads(ev.read_text())
        keys = ("valid_share", "panel_count_tv", "family_tv", "cov", "mmd", "one_nna", "novelty")
        rows = [{"source": s, **{k: res.get(f"{s}/{k}") for k in keys}} for s in ("flow", "round trip", "random")]
        show(rows)
    else:
        print("no stored evaluation; run python -m sewnb evaluate flow --data DIR --json", ev)
    """),
    md(r"""
    ## Discussion

    **What to take away.**

    * Flow matching is regression: a network learns the velocity of straight noise-to-data paths,
      and sampling integrates it. Nothing in the loss is adversarial or needs a likelihood.
    * A garment is a *set*: no positional encoding, a mask over the real slots, and the order of the
      panels means nothing.
    * Token channels have different meanings (shape latent, frame, placement); they are
      standardised with training statistics so each counts about equally in the loss. The
      quaternion's sign is fixed ($w \ge 0$) so that one rotation has one token.
    """),
    md(r"""
    **What fails, and why.**

    * *Validity is limited by the decoder first.* The round-trip row (test garments encoded and
      decoded, no generation at all) is the ceiling: the VAE's edge counts are often wrong and a
      fitted curve can make an outline cross itself. Compare generated garments with that ceiling,
      not with 100 %.
    * *Generating the count is hard.* If every slot carries an existence channel generated with the
      rest, padding slots turn into panels one after another along the model's own sampling paths,
      although the count is right on the training paths. Drawing the count first avoids it; notebook
      09 learns the count with a small separate model. The count's distance to the test set then only
      measures sampling noise.
    * *Scale.* The paper trains on GarmentCodeData (~115,000 garments) with a large DiT on GPUs; the
      tutorial preset (1.9 M parameters) fits two CPU cores, and 1-NNA (84.5 %) says its samples are
      still easy to tell from real ones. The `paper` preset is sized for a GPU.
    """),
    md(r"""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done. Write your own
    code, not calls to `sewnb.flow.path`.

    **Exercise 05.1 · The path and its target.** For the noise `x0`, the data `x1` (5 × 3 tensors)
    and the time `t`, compute the point $\mathbf x_t$ on the straight path and the velocity target.
    """),
    code("""
    from sewnb import exercises

    g = exercises.given("05.1")
    x0, x1, t = g["x0"], g["x1"], g["t"]
    answer = None  # your code: a tuple (x_t, v_target) of two (5, 3) tensors
    answer = exercises.fill("05.1", answer)
    """),
    code("""
    exercises.check("05.1", answer)
    """),
    md(r"""
    **Exercise 05.2 · The clean estimate.** A model returned the velocity `u` at the state `x_t` and
    time `t`. Where would the sample land at $t = 1$ if the velocity stayed what it is now? Compute
    $\hat{\mathbf x}_1$.
    """),
    code("""
    g = exercises.given("05.2")
    x_t, u, t = g["x_t"], g["u"], g["t"]
    answer = None  # your code: a (5, 3) tensor
    answer = exercises.fill("05.2", answer)
    """),
    code("""
    exercises.check("05.2", answer)
    """),
    md(r"""
    **Exercise 05.3 · One Euler step.** Sampling integrates $\dot{\mathbf x} = u(\mathbf x, t)$ from
    $t = 0$ to 1 in `steps` equal steps. Take the first Euler step from the noise `x0` (4 × 2) with
    the velocity field `velocity(x, t)`, a function you can call.
    """),
    code("""
    g = exercises.given("05.3")
    x0, steps, velocity = g["x0"], g["steps"], g["velocity"]
    answer = None  # your code: a (4, 2) tensor, the state after one step
    answer = exercises.fill("05.3", answer)
    """),
    code("""
    exercises.check("05.3", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/05_latent_flow.ipynb", CELLS)

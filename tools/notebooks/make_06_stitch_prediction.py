"""Source of notebooks/06_stitch_prediction.ipynb: `python -m tools.notebooks.make_06_stitch_prediction`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 06 · Stitch prediction from edge geometry (Sec. 3.3)

    **Aim.** A sewing pattern is panels *and* stitches. The flow model of notebook 05 generates
    panels — shapes and 3D placements — but not which edge is sewn to which. Here a network reads
    every edge of a placed garment as a small 3D point set, looks at all edges together, and says
    (1) whether each edge is sewn at all and (2) how likely each pair of edges is one seam. A short
    post-processing step turns those probabilities into GarmentCode stitches: one edge, one
    partner, with edges split where one edge meets several.

    We look at the edges the model sees, at its primal/dual pair score, at how it was trained, and
    compare it with a geometric baseline on true edges and on edges the VAE decoded.
    """),
    code("""
    import sewnb; env = sewnb.setup(seed=0)
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import matplotlib.pyplot as plt
    import torch
    from sewnb.widgets.table import show
    from sewnb.garments import sample_garment
    from sewnb.stitching import edge_set, stitch_scores
    """),
    md(r"""
    ## Theory

    ### Edges in 3D

    $$\mathbf w_{e,k} = R\,[x_k, y_k, 0]^\top + T, \qquad k = 1, \dots, N$$

    Each panel is placed around the body by its rotation $R$ and translation $T$; every edge $e$ is
    sampled at $N$ points $(x_k, y_k)$ along its arc and carried into the world. Sewn edges lie close
    together around the body, run along each other and have similar lengths, but so do many edges
    that are not sewn (the two sides of a dart's neighbour, a hem next to a cuff), so geometry alone
    is ambiguous.
    """),
    md(r"""
    ### The model: a primal and a dual descriptor

    $$p^{\text{sew}}_i = \sigma\big(\mathcal H_{\text{sew}}(\mathbf f_i)\big), \qquad
      \ell_{ij} = \mathcal G_{\text{prime}}(\mathbf f_i)^\top \, \mathbf A \, \mathcal G_{\text{dual}}(\mathbf f_j)$$

    A point transformer turns each edge's points into a feature; self-attention over all edges of the
    garment gives each edge a descriptor $\mathbf f_e$ that knows its context. Two heads read it: the
    sew head $\mathcal H_{\text{sew}}$, and a pair score through two MLPs $\mathcal G$ and a learnable
    square matrix $\mathbf A$. The *primal* descriptor says what edge $i$ is; the *dual* one what its
    partner should look like (Jigsaw's disentanglement). A symmetric score
    $\mathbf f_i^\top \mathbf f_j$ would rate an edge highest against edges like itself, but a sleeve
    cap's partner is an armhole of a different shape.
    """),
    md(r"""
    ### The loss

    $$\mathcal L = \sum_i \mathrm{BCE}(p^{\text{sew}}_i, l^{\text{sew}}_i)
      + \sum_{i \ne j} \mathrm{BCE}(\sigma(\ell_{ij}), l^{\text{pair}}_{ij})$$

    Binary cross-entropy on both heads, against the labels $l$ of the true stitches (sewnb divides
    both sums by the garment's edge count).
    """),
    md(r"""
    ### From probabilities to stitches

    $$P_{ij} = \tfrac12\big(\sigma(\ell_{ij}) + \sigma(\ell_{ji})\big)$$

    $\ell_{ij} \ne \ell_{ji}$, so the pair probability averages both directions. Sewn edges
    ($p^{\text{sew}} \ge \tau_s$) and candidate pairs ($P \ge \tau_p$) are kept. An edge that several
    candidates rate as their best partner, with matching total length, is a **one-to-many** match and
    is *flattened*: cut at its partners' length fractions, each part sewn to one partner
    (GarmentCode's idea). The rest is paired **one to one** by a maximum-weight matching on
    $\log\frac{P}{1-P}$, and each stitch is oriented by which ends lie closer in 3D.
    """),
    md("""
    ## Practical 1: what the model sees

    A generated garment the model never saw in training (the training garments come from
    `generate --seed 11`). Every edge becomes 16 points in world coordinates.
    """),
    code("""
    garment = sample_garment(np.random.default_rng([2030, 4]))[0]
    es = edge_set(garment, 16)
    sewn = {s for st in garment.stitches for s in st.sides}
    print(f"{garment.n_panels} panels, {len(es)} edges, {len(garment.stitches)} stitches: "
          f"{len(sewn)} of {len(es)} edges are sewn ({len(sewn) / len(es):.0%}); "
          f"{2 * len(garment.stitches)} of {len(es) * (len(es) - 1)} ordered pairs are stitched")
    fig = plt.figure(figsize=(9, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    cols = plt.get_cmap("tab20")(es.panel % 20)
    for r in range(len(es)):
        w = es.points[r]
        ax.plot(w[:, 0], w[:, 2], w[:, 1], color=cols[r], lw=1.2)
        ax.scatter(w[:, 0], w[:, 2], w[:, 1], color=cols[r], s=2)
    ax.set_title("every edge as 16 points (colour: panel)", fontsize=9); ax.set_axis_off()
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.hist(es.lengths, bins=30, color="0.5"); ax2.set_xlabel("edge length (cm)"); ax2.set_ylabel("edges")
    plt.tight_layout()
    assert es.points.shape == (len(es), 16, 3)
    """),
    md("""
    ## Practical 2: the primal/dual pair score

    The shipped `stitch_tutorial` checkpoint (its command is in its `metrics.json`). Its raw logit
    matrix $\\ell$ is not symmetric — $\\ell_{ij}$ asks "is $j$ what $i$'s partner looks like?" — while
    the averaged probability $P$ is. The true stitches are ringed.
    """),
    code("""
    from sewnb.stitching.predict import load_stitch, stitch_probabilities
    from sewnb.stitching.predict import edge_tensors

    model, pcfg, info = load_stitch("stitch_tutorial")
    print(f"{sum(p.numel() for p in model.parameters()):,} parameters; thresholds: sew {pcfg.sew_threshold}, "
          f"pair {pcfg.pair_threshold}")
    b = edge_tensors(es)
    with torch.no_grad():
        sew_logit, logits = model(b["points"], b["frac"], b["normals"], b["lengths"], b["mask"])
    L = logits[0].numpy()
    _, sew, P = stitch_probabilities(model, garment, pcfg.n_points)
    row = es.index()
    true_ij = np.array([(row[st.a], row[st.b]) for st in garment.stitches])
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.6))
    im = ax[0].imshow(L, cmap="RdBu_r", vmin=-12, vmax=12); ax[0].set_title("logits ℓ_ij (rows i, columns j)")
    plt.colorbar(im, ax=ax[0], fraction=0.046)
    im = ax[1].imshow(P, cmap="viridis", vmin=0, vmax=1); ax[1].set_title("P_ij = (σ(ℓ_ij) + σ(ℓ_ji)) / 2")
    plt.colorbar(im, ax=ax[1], fraction=0.046)
    for a in ax:
        a.scatter(true_ij[:, 1], true_ij[:, 0], s=30, facecolors="none", edgecolors="r", lw=0.8)
        a.scatter(true_ij[:, 0], true_ij[:, 1], s=30, facecolors="none", edgecolors="r", lw=0.8)
        a.set_xlabel("edge j"); a.set_ylabel("edge i")
    plt.tight_layout()
    asym = np.abs(L - L.T).mean()
    print(f"mean |ℓ_ij - ℓ_ji| = {asym:.2f}; P is symmetric: {np.allclose(P, P.T)}")
    assert np.allclose(P, P.T) and asym > 0
    """),
    md("""
    ## Practical 3: training

    `python -m sewnb train stitch --preset tutorial --data DIR --roundtrip RT --extra DIR2` trains on
    the true edges of about 4,000 generated garments (on the mean body and on random bodies) and on
    the *round-trip* edges of 1,000 of them: the same panels encoded by the VAE, decoded, meshed and
    split into edges at the detected endpoints (notebook 04), so the model meets in training the
    edges it will see on generated garments. A decoded edge takes its labels from where it lies on
    the original panel. Every garment is also moved at random as a whole (scale, a turn about the
    vertical, a shift) and panel by panel (a few cm): a seam is where two edges meet, wherever the
    garment sits. The curves are stored with the checkpoint; below, a fresh small model trains a
    few steps on six garments to show the loop.
    """),
    code("""
    from sewnb.models.stitch import build_stitch_model
    from sewnb.stitching.data import EdgeDataset, collate_edges, edge_garment
    from sewnb.stitching.train import partner_accuracy, stitch_loss

    m = info.metrics
    curve = m["loss_curve"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
    ax[0].plot(curve["step"], curve["loss"], lw=0.8); ax[0].set_yscale("log"); ax[0].set_xlabel("step")
    ax[0].set_title(f"training loss ({m['train_wall_s'] / 60:.0f} min, {m['torch_threads']} thread(s))")
    ax[1].plot([v["step"] for v in m["val"]], [v["val_partner_acc"] for v in m["val"]], "o-", label="partner")
    ax[1].plot([v["step"] for v in m["val"]], [v["val_sew_acc"] for v in m["val"]], "s-", label="sew / no sew")
    ax[1].set_ylim(0, 1); ax[1].set_xlabel("step"); ax[1].legend(); ax[1].set_title("validation accuracy")
    plt.tight_layout()
    show(m["class_balance"], "class balance of the training edges")

    torch.manual_seed(0)
    small = [edge_garment(sample_garment(np.random.default_rng([2031, i]))[0]) for i in range(6)]
    batch = collate_edges([EdgeDataset(small, 8, augment=False)[i] for i in range(6)])
    fresh = build_stitch_model(dict(width=32, depth=1, heads=2, point_channels=16, k=4, pair_dim=16))
    opt = torch.optim.AdamW(fresh.parameters(), lr=3e-3)
    losses = []
    for step in range(sewnb.by_mode(quick=25, full=150)):
        loss, logs = stitch_loss(fresh, batch)
        opt.zero_grad(); loss.backward(); opt.step()
        losses.append(float(loss.detach()))
    print(f"fresh model: loss {losses[0]:.2f} -> {losses[-1]:.2f};", partner_accuracy(fresh, batch))
    assert losses[-1] < losses[0]
    """),
    md("""
    ## Practical 4: predicted stitches against the baseline

    The geometric baseline (`sewnb.stitching.heuristic`) scores each pair by 3D distance (with the
    gap between front and back layers taken out), end gaps, length ratio and how deep the closing
    seam would cut into the body, then uses the same matching and flattening. Both see the garment
    without its stitches.
    """),
    code("""
    from sewnb.stitching import predict_stitches
    from sewnb.stitching.predict import predict

    bare = garment.copy(); bare.stitches = []
    learned, baseline = predict(bare, model, pcfg), predict_stitches(bare, flatten=True)
    rows = [{"method": name, **{k: v for k, v in stitch_scores(q, garment).items() if k in
             ("precision", "recall", "f1", "n_pred", "n_true")}}
            for name, q in (("model", learned), ("heuristic", baseline))]
    show(rows)
    fig = plt.figure(figsize=(10, 4.5))
    from sewnb.pattern.export import plot_pattern_3d
    for k, (name, q) in enumerate((("true", garment), ("model", learned), ("heuristic", baseline))):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        plot_pattern_3d(q, ax=ax, fill=False); ax.set_title(name, fontsize=9); ax.set_axis_off()
    plt.tight_layout()
    assert learned.validate() == []
    """),
    md("""
    On more garments (a few in quick mode), per-garment precision, recall and F1 averaged, and the
    share of predictions whose stitches are valid (no edge in two stitches):
    """),
    code("""
    from sewnb.stitching.evaluate import evaluate_stitch

    held_out = [sample_garment(np.random.default_rng([2030, i]))[0] for i in range(sewnb.by_mode(quick=6, full=40))]
    res = evaluate_stitch([(g, g) for g in held_out], model, pcfg, progress=False)
    show(res["rows"])
    assert all(r["stitch_valid"] == 1.0 for r in res["rows"])
    sewnb.key("stitch F1 of the model on held-out generated garments", res["rows"][0]["f1"], "{:.3f}");
    """),
    md("""
    ## Practical 5: decoded edges and flattening

    On a generated garment the edges come from the decoder: an edge can be split in two where the
    original was one, or two edges merged where a corner was lost. Here the panels of the garment
    go through the VAE round trip (`vae_tutorial`), the model predicts stitches on the decoded
    edges, and we look at the **one-to-many** matches it found: each such edge was cut so that
    every part has one partner.
    """),
    code("""
    from sewnb.implicit.evaluate import load_vae
    from sewnb.implicit.roundtrip import DECODE_MESH, decode_garments
    from sewnb.pattern import Pattern
    from sewnb.stitching.edges import map_edges
    from sewnb.stitching.predict import one_to_many

    vae, vae_info = load_vae("vae_tutorial")
    _, (panels,), failed = decode_garments(vae, vae_info, [garment], mesh_kw=DECODE_MESH)
    decoded = Pattern(garment.name, {n: panels[n] for n in garment.panel_order if n in panels}, [])
    des, dsew, dP = stitch_probabilities(model, decoded, pcfg.n_points)
    groups = one_to_many(des, dsew, dP, pcfg)
    sewn_decoded = predict(decoded, model, pcfg)
    s_model = stitch_scores(sewn_decoded, garment, map_edges(garment, sewn_decoded))
    baseline_dec = predict_stitches(decoded, flatten=True)
    s_base = stitch_scores(baseline_dec, garment, map_edges(garment, baseline_dec))
    print(f"{len(des)} decoded edges (true: {len(es)}); one-to-many matches: "
          + ", ".join(f"{des.keys[i]} -> {[des.keys[j] for j in js]}" for i, js in groups))
    print(f"F1 on decoded edges: model {s_model['f1']:.3f}, heuristic {s_base['f1']:.3f}")
    assert sewn_decoded.validate() == [] or all(p.kind != "stitch" for p in sewn_decoded.validate())
    sides = [s for st in sewn_decoded.stitches for s in st.sides]
    assert len(sides) == len(set(sides)), "an edge is in two stitches"
    """),
    code("""
    from sewnb.pattern.export import plot_pattern_2d
    if groups:
        name = des.keys[groups[0][0]][0]
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        plot_pattern_2d(Pattern("before", {name: decoded.panels[name]}, []), ax=ax[0], stitches=False)
        ax[0].set_title(f"{name}: {decoded.panels[name].n_edges} decoded edges")
        keep = {n for st in sewn_decoded.stitches for n, _ in st.sides if name in (st.a[0], st.b[0])}
        after = Pattern("after", {n: sewn_decoded.panels[n] for n in keep | {name}},
                        [st for st in sewn_decoded.stitches if {st.a[0], st.b[0]} <= (keep | {name})])
        plot_pattern_2d(after, ax=ax[1])
        ax[1].set_title(f"after flattening: {sewn_decoded.panels[name].n_edges} edges, one partner each")
        plt.tight_layout()
    else:
        print("this decoded garment needed no flattening")
    """),
    md("""
    ### Explore: pick an edge

    The dropdown selects an edge (red); its three most probable partners are drawn coloured by
    their pair probability, in 3D and in the flat layout.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    from sewnb.widgets.stitch import stitch_widget

    w, explorer = stitch_widget(garment, model, pcfg.n_points)
    w
    """),
    code("""
    before = explorer.n_updates
    seam = garment.stitches[-1]
    w.children[0].value = es.index()[seam.b]      # what choosing it in the dropdown does
    print(f"{explorer.state['edge']}: sewn p = {explorer.state['sew']:.2f}")
    show([{"partner": f"{k[0]} · edge {k[1]}", "P": p} for k, p in explorer.state["partners"]], digits=2)
    assert explorer.n_updates == before + 1 and explorer.state["edge"] == tuple(seam.b)
    assert explorer.state["partners"][0][0] == tuple(seam.a), "the true partner should come first"
    """),
    md("""
    ## Practical 6: the evaluation

    `python -m sewnb evaluate stitch --data DIR [--edges true|roundtrip]` scores the model and the
    baseline in one table on any GCD-layout folder (real GarmentCodeData included). The shipped
    checkpoint's tables are stored next to it:
    """),
    code("""
    import json
    rows = []
    for name in ("eval_test_true", "eval_test_roundtrip", "eval_gcd_true"):
        f = info.path / f"{name}.json"
        if f.is_file():
            d = json.loads(f.read_text())
            for meth in ("model", "heuristic"):
                rows.append({"set": name[5:], "method": meth, **{k: d.get(f"{meth}/{k}") for k in
                             ("garments", "precision", "recall", "f1", "stitch_valid", "s_per_garment")}})
    show(rows) if rows else print("no stored evaluation")
    """),
    md(r"""
    ## Discussion

    **What to take away.**

    * A stitch is a decision about a *pair* of edges, so the model scores pairs, asymmetrically: what
      an edge is, against what its partner should look like.
    * *What learning adds.* The baseline's rules are fixed by hand: a seam is near, parallel and of
      similar length. The model learns the exceptions from data (gathered seams whose edges differ in
      length, sleeves placed a few centimetres off their armholes, circle-skirt gores where the second
      neighbour can be nearer than the first) and, through attention, which of several near edges is
      already taken.
    * *Why flatten.* GarmentCode and every simulator in this tutorial sew exactly one edge to one
      edge. Generated panels do not promise that their edges line up one to one, so one-to-many
      matches are cut at the partners' length fractions.
    """),
    md(r"""
    **What fails, and why.**

    * *Decoded edges.* Scores on round-trip edges are lower for both predictors: the VAE's edge counts
      are often wrong, so a seam can only be recovered partly or by splitting edges. The model was
      trained on such edges, which is what lets it see a seam across a lost corner.
    * *Real garments.* On GarmentCodeData's own garments (never trained on) the model falls *below*
      the baseline: it has learned the layouts of sewnb's generator, and real garments sit
      differently (lower on the body, sleeves farther out) and have structures the generator never
      makes (godets, strapless bodices, other darts). The baseline's fixed rules do not depend on the
      layout. Training data that covers the real distribution, GarmentCodeData itself at the paper's
      scale, is the remedy (`benchmarks/RESULTS.md`, *Stitch prediction*).
    * *Scale.* The paper trains larger networks on GPUs; the `paper` preset is sized for one.
    """),
    md("""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done.

    **Exercise 06.1 · Precision and recall.** Precision is the share of the predicted stitches that
    are true pairs, recall the share of the true pairs that were predicted; a stitch sews two edges
    in either order. Compute both and F1 for `pred` against `truth` (lists of `Stitch`, each with
    its two edges in `sides`), with your own code, not `stitch_scores`.
    """),
    code("""
    from sewnb import exercises

    g = exercises.given("06.1")
    truth, pred = g["truth"], g["pred"]
    answer = None  # your code: a tuple (precision, recall, f1) of numbers
    answer = exercises.fill("06.1", answer)
    """),
    code("""
    exercises.check("06.1", answer)
    """),
    md(r"""
    **Exercise 06.2 · The pair probability.** `logits` is the 5 × 5 matrix $\ell$ the model would
    return for a garment of five edges. Compute the symmetric pair probabilities $P$ that the
    post-processing reads (see the Theory), where an edge is never its own partner.
    """),
    code("""
    logits = exercises.given("06.2")["logits"]
    answer = None  # your code: an array (5, 5)
    answer = exercises.fill("06.2", answer)
    """),
    code("""
    exercises.check("06.2", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/06_stitch_prediction.ipynb", CELLS)

"""Source of notebooks/00_tour.ipynb: `python -m tools.notebooks.make_00_tour`."""
from tools.nbtools import code, md, write_notebook

CELLS = [
    md("""
    # 00 · A tour of sewnb

    **Aim.** See the whole method of *Learning Sewing Patterns via Latent Flow Matching of Implicit
    Fields* (Cao, Li, Dumery, Li — SIGGRAPH 2026) at a glance, learn how the notebooks run (quick vs
    full mode), and find the notebook for each part of the paper.

    Every notebook starts with one set-up call: it seeds python, numpy and torch, sets torch's
    thread count from `SEWNB_THREADS`, turns on flush-to-zero for denormal floats (Softplus(β=100)
    networks are ~10× slower on this kind of CPU without it) and prints the environment.
    """),
    code("""
    import sewnb
    env = sewnb.setup(seed=0)
    """),
    md("""
    ## Theory: the method in one figure

    $$(d_c, d_p) = f(\\mathbf{x}, \\mathbf{z}), \\qquad \\text{garment} = \\{[\\mathbf{z}_i, T_i, R_i]\\}_{i=1}^{n}$$

    A **sewing pattern** is a set of flat 2D *panels* (closed loops of edges: lines, quadratic and
    cubic Béziers, circular arcs), *stitches* (pairs of edges to sew together) and a 3D placement
    (translation $T$, rotation $R$) of every panel around a body.

    The paper represents each panel by two implicit fields over the square $[-1,1]^2$,
    $(d_c, d_p) = f(\\mathbf{x}, \\mathbf{z})$: the signed distance $d_c$ to the panel's boundary and
    the unsigned distance $d_p$ to its vertices. A VAE learns a latent code $\\mathbf{z}$ per panel;
    a garment becomes a *set* of tokens $[\\mathbf{z}, T, R]$, and a transformer (DiT) learns to
    generate such sets by flow matching. Meshing the fields gives panels and edges back, a stitch
    model sews them, and a cloth solver drapes them on a body.
    """),
    code("""
    from sewnb.widgets import tour
    ax = tour.draw_pipeline()
    """),
    md("""
    ### Explore: one garment, flat and draped

    Pick a garment family: the left panel shows the sewing pattern flat (panels with their
    stitches in matching colours), the right one the same pattern sewn and draped on the default
    body by the cloth solver of notebook 07. The drape here is a coarse preview (8 cm triangles, at
    most 150 frames), so the title says honestly whether it came to rest. Each new family takes a
    few seconds to drape; one you picked before redraws at once.
    """),
    code("""
    # NBVAL_IGNORE_OUTPUT
    widget, ctl = tour.tour_widget("skirt")
    widget
    """),
    code("""
    assert ctl.state["family"] == "skirt" and ctl.state["pattern"].n_panels >= 2
    assert ctl.state["image"].shape == (200, 200, 3)
    """),
    md("""
    ## Practical: run modes

    Training the models of the paper takes hours even at tutorial scale, so every notebook runs in
    one of two modes, read from `SEWNB_MODE` (quick is the default when `CI` is set):

    - **quick** — train a few steps to prove the code runs, then load the shipped checkpoint from
      `data_samples/checkpoints/` (its config, metrics and sha256 travel with it);
    - **full** — retrain from scratch with the documented tutorial preset (`make tutorial MODE=full`).

    Code never branches on the mode beyond sizes and step counts: `sewnb.by_mode(quick=..., full=...)`.
    """),
    code("""
    steps = sewnb.by_mode(quick=20, full=20_000)
    print(f"mode = {sewnb.run_mode()}, a training loop here would run {steps} steps")
    assert sewnb.run_mode() in ("quick", "full")
    assert steps == (20 if sewnb.is_quick() else 20_000)
    """),
    md("""
    ## The notebook map

    One notebook per concept, in the order of the paper; a *planned* notebook is not written yet.
    The map is the single list the test-suite checks the folder against.
    """),
    code("""
    from sewnb.widgets.table import show
    rows = tour.notebook_table()
    show(rows)
    ready = [r for r in rows if r["status"] == "ready"]
    assert ready[0]["notebook"] == "00_tour.ipynb"
    sewnb.key("notebooks ready", len(ready), "{:d}");
    """),
    md("""
    ## Where things live

    Notebooks never build paths with `../`: sewnb resolves them. `data_samples/` holds small,
    regenerable artefacts shipped with the repo (sample patterns, tutorial checkpoints); the cache
    holds what can be recomputed (field samples, body SDF grids). Real GarmentCodeData samples, when
    present beside the repository, are used for evaluation only — never for training.
    """),
    code("""
    from sewnb.core import config
    show([{"what": "data_samples", "path": str(config.data_dir())},
          {"what": "checkpoints", "path": str(config.checkpoint_dir())},
          {"what": "cache", "path": str(config.cache_dir())},
          {"what": "real GCD data", "path": str(config.shared_data_dir() or "absent: the tutorial generates its own")}])
    assert config.data_dir().is_dir()
    """),
    md("""
    ## Discussion

    - The paper trains on GarmentCodeData (~115k garments) on GPUs; sewnb trains on garments it
      generates itself with a parametric generator in GarmentCode's format, at laptop scale, and
      evaluates on held-out sewnb garments *and* on real GarmentCodeData samples.
    - Every number a notebook shows is asserted in the cell that computes it, and `make tutorial`
      collects those numbers into its summary.
    - The draped preview above is coarse on purpose: a fine drape takes tens of seconds per
      garment. Notebook 07 explains the solver and what counts as a failed drape.

    **Quiz.** (1) Why must the flow model be order-agnostic over panels (no positional encoding)?
    (2) Why does the pattern need a separate field $d_p$ for vertices, when $d_c$ already describes
    the outline?
    """),
    md("""
    ## Exercises

    Each exercise gives you its data with `exercises.given(id)`. Replace `None` with your answer, run
    the cell, then run the check below it: it says *right*, or what to look at, without giving the
    answer away. `exercises.solution(id)` shows a reference answer once you are done. Every notebook
    ends with exercises like these.

    **Exercise 00.1 · A garment in numbers.** `pattern` is one of the shipped garments (a
    `sewnb.pattern.Pattern`). Count its panels, the edges of all its panels together, and its
    stitches. `pattern.panels` maps names to panels, a panel has `n_edges`, and `pattern.stitches`
    is a list.
    """),
    code("""
    from sewnb import exercises

    pattern = exercises.given("00.1")["pattern"]
    answer = None  # your code: a tuple (panels, edges, stitches) of whole numbers
    answer = exercises.fill("00.1", answer)
    """),
    code("""
    exercises.check("00.1", answer)
    """),
    md("""
    **Exercise 00.2 · Where a panel point sits.** A panel lies in the plane z = 0 of its own frame;
    its placement takes a point $(x, y)$ to the world as $R\\,[x, y, 0]^\\top + T$. For a sleeve's
    rotation matrix `R` (3 × 3), its translation `T` (cm) and one of its vertices `p`, compute the
    world point.
    """),
    code("""
    g = exercises.given("00.2")
    R, T, p = g["R"], g["T"], g["p"]
    answer = None  # your code: an array (3,), the world point in cm
    answer = exercises.fill("00.2", answer)
    """),
    code("""
    exercises.check("00.2", answer)
    """),
]

if __name__ == "__main__":
    write_notebook("notebooks/00_tour.ipynb", CELLS)

"""sewnb.core.spatial.kdtree survives flush-to-zero, where a plain scipy cKDTree build crashes."""
import subprocess
import sys
import textwrap

import numpy as np

SCRIPT = textwrap.dedent("""
    import numpy as np, sewnb
    sewnb.setup(0, verbose=False)
    from sewnb.pattern.metrics import resample_closed
    pts = resample_closed(np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]]), spacing=0.25)
    {build}
    d, _ = tree.query(pts + 0.01)
    print(round(float(d.mean()), 6))
""")


def run(build):
    return subprocess.run([sys.executable, "-c", SCRIPT.format(build=build)], capture_output=True, text=True,
                          timeout=120)


def test_kdtree_builds_and_queries_under_flush_to_zero():
    r = run("from sewnb.core.spatial import kdtree; tree = kdtree(pts)")
    assert r.returncode == 0, r.stderr[-2000:]
    assert float(r.stdout.split()[-1]) == np.round(np.hypot(0.01, 0.01), 6)


def test_flush_to_zero_is_restored_after_a_build():
    import torch

    import sewnb
    from sewnb.core.config import flush_denormal_on
    from sewnb.core.spatial import kdtree

    sewnb.setup(0, verbose=False)
    kdtree(np.random.default_rng(0).random((50, 2)))
    # 1e-310 is denormal: it reads back as 0 only while flush-to-zero is on
    assert torch.tensor([1e-310], dtype=torch.float64).mul(1.0).item() == 0.0
    # turned on by hand (no setup), or off: either is kept
    for on in (True, False):
        torch.set_flush_denormal(on)
        kdtree(np.random.default_rng(1).random((50, 2)))
        assert flush_denormal_on() is on

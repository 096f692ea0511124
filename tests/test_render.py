"""Ray-cast renders: modes, views, labels, speed, and the render command."""
import time

import numpy as np
import pytest
import trimesh

from sewnb.core.errors import ConfigError
from sewnb.sim import render as R


@pytest.fixture(scope="module")
def scene():
    body = trimesh.creation.capsule(height=120.0, radius=15.0)
    body.apply_translation([0, 0, 0])
    body.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    body.apply_translation([0, 90, 0])
    cloth = trimesh.creation.box(extents=[16, 20, 2])
    cloth.apply_translation([4, 100, 16])  # in front of the body, off-centre, within its outline
    return body, cloth


def test_silhouette_labels_and_back_view_mirror(scene):
    body, cloth = scene
    front = R.render([body, cloth], "front", 96, "silhouette")
    back = R.render([body, cloth], "back", 96, "silhouette")
    assert set(np.unique(front)) == {0, 1, 2}
    assert (back == 2).sum() == 0  # the cloth is hidden behind the body seen from the back
    assert np.array_equal(front == 0, (back == 0)[:, ::-1])  # same outline, mirrored
    cols = np.where((front == 2).any(0))[0]
    assert cols.mean() > 48.5  # the cloth is at +x: image right in the front view


def test_shaded_and_normal_maps(scene):
    body, cloth = scene
    img = R.render([body, cloth], "front", 64)
    assert img.shape == (64, 64, 3) and 0 <= img.min() and img.max() <= 1
    assert np.allclose(img[0, 0], 1.0)  # white background
    nm = R.render([body], "front", 64, "normal")
    centre = nm[32, 32]
    assert centre[2] > 0.9  # the capsule's centre faces the camera (+z -> blue)
    with pytest.raises(ConfigError):
        R.render([body], "side", 16)
    with pytest.raises(ConfigError):
        R.render([body], "front", 16, "depth")


def test_render_256_is_fast(scene):
    body, cloth = scene
    R.render([body, cloth], "front", 32)  # warm up the intersector
    t = time.time()
    R.render([body, cloth], "front", 256)
    assert time.time() - t < 2.0  # benchmark target is 0.5 s; leave slack for a shared CPU


def test_render_command_writes_both_views(tmp_path, monkeypatch):
    from sewnb.cli import main

    monkeypatch.setenv("SEWNB_CACHE", str(tmp_path / "cache"))
    mesh = trimesh.creation.box(extents=[30, 40, 5])
    mesh.apply_translation([0, 100, 15])
    path = tmp_path / "g.ply"
    mesh.export(path)
    rc = main(["render", str(path), "--out", str(tmp_path / "img.png"), "--size", "48", "--mode", "silhouette"])
    assert rc == 0
    import matplotlib.pyplot as plt

    for view in ("front", "back"):
        img = plt.imread(tmp_path / f"img_{view}.png")
        assert img.shape[:2] == (48, 48) and img.max() > 0

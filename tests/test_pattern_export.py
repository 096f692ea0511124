"""Export: 1:1 SVG with names, edge numbers and matching stitch labels; placed meshes whose
area, placement and normals follow the pattern; OBJ/PLY files; 2D/3D plots."""
import re
import xml.etree.ElementTree as ET
from collections import Counter

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import trimesh  # noqa: E402

from sewnb.core.config import shared_data_dir  # noqa: E402
from sewnb.core.errors import ConfigError  # noqa: E402
from sewnb.pattern import load_pattern  # noqa: E402
from sewnb.pattern.examples import example_pattern  # noqa: E402
from sewnb.pattern.export import layout_2d, plot_pattern_2d, plot_pattern_3d, save_mesh, to_svg, to_trimesh

NS = {"s": "http://www.w3.org/2000/svg"}


def test_svg_is_one_to_one_and_labels_match(tmp_path):
    p = example_pattern()
    out = tmp_path / "ex.svg"
    text = to_svg(p, out)
    assert out.read_text() == text
    root = ET.fromstring(text)
    w, h = (float(root.get(k).removesuffix("cm")) for k in ("width", "height"))
    assert root.get("viewBox").split() == ["0", "0", f"{w:.3f}", f"{h:.3f}"]  # 1 user unit = 1 cm
    polys = {g.get("id"): g.find("s:polygon", NS) for g in root.iter("{http://www.w3.org/2000/svg}g") if g.get("id")}
    assert set(polys) == set(p.panels)
    for name, poly in polys.items():
        pts = np.array([[float(v) for v in xy.split(",")] for xy in poly.get("points").split()])
        bb = p.panels[name].bbox()
        assert np.ptp(pts[:, 0]) == pytest.approx(bb[2] - bb[0], abs=1e-2)
        assert np.ptp(pts[:, 1]) == pytest.approx(bb[3] - bb[1], abs=1e-2)
    texts = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
    assert all(name in texts for name in p.panels)
    edge_nums = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text") if t.get("class") == "edge"]
    assert len(edge_nums) == sum(q.n_edges for q in p.panels.values())
    stitch = Counter(t.text for t in root.iter("{http://www.w3.org/2000/svg}text") if t.get("class") == "stitch")
    assert stitch == {f"S{k}": 2 for k in range(len(p.stitches))}
    colours = {}
    for t in root.iter("{http://www.w3.org/2000/svg}text"):
        if t.get("class") == "stitch":
            colours.setdefault(t.text, set()).add(t.get("fill"))
    assert all(len(c) == 1 for c in colours.values())


def test_layout_does_not_overlap():
    p = example_pattern()
    off = layout_2d(p, gap=5)
    boxes = [np.array(q.bbox()) + np.tile(off[n], 2) for n, q in p.panels.items()]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            overlap = min(a[2], b[2]) - max(a[0], b[0]) > 0 and min(a[3], b[3]) - max(a[1], b[1]) > 0
            assert not overlap


def test_mesh_area_placement_and_normals():
    p = example_pattern()
    mesh = to_trimesh(p, spacing=2.0)
    assert mesh.area == pytest.approx(sum(_poly_area(q) for q in p.panels.values()), rel=1e-9)
    ranges = mesh.metadata["panel_faces"]
    normals = mesh.face_normals
    # front panel: CCW loop, rotation 0 -> faces point +z (outwards); back: CW loop -> -z
    f0, f1 = ranges["front"]
    b0, b1 = ranges["back"]
    assert np.all(normals[f0:f1, 2] > 0.999) and np.all(normals[b0:b1, 2] < -0.999)
    assert np.allclose(mesh.vertices[mesh.faces[f0:f1]][..., 2], 15.0)
    s0, s1 = ranges["strap"]  # turned 90 degrees about y: lies in the plane x = 22
    assert np.allclose(mesh.vertices[mesh.faces[s0:s1]][..., 0], 22.0)
    assert Counter(mesh.metadata["face_panel"].tolist()) == {k: r[1] - r[0] for k, r in enumerate(ranges.values())}


def _poly_area(panel):
    from shapely.geometry import Polygon

    return Polygon(panel.polygon(spacing=2.0)).area


@pytest.mark.parametrize("fmt", ["obj", "ply"])
def test_save_mesh_round_trips(tmp_path, fmt):
    p = example_pattern()
    out = save_mesh(p, tmp_path / f"ex.{fmt}")
    back = trimesh.load(out, process=False, force="mesh")
    mesh = to_trimesh(p)
    assert len(back.faces) == len(mesh.faces)
    assert back.area == pytest.approx(mesh.area, rel=1e-6)
    with pytest.raises(ConfigError) as e:
        save_mesh(p, tmp_path / "ex.stl")
    assert "ex.stl" in str(e.value) and not (tmp_path / "ex.stl").exists()


def test_plots_draw_every_panel_and_stitch():
    p = example_pattern()
    ax = plot_pattern_2d(p)
    labels = [t.get_text() for t in ax.texts]
    assert set(p.panels) <= set(labels)
    assert Counter(t for t in labels if re.fullmatch(r"S\d+", t)) == {f"S{k}": 2 for k in range(len(p.stitches))}
    assert len(ax.lines) == len(p.panels) + 2 * len(p.stitches)
    plt.close(ax.figure)
    ax3 = plot_pattern_3d(p)
    assert len(ax3.lines) == len(p.panels) + 2 * len(p.stitches)
    z = np.concatenate([ln.get_data_3d()[2] for ln in ax3.lines])
    assert z.min() == pytest.approx(80.0 - 0.0, abs=5.0) and z.max() > 120  # world y drawn upwards
    plt.close(ax3.figure)


@pytest.mark.realdata
@pytest.mark.skipif(shared_data_dir() is None, reason="real GarmentCode data (../shared/data) is absent")
def test_real_garment_mesh_has_the_panel_area(tmp_path):
    p = load_pattern(shared_data_dir() / "garmentcode_assets" / "hoody_mean_specification.json")
    mesh = to_trimesh(p, spacing=1.0)
    assert mesh.area == pytest.approx(sum(q.area() for q in p.panels.values()), rel=2e-3)
    ys = mesh.vertices[:, 1]
    assert 90 < ys.min() and ys.max() < 190  # a hoodie sits between hip and head on a 172 cm body
    text = to_svg(p, tmp_path / "hoody.svg")
    assert text.count('class="stitch"') == 2 * len(p.stitches)

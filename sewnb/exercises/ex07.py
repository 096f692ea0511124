"""Notebook 07 (draping): lumped vertex masses of a cloth mesh, the draping success rate of a run."""
from __future__ import annotations

from .base import Exercise, Mistake, close_to, parts, register


def _mass_given():
    import numpy as np

    verts = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [2.0, 5.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 4]])
    return {"verts": verts, "faces": faces, "density": 0.02}


def _areas(verts, faces):
    import numpy as np

    a, b, c = (verts[faces[:, k]] for k in range(3))
    return 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _mass(verts, faces, density):
    import torch

    from ..sim.elastic import vertex_areas

    area = torch.as_tensor(_areas(verts, faces), dtype=torch.float64)
    return (density * vertex_areas(area, torch.as_tensor(faces), len(verts))).numpy()


def _mass_half(verts, faces, density):
    import numpy as np

    out = np.zeros(len(verts))
    np.add.at(out, faces.reshape(-1), np.repeat(density * _areas(verts, faces) / 2, 3))
    return out


def _mass_no_density(verts, faces, density):
    return _mass(verts, faces, 1.0)


register(Exercise(
    "07.1", "The lumped mass of every vertex (g): each triangle's mass (density × area) shared equally "
            "by its three corners.",
    _mass_given, _mass, close_to("the vertex masses", rtol=1e-9),
    mistakes=(
        Mistake("A triangle has three corners: each gets a third of its mass.", _mass_half),
        Mistake("Mass is density (g/cm²) times area (cm²).", _mass_no_density),
    ),
    note="The solver's mass matrix is this diagonal; gravity pulls each vertex with m g.",
))


def _dsr_given():
    return {"rows": [{"name": "a", "failures": []}, {"name": "b", "failures": ["not_static"]},
                     {"name": "c", "failures": []}, {"name": "d", "failures": ["slid_off", "not_static"]},
                     {"name": "e", "failures": ["build"]}, {"name": "f", "failures": []}]}


def _dsr(rows):
    from ..sim.dsr import summarize

    s = summarize(rows)
    return s["dsr"], s["fail_not_static"]


def _dsr_failures_counted(rows):
    n_fail = sum(len(r["failures"]) for r in rows)
    return 1 - n_fail / len(rows), _dsr(rows)[1]


def _dsr_build_left_out(rows):
    built = [r for r in rows if "build" not in r["failures"]]
    return sum(not r["failures"] for r in built) / len(built), _dsr(rows)[1]


register(Exercise(
    "07.2", "The draping success rate of six drape rows, and how many of them failed the static test: "
            "(dsr, not_static).",
    _dsr_given, _dsr, parts(("dsr", close_to("the success rate", rtol=1e-9)),
                            ("not_static", close_to("the count of not_static", rtol=0))),
    mistakes=(
        Mistake("A garment that fails several tests is one failed garment, not several.", _dsr_failures_counted),
        Mistake("A garment that could not be built is a failure too: it counts in the denominator.",
                _dsr_build_left_out),
    ),
    note="A garment succeeds only if it passes every test; the failure kinds may overlap.",
))

"""Sewing patterns: the data model, its geometry, GarmentCode JSON I/O, validation,
canonical form, export (SVG, meshes, plots), folders of specs and comparison metrics."""
from .canonical import canonicalize
from .export import plot_pattern_2d, plot_pattern_3d, save_mesh, to_svg, to_trimesh
from .gcio import load_pattern, pattern_from_dict, pattern_to_dict, save_pattern, validate_file
from .model import Edge, Panel, Pattern, Stitch
from .validate import Problem

__all__ = [
    "Edge", "Panel", "Stitch", "Pattern", "Problem",
    "load_pattern", "save_pattern", "pattern_to_dict", "pattern_from_dict", "validate_file",
    "canonicalize", "to_svg", "to_trimesh", "save_mesh", "plot_pattern_2d", "plot_pattern_3d",
]

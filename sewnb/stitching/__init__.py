"""Stitch prediction (paper §3.3): edges of a placed pattern in 3D, their sew / pair labels (true
and VAE round-trip edges), the learned stitch model's training and inference, the geometric
baseline that sews edges meeting around the body, flattening many-to-one matches by splitting
edges, and stitch precision / recall / F1 (docs/ARCHITECTURE.md §6). The learned model's modules
(``data``, ``train``, ``predict``, ``evaluate``) need torch and are imported by name; the package
itself does not import torch."""
from .edges import EdgeSet, edge_set, map_edges
from .flatten import find_many_to_one, flatten_match, split_edge
from .heuristic import HeuristicConfig, predict_stitches
from .metrics import mean_stitch_scores, stitch_scores

__all__ = ["EdgeSet", "edge_set", "map_edges", "HeuristicConfig", "predict_stitches", "split_edge", "flatten_match",
           "find_many_to_one", "stitch_scores", "mean_stitch_scores"]

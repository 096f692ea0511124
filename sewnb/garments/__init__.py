"""The parametric garment generator (GarmentCode-style panels, stitches and 3D placement)."""
from .assemble import generate_garment, sample_garment
from .body_measurements import MEAN_ALL, load_measurements, mean_body, sample_body, save_body
from .design import FAMILIES, PARAMS, default_design, load_design, sample_design, save_design

__all__ = ["generate_garment", "sample_garment", "MEAN_ALL", "mean_body", "sample_body", "save_body",
           "load_measurements", "FAMILIES", "PARAMS", "default_design", "sample_design", "save_design", "load_design"]

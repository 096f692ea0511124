"""Neural models: the point transformer (shared by the panel and stitch encoders) and the panel VAE."""
from .point_transformer import PointTransformerEncoder, PointTransformerLayer, farthest_point_sample, knn
from .vae import PanelVAE, VAEConfig, build_vae, kl_divergence

__all__ = ["PointTransformerEncoder", "PointTransformerLayer", "farthest_point_sample", "knn",
           "PanelVAE", "VAEConfig", "build_vae", "kl_divergence"]

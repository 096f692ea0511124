"""sewnb: a notebook tutorial of *Learning Sewing Patterns via Latent Flow Matching of
Implicit Fields* (Cao, Li, Dumery, Li, SIGGRAPH 2026)."""
from .core.config import VERSION as __version__  # noqa: E402
from .core.config import by_mode, cache_dir, checkpoint_dir, data_dir, is_quick, run_mode, setup  # noqa: E402
from .core.errors import CheckpointError, ConfigError, PatternError, SewnbError  # noqa: E402
from .core.report import key  # noqa: E402

__all__ = [
    "setup", "key", "run_mode", "is_quick", "by_mode", "data_dir", "checkpoint_dir", "cache_dir",
    "SewnbError", "PatternError", "CheckpointError", "ConfigError", "__version__",
]

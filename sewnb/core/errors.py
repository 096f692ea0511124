"""sewnb's error classes.

Every problem with user input raises a subclass of :class:`SewnbError` that names *where* it
happened: the file, the panel and the edge (any of them may be unknown).
"""
from __future__ import annotations


class SewnbError(Exception):
    """Base class of every error sewnb raises on bad input or bad state."""

    def __init__(self, message: str, *, file=None, panel=None, edge=None, kind: str | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.panel = panel
        self.edge = edge
        self.kind = kind or type(self).__name__
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file is not None:
            where.append(f"file {self.file}")
        if self.panel is not None:
            where.append(f"panel {self.panel!r}")
        if self.edge is not None:
            where.append(f"edge {self.edge}")
        return (", ".join(where) + ": " if where else "") + self.message


class PatternError(SewnbError):
    """A sewing pattern (or its JSON) is malformed or geometrically invalid."""


class CheckpointError(SewnbError):
    """A checkpoint is missing, corrupted, or does not match the model config."""


class ConfigError(SewnbError):
    """A configuration or command-line value is out of range."""


class MeshingError(SewnbError):
    """A decoded field could not be meshed (no zero level, a broken boundary loop)."""

"""Reference trajectories, each registered by kind."""

from neurotrack.references import paths, velocity_profile  # noqa: F401
from neurotrack.references.base import Reference, RefView

__all__ = ["Reference", "RefView"]

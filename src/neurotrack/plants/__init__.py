"""Plants, each registered by kind."""

from neurotrack.plants import diffdrive  # noqa: F401
from neurotrack.plants.base import Plant

__all__ = ["Plant"]

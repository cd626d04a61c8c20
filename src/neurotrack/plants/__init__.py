"""Plants, each registered by kind (every module here is imported with the package)."""

from neurotrack._autoload import import_submodules
from neurotrack.plants.base import Plant

import_submodules(__name__, __path__)

__all__ = ["Plant"]

"""Reference trajectories, each registered by kind (every module here is imported with the package)."""

from neurotrack._autoload import import_submodules
from neurotrack.references.base import Reference, RefView

import_submodules(__name__, __path__)

__all__ = ["Reference", "RefView"]

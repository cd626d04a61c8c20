"""Controllers, each registered by kind."""

from neurotrack.controllers import mlp_computed_torque  # noqa: F401
from neurotrack.controllers.base import Controller

__all__ = ["Controller"]

"""The engine: a closed loop, fixed-step RK4 under ``lax.scan``, continuous and sampled modes, batches."""

from neurotrack.sim.closed_loop import ClosedLoop, SimSettings
from neurotrack.sim.simulate import simulate, simulate_batch

__all__ = ["ClosedLoop", "SimSettings", "simulate", "simulate_batch"]

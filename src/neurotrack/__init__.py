"""neurotrack: neuro-adaptive trajectory-tracking control in JAX."""

import os

# Batches of robots are split over the CPU cores: XLA runs one host "device" per core when asked before
# its backend starts (no effect if the caller configured XLA already; NEUROTRACK_HOST_DEVICES=1 opts out).
if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
    _n = os.environ.get("NEUROTRACK_HOST_DEVICES", str(os.cpu_count() or 1))
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={_n}".strip()

import jax  # noqa: E402

# Adaptive laws integrate small weight increments over long runs: float64 by default.
jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"

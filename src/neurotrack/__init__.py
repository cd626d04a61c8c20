"""neurotrack: neuro-adaptive trajectory-tracking control in JAX."""

import jax

# Adaptive laws integrate small weight increments over long runs: float64 by default.
jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"

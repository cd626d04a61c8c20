"""The flat measurement vector of a plant: its names, its pieces, and the checks of what a user hands in.

A plant measures itself as a dict of arrays (``{"q": (x, y, θ), "nu": (v, ω)}``); a robot sends numbers by
name or one flat vector. The flat order is the dict's own order (``plant.measure``), each piece row-major;
a component is named by the recorded plant signal it equals (``q[0]`` is ``x``), else ``key[i]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import jax.numpy as jnp
import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.plants.base import Plant
from neurotrack.signals import measurement_pieces


@dataclass(frozen=True)
class Piece:
    key: str
    shape: tuple[int, ...]
    start: int
    stop: int


@dataclass(frozen=True)
class MeasurementLayout:
    """Names and pieces of a plant's flat measurement vector."""

    names: tuple[str, ...]
    pieces: tuple[Piece, ...]

    @property
    def size(self) -> int:
        return len(self.names)

    def to_dict(self, y: Any) -> dict[str, Any]:
        """Flat vector -> the plant's measurement dict (traceable: static slices; numpy in, numpy out)."""
        xp = np if isinstance(y, np.ndarray) else jnp
        return {p.key: xp.reshape(y[p.start:p.stop], p.shape) for p in self.pieces}

    def flatten(self, y: Mapping[str, Any]) -> np.ndarray:
        """The plant's measurement dict -> the flat vector (numpy, float64)."""
        return np.concatenate([np.ravel(np.asarray(y[p.key], np.float64)) for p in self.pieces])

    def flatten_traced(self, y: Mapping[str, Any]) -> Any:
        """``flatten`` inside a traced program."""
        return jnp.concatenate([jnp.ravel(y[p.key]) for p in self.pieces])

    def check(self, measurement: Any) -> np.ndarray:
        """A user's measurement (dict name -> number, or 1-D array in ``names`` order) as a finite float64
        vector, or a one-line ConfigError naming the problem."""
        if isinstance(measurement, Mapping):
            return self._from_mapping(measurement)
        try:
            y = np.asarray(measurement, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(f"measurement: not an array of numbers ({type(measurement).__name__}); expected "
                              f"{self.size} values ({', '.join(self.names)})") from None
        if y.shape != (self.size,):
            raise ConfigError(f"measurement: shape {y.shape}, expected ({self.size},) in the order "
                              f"{', '.join(self.names)}")
        return self._finite(y)

    def _from_mapping(self, measurement: Mapping[str, Any]) -> np.ndarray:
        unknown = [str(k) for k in measurement if k not in self.names]
        if unknown:
            raise ConfigError(f"measurement: unknown key(s) {', '.join(unknown)}; expected {', '.join(self.names)}")
        missing = [n for n in self.names if n not in measurement]
        if missing:
            raise ConfigError(f"measurement: missing {', '.join(missing)}")
        y = np.empty(self.size)
        for i, n in enumerate(self.names):
            try:
                v = np.asarray(measurement[n], dtype=np.float64)
            except (TypeError, ValueError):
                raise ConfigError(f"measurement: {n} is not a number ({measurement[n]!r})") from None
            if v.shape != ():
                raise ConfigError(f"measurement: {n} must be one number, got shape {v.shape}")
            y[i] = v
        return self._finite(y)

    def _finite(self, y: np.ndarray) -> np.ndarray:
        if np.isfinite(y).all():  # the per-call path: one vectorized check
            return y
        bad = [n for n, v in zip(self.names, y, strict=True) if not np.isfinite(v)]
        if bad:
            raise ConfigError(f"measurement: non-finite {', '.join(f'{n}={y[self.names.index(n)]}' for n in bad)}")
        return y


def measurement_layout(plant: Plant) -> MeasurementLayout:
    """The layout of ``plant.measure``, its components named as the plant's Signals name them
    (``neurotrack.signals.measurement_pieces``)."""
    shapes, names = measurement_pieces(plant)
    pieces, start = [], 0
    for key, shape in shapes:
        size = int(np.prod(shape, dtype=int))
        pieces.append(Piece(key, shape, start, start + size))
        start += size
    return MeasurementLayout(names, tuple(pieces))

"""``render_mode="rgb_array"``: the animation's drawing of the robot, its reference's ghost and both trails.

The picture is ``neurotrack.workflows.animate``'s (``Renderer.rgb(record, trail)``, the frames of
``neurotrack animate``); this module only keeps the episode's record: at each period the plant's and the
reference's recorded signals (``x, y, theta, x_r, …`` or ``q1, q2, q1_r, …``) and ``t``.
"""

from __future__ import annotations

from typing import Any

import jax
import numpy as np

from neurotrack.sim.closed_loop import ClosedLoop, State
from neurotrack.workflows.animate import Renderer


def _signals(loop: ClosedLoop, s: State, k: jax.Array) -> dict[str, jax.Array]:
    t = k * loop.sim.sample_time
    sample = loop.reference.sample(s["ref"], t)
    return {"t": t, **loop.plant.record(s["plant"]), **loop.reference.record(sample)}


_signals_jit = jax.jit(_signals)


class EpisodeFrames:
    """The drawing of one episode: the record so far, drawn at ``size`` (width, height) pixels."""

    def __init__(self, size: tuple[int, int] = (480, 480)) -> None:
        self.size = (int(size[0]), int(size[1]))
        self._renderer: Renderer | None = None
        self._trail: list[dict[str, float]] = []

    def start(self, state: Any) -> None:
        """A new episode at ``state`` (a ``FunctionalEnv`` state): the trail restarts, the robot is drawn to
        this episode's geometry."""
        self._renderer = Renderer(state.loop, self.size)
        self._trail = [self._record(state)]

    def add(self, state: Any) -> None:
        self._trail.append(self._record(state))

    def frame(self) -> np.ndarray:
        """The last instant, (height, width, 3) uint8, with the instants before it as trails."""
        assert self._renderer is not None, "start() first"
        *before, now = self._trail
        trail = {k: np.array([r[k] for r in before]) for k in now} if before else None
        return self._renderer.rgb(now, trail)

    @staticmethod
    def _record(state: Any) -> dict[str, float]:
        with jax.enable_x64(True):
            rec = jax.device_get(_signals_jit(state.loop, state.sim, state.k))
        return {k: float(v) for k, v in rec.items()}

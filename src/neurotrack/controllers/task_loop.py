"""The task an inner law runs behind, with its gains: the plant's outer loop turning the reference into the
demands ν_r, ν̇_r that the law tracks (``tasks.velocity_demands``).

A mixin of fields: a controller that inherits it reads ``gains.K1``–``gains.K3`` (Kanayama's law on a
unicycle; de Oliveira et al. 2000 after Fierro & Lewis 1998, eq. 14–15) and ``gains.Lambda`` (the joint-space
reference velocity ν_r = q̇_d + Λe of Slotine & Li 1987 on a fully actuated plant). Which of the two runs
follows from the controller's model (``tasks.demands.task_name``), never from the plant's name. A controller
may re-declare a field to give it its own default.
"""

from __future__ import annotations

import dataclasses

import jax

from neurotrack.controllers.kanayama_outer import KanayamaOuterLoop
from neurotrack.description import param
from neurotrack.references.base import RefView
from neurotrack.tasks import Demands, velocity_demands
from neurotrack.tasks.demands import task_name
from neurotrack.tasks.desired import motion_keys

Array = jax.Array


@dataclasses.dataclass(frozen=True, eq=False)
class TaskLoop(KanayamaOuterLoop):
    """``gains.K1``–``K3`` (unicycles) and ``gains.Lambda`` (fully actuated plants) of the plant's task."""

    Lam: float = param(5.0, key="gains.Lambda", check="nonneg",
                       doc="Λ of the joint-space task ν_r = q̇_d + Λe, 1/s (fully actuated plants)")

    @property
    def task(self) -> str:
        """'kanayama' or 'joint-space': the task the controller's model gets."""
        return task_name(self.model)  # type: ignore[attr-defined]

    @property
    def unused_keys(self) -> tuple[str, ...]:
        """The gains of the task this controller's model does not get (a search space leaves them out)."""
        return ("gains.Lambda",) if self.task == "kanayama" else ("gains.K1", "gains.K2", "gains.K3")

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        """Kanayama reads the pose and body velocity of the path; the joint task the desired motion."""
        model = self.model  # type: ignore[attr-defined]
        if model is None or task_name(model) == "kanayama":
            return ("pose", "vel")
        return motion_keys(model)

    def demands(self, y: dict[str, Array], ref: RefView) -> tuple[Array, Array, Demands]:
        """(q, ν) measured and the task's demands on them."""
        q, nu = self.model.measured(y)  # type: ignore[attr-defined]
        return q, nu, velocity_demands(self.model, q, nu, ref, self.K1, self.K2, self.K3, self.Lam)  # type: ignore[attr-defined]

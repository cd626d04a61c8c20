"""What a controller declares it records (``Controller.declared_signals``): each signal of its ``step`` with a
role and a unit taken from its model's Signals table (``neurotrack.signals``), never parsed from a name.

A signal along the model's velocities has a velocity's unit (``per_velocity``), a generalised force the unit
conjugate to it (``forces``: N along a length, N m along an angle), a norm the unit its entries share or
``MIXED`` (``norm_of``), a weight or a flag ``"1"``. Static Python, evaluated outside the compiled loop.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from neurotrack.signals import Signal, common, declared_unit, force_along

Unit = Callable[[str], str]


def _same(unit: str) -> str:
    return unit


def unit_of(model: object, name: str) -> str:
    """The unit the model's class declares for its signal ``name`` (static: nothing is evaluated)."""
    return declared_unit(model, name)


def per_name(model: object, names: Iterable[str], label: Callable[[str], str], role: str = "controller",
             unit: Unit = _same) -> tuple[Signal, ...]:
    """One signal per model signal in ``names``, named ``label(name)``, of it, in ``unit(its unit)``."""
    return tuple(Signal(label(n), unit(unit_of(model, n)), role, of=n) for n in names)


def per_velocity(model: object, prefix: str, role: str = "controller", unit: Unit = _same) -> tuple[Signal, ...]:
    """``prefix + v`` for each velocity v of the model (ν_r, r = ν_r − ν, s ...)."""
    return per_name(model, model.velocity_names, lambda n: f"{prefix}{n}", role, unit)  # type: ignore[attr-defined]


def forces(model: object, names: Iterable[str] | None = None) -> tuple[Signal, ...]:
    """The generalised forces along the model's velocities, named ``names`` (its ``force_names`` by default)."""
    names = model.force_names if names is None else names  # type: ignore[attr-defined]
    return tuple(Signal(f, force_along(unit_of(model, v)), "controller", of=v)
                 for f, v in zip(names, model.velocity_names, strict=True))  # type: ignore[attr-defined]


def norm_of(name: str, signals: Iterable[Signal]) -> Signal:
    """‖·‖ of ``signals``: their common unit, ``MIXED`` where they differ."""
    return Signal(name, common(s.unit for s in signals), "controller")


def scalar(name: str, unit: str = "1", role: str = "controller") -> Signal:
    """A scalar of the law's own (a weight norm, a flag: ``"1"``)."""
    return Signal(name, unit, role)

"""The signals a model declares: each state, input, recorded signal and flat measurement component with its unit
(a plant's), and every column of a run with its role (the plants', references', tasks' and controllers').

A module of its own below the model packages, which all declare signals: inside ``plants`` (whose package imports
every plant, and the plants the tasks and references) a reference or task importing it closed an import cycle.

A plant class declares ``units`` (name -> SI unit, ``"1"`` for a unitless quantity) for the names it owns;
``Plant.signals()`` builds the table from ``state_names``, ``input_names``, what ``record`` adds and the flat
measurement layout (a component named by the recorded signal it equals, ``q[0]`` is ``x``, else ``key[i]``:
see ``measurement_pieces``), plus the input limits the plant declares (``input_limits``).

``Signals.resolve`` gives the unit of a *derived* name too — what the engine and the controllers record about
the plant's signals: ``e_x`` (error), ``x_r`` (reference), ``ie_q1`` (integral of the error, ``rad s``),
``eid_v``/``xnn_v``/``ec_v``/``s_v`` (identification error, network estimate, velocity error, sliding
variable s = ν_r − ν), ``v_c`` (command), ``r_x`` (filtered error ė + Λe of a coordinate: its unit per second)
and ``f_hat_v``/``tau_x``/``d_hat_v``/``k_v`` (generalised force along a coordinate or velocity, a disturbance
estimate or a robust gain in force units: N along a length, N m along an angle).

*A run's columns.* Every signal a run records is declared where it is produced, with a role (``COLUMN_ROLES``)
and a unit: the engine declares time, the plant's records, the reference's, the tracking errors and the inputs
(``ClosedLoop.columns``), the reference its own records (``Reference.declared_signals``), and each controller
what its ``step`` records (``Controller.declared_signals``, from its model's table: a force conjugate to a
length is N, to an angle N m; ``per_second``, ``times_second``, ``force_along``, ``common``). A ``Columns``
table of them travels with the result (``metrics.json``'s ``"signals"``) and is what plots, tables and the
report read. ``unit_from_name`` — the name parser above — is only the fallback for a name that is no declared
column (a run directory written before the columns were declared, a plant's own signal labelled alone).
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

ROLES = ("state", "input", "recorded", "measurement")
# FALLBACK (with ``unit_from_name``): the units of the signals that are no plant's own — time, the reference's body
# twist (v_r, ω_r whatever the plant), what a controller names without a plant's name — for a name that is no
# declared column (an old run directory); a run declares its columns (``Columns``)
# (no "v_norm": TLNAC's ‖v‖ is of its robust force, eq. 8, in N and N m — it had "m/s" here, wrongly)
UNITS = {"t": "s", "v_r": "m/s", "omega_r": "rad/s", "tau_nn_r": "N m", "tau_nn_l": "N m",
         "w_c_right": "rad/s", "w_c_left": "rad/s", "ec_right": "rad/s", "ec_left": "rad/s"}
SAME_UNIT = ("e_", "eid_", "xnn_", "ec_", "s_")   # prefixes of a signal with the unit of the one it is of
FORCE = ("f_hat_", "tau_", "d_hat_", "k_")        # prefixes of a generalised force along a coordinate or velocity
_FORCE_UNITS = {"m": "N", "rad": "N m"}      # the force conjugate to a length, an angle (and their rates)

# the roles of a run's columns (``Signal.role`` of a declared column)
COLUMN_ROLES = {
    "time": "the simulation time t",
    "state": "a state of the plant",
    "recorded": "a signal the plant records beyond its states",
    "reference": "the reference of a plant signal (``of``: that signal)",
    "error": "a tracking error reference − actual of a plant signal (``of``): the errors the metrics judge",
    "input": "a plant input as applied (saturated)",
    "command": "a set-point a controller hands an inner loop or actuator: a velocity, a wheel rate, PWM counts",
    "controller": "what else a controller records: its own errors, estimates, forces, gains, weights, norms",
    "lyapunov": "the closed loop's Lyapunov candidate (and its rate)",
}
MIXED = "mixed"   # the unit of a sum of terms in different units: a Lyapunov candidate, a norm over m and rad
COUNT = "count"   # a raw actuator count (PWM)


@dataclass(frozen=True)
class Signal:
    """One named signal: its unit (``""`` where unknown), its role (a plant's ``ROLES``, or a run column's
    ``COLUMN_ROLES``), limits (inputs only) and ``of``, the signal it is derived from where it is one."""

    name: str
    unit: str
    role: str
    limits: tuple[float, float] | None = None
    of: str | None = None

    def to_json(self) -> dict[str, str]:
        return {"role": self.role, "unit": self.unit, **({"of": self.of} if self.of else {})}


@dataclass(frozen=True)
class Signals:
    """A plant's signals by role, in order: states, inputs, recorded signals beyond the states, measurement
    components (a name may be both a state and a measurement component)."""

    states: tuple[Signal, ...] = ()
    inputs: tuple[Signal, ...] = ()
    recorded: tuple[Signal, ...] = ()
    measurements: tuple[Signal, ...] = ()

    def of(self, role: str) -> tuple[Signal, ...]:
        if role not in ROLES:
            raise ValueError(f"role {role!r}: expected one of {', '.join(ROLES)}")
        return {"state": self.states, "input": self.inputs, "recorded": self.recorded,
                "measurement": self.measurements}[role]

    def _table(self) -> dict[str, str]:
        table: dict[str, str] = {}
        for group in (self.measurements, self.recorded, self.inputs, self.states):  # the states win
            table.update({s.name: s.unit for s in group})
        return table

    def unit(self, name: str) -> str:
        """The unit of one of the plant's own signals (``""`` when it is not one or its unit is unknown)."""
        return self._table().get(name, "")

    def resolve(self, name: str, common: Mapping[str, str] = UNITS) -> str | None:
        """The unit of ``name``, one of the plant's signals or derived from one (see the module's docstring),
        with ``common`` the units of the signals that are no plant's own (``"t"``); None when unknown."""
        return unit_from_name(name, {**common, **{k: v for k, v in self._table().items() if v}})


class Columns(dict):
    """The declared columns of a run: name -> ``Signal`` (role, unit, ``of``), in the order they are recorded.
    ``plant`` is the plant's Signals table (or the plant, whose table is built when first read: that evaluates
    the plant's equations eagerly, which a warm run that only prints its metrics should not), read only for a
    name that is no column (``unit_from_name``)."""

    def __init__(self, signals: Any = (), plant: Any = None) -> None:
        super().__init__((s.name, s) for s in signals)
        self._plant = plant

    @property
    def plant(self) -> Signals | None:
        if self._plant is not None and not isinstance(self._plant, Signals):
            self._plant = self._plant.signals()
        return self._plant

    def unit(self, name: str) -> str | None:
        """The declared unit of column ``name`` (None when it is no column)."""
        s = self.get(name)
        return None if s is None else s.unit

    def with_role(self, role: str) -> tuple[Signal, ...]:
        if role not in COLUMN_ROLES:
            raise ValueError(f"role {role!r}: expected one of {', '.join(COLUMN_ROLES)}")
        return tuple(s for s in self.values() if s.role == role)

    def errors(self) -> dict[str, str]:
        """{tracked signal: its error column}, in the order declared (the ``"error"`` columns' ``of``)."""
        return {s.of or s.name: s.name for s in self.with_role("error")}

    def to_json(self) -> dict[str, dict[str, str]]:
        return {n: s.to_json() for n, s in self.items()}

    @classmethod
    def from_json(cls, table: Mapping[str, Mapping[str, str]], plant: Signals | None = None) -> Columns:
        return cls((Signal(n, str(d.get("unit", "")), str(d.get("role", "controller")), of=d.get("of"))
                    for n, d in table.items()), plant)


def declared_unit(plant: Any, name: str) -> str:
    """The unit ``plant``'s class declares for its signal ``name`` (``units``, else ``default_unit``): what its
    Signals table holds for a name it has, read without evaluating the plant (a declaration is static)."""
    return dict(plant.units).get(name, plant.default_unit)


def axis_unit(name: str, plant: Any = None) -> str | None:
    """The unit to print by signal ``name`` of a run's ``Columns`` (its declared unit), else of ``plant`` (a
    Plant, its Signals, or None: the signals of no plant; the fallback ``unit_from_name``): None when it has
    none (a unitless ``"1"`` and a ``"mixed"`` sum included) or it is not known."""
    if isinstance(plant, Columns):
        unit = plant.unit(name)
        if unit is None:   # not a column: the plant's table and the name (fallback)
            unit = (plant.plant or Signals()).resolve(name)
    else:
        table = plant if isinstance(plant, Signals) else Signals() if plant is None else plant.signals()
        unit = table.resolve(name)
    return None if unit in (None, "", "1", MIXED) else unit


# --- the units of derived signals, for the declarations -------------------------------------------------------
def per_second(unit: str) -> str:
    """The unit of the rate of a quantity in ``unit``: m -> m/s, 1 -> 1/s (a mixed one stays mixed)."""
    if unit in ("", MIXED):
        return unit
    return f"{unit[:-2]}/s^2" if unit.endswith("/s") else f"{unit}/s"


def times_second(unit: str) -> str:
    """The unit of the time integral of a quantity in ``unit`` (``"rad s"``, ``"rad/s s"``: as ``ie_`` had it)."""
    return unit if unit in ("", MIXED) else f"{unit} s"


def force_along(unit: str) -> str:
    """The generalised force conjugate to a coordinate (or velocity) in ``unit``: N along a length, N m along an
    angle; ``"1"`` on a unitless one, ``MIXED`` where neither."""
    if unit == "1":
        return "1"
    return _FORCE_UNITS.get(unit.removesuffix("/s"), MIXED)


def common(units: Any) -> str:
    """The unit of a norm (or sum) of quantities in ``units``: theirs when they share one, else ``MIXED``."""
    found = set(units)
    return found.pop() if len(found) == 1 else MIXED


def unit_from_name(name: str, table: Mapping[str, str]) -> str | None:
    """FALLBACK ONLY: the unit of ``name`` parsed from its prefixes and suffixes (``e_``, ``ie_``, ``f_hat_``,
    ``_r`` ...) over ``table`` — for a name that is no declared column of a run (a run directory written before
    runs declared their columns, a plant's own signal labelled without a run). A run's columns are declared."""
    if name in table:
        return table[name]
    if name.startswith("ie_"):  # ∫e dt
        inner = unit_from_name(name[3:], table)
        return f"{inner} s" if inner else None
    for p in SAME_UNIT:
        if name.startswith(p):
            return unit_from_name(name[len(p):], table)
    for p in FORCE:
        if name.startswith(p):
            inner = unit_from_name(name[len(p):], table)
            return _FORCE_UNITS.get(inner.removesuffix("/s")) if inner else None
    if name.startswith("r_"):   # r = ė + Λe of a coordinate
        inner = unit_from_name(name[2:], table)
        return f"{inner}/s" if inner and "/" not in inner else None
    if name.endswith(("_r", "_c")):   # a reference, a command
        return unit_from_name(name[:-2], table)
    return None


def _at_generic_state(plant: Any) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """(plant.measure, plant.record) at a generic state: a seeded random one, where two signals coincide only
    when they are the same quantity."""
    with jax.enable_x64(True):
        x = jnp.asarray(np.random.default_rng(12345).standard_normal(np.shape(plant.initial_state())))
        y = {k: np.asarray(v) for k, v in plant.measure(x).items()}
        rec = {k: float(v) for k, v in plant.record(x).items()}
    return y, rec


def measurement_pieces(plant: Any) -> tuple[tuple[tuple[str, tuple[int, ...]], ...], tuple[str, ...]]:
    """((key, shape) of each piece of ``plant.measure``, in order; the name of each flat component), the
    components named by matching the plant's recorded signals at a generic state."""
    return _pieces(*_at_generic_state(plant))


def _pieces(y: dict[str, np.ndarray], rec: dict[str, float]
            ) -> tuple[tuple[tuple[str, tuple[int, ...]], ...], tuple[str, ...]]:
    pieces, names = [], []
    for key, v in y.items():
        pieces.append((key, tuple(v.shape)))
        for i, value in enumerate(np.ravel(v)):
            same = [n for n, r in rec.items() if r == float(value)]
            names.append(same[0] if len(same) == 1 else f"{key}[{i}]")
    if len(set(names)) != len(names):  # two pieces measure the same signal: keep them apart by position
        names = [f"{k}[{i}]" for k, shape in pieces for i in range(int(np.prod(shape, dtype=int)))]
    return tuple(pieces), tuple(names)


_BUILT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def plant_signals(plant: Any) -> Signals:
    """The Signals table of ``plant`` (built once per plant object: plants are frozen)."""
    built = _BUILT.get(plant)
    if built is not None:
        return built
    units, default = dict(plant.units), plant.default_unit

    def unit(name: str) -> str:
        return units.get(name, default)

    limits = plant.input_limits()
    y, rec = _at_generic_state(plant)
    recorded = [n for n in rec if n not in plant.state_names]
    out = Signals(states=tuple(Signal(n, unit(n), "state") for n in plant.state_names),
                  inputs=tuple(Signal(n, unit(n), "input", limits.get(n)) for n in plant.input_names),
                  recorded=tuple(Signal(n, unit(n), "recorded") for n in recorded),
                  measurements=tuple(Signal(n, unit(n), "measurement") for n in _pieces(y, rec)[1]))
    _BUILT[plant] = out
    return out

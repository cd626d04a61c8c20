"""Frozen system descriptions: dataclasses that are JAX pytrees and can be built from a config table.

A description holds parameters only; everything that changes lives in the state pytree. Numeric
fields (``param``) are pytree leaves, so a changed gain never retraces and a batch of descriptions can
be ``vmap``-ed; ``option`` fields are static (strings, flags, sizes) and part of the compiled shape.
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np

from neurotrack.infra.errors import ConfigError

_NO_DEFAULT = dataclasses.MISSING


def param(default: Any, *, key: str | None = None, check: str | None = None,
          shape: tuple[int, ...] | None = None, allow_inf: bool = False, shared: bool = False, doc: str = "") -> Any:
    """A numeric parameter (a traced pytree leaf). ``check``: 'positive', 'nonneg' or None. Every value is
    checked finite when it is built (NaN never passes; ``allow_inf``: +inf is a meaningful value). ``shared``:
    a value a batch's runs are grouped by, so that a block of them has one: the engine then gives the block's
    program it unbatched (``shared_leaves``), and a ``lax.cond`` on it runs one branch, not both."""
    return dataclasses.field(default=default, metadata={
        "static": False, "key": key, "check": check, "shape": shape, "allow_inf": allow_inf, "shared": shared,
        "doc": doc})


def option(default: Any, *, key: str | None = None, choices: tuple | None = None,
           check: str | None = None, doc: str = "") -> Any:
    """A static setting (string, flag, integer size): part of the compiled program."""
    return dataclasses.field(default=default, metadata={
        "static": True, "key": key, "choices": choices, "check": check, "doc": doc})


def system(cls: type) -> type:
    """Make ``cls`` a frozen dataclass registered as a pytree (params as leaves, options static)."""
    if "__post_init__" not in cls.__dict__:
        cls.__post_init__ = _arrays_from_sequences  # set before dataclass() so __init__ calls it
    cls = dataclasses.dataclass(frozen=True, eq=False)(cls)
    data = tuple(f.name for f in dataclasses.fields(cls) if not f.metadata.get("static", False))
    meta = tuple(f.name for f in dataclasses.fields(cls) if f.metadata.get("static", False))

    # The class is part of the static data: a subclass (a test's flipped law, say) is a different
    # program. (``register_dataclass`` treedefs of a class and its subclass compare equal.)
    def flatten(obj: Any) -> tuple[list, tuple]:
        return [getattr(obj, n) for n in data], (cls, tuple(getattr(obj, n) for n in meta))

    def unflatten(aux: tuple, children: Any) -> Any:
        obj = object.__new__(cls)  # no __init__: children may be tracers or placeholders
        for n, v in zip(data, children, strict=True):
            object.__setattr__(obj, n, v)
        for n, v in zip(meta, aux[1], strict=True):
            object.__setattr__(obj, n, v)
        return obj

    jax.tree_util.register_pytree_node(cls, flatten, unflatten)
    cls._pytree_data = data  # the leaves' fields, in order (``shared_leaves``)
    return cls


def shared_leaves(tree: Any) -> list[bool]:
    """Per leaf of ``tree`` (``jax.tree_util.tree_leaves``' order): whether it is a ``param(shared=True)``
    field's, in a description anywhere in it."""
    flags: list[bool] = []

    def walk(x: Any, shared: bool) -> None:
        if _is_system(x):
            fields = {f.name: f for f in dataclasses.fields(x)}
            for name in type(x)._pytree_data:  # the flattening's order
                walk(getattr(x, name), shared or fields[name].metadata.get("shared", False))
            return
        parts = jax.tree_util.tree_leaves(x, is_leaf=lambda y: y is not x and _is_system(y))
        if len(parts) == 1 and parts[0] is x:
            flags.append(shared)
            return
        for part in parts:
            walk(part, shared)

    walk(tree, False)
    return flags


def shared_values(tree: Any) -> list[Any]:
    """The leaves of ``tree`` that are ``param(shared=True)`` fields', in ``tree_leaves``' order."""
    leaves = jax.tree_util.tree_leaves(tree)
    return [x for x, s in zip(leaves, shared_leaves(tree), strict=True) if s]


def _is_system(x: Any) -> bool:
    return "_pytree_data" in type(x).__dict__


def _arrays_from_sequences(self: Any) -> None:
    """Tuple/list values of numeric fields become float64 arrays (defaults are written as tuples)."""
    for f in dataclasses.fields(self):
        value = getattr(self, f.name)
        if not f.metadata.get("static", False) and isinstance(value, tuple | list):
            object.__setattr__(self, f.name, np.asarray(value, dtype=np.float64))


def configurable(f: dataclasses.Field) -> bool:
    """Whether a field is a key of its config table (a controller's ``model`` is built apart)."""
    return f.init and not f.metadata.get("model", False)


def config_key(f: dataclasses.Field) -> str:
    """The dotted key of a field in its config table (``gains.K4`` for a field grouped under gains)."""
    return f.metadata.get("key") or f.name


def _keyed(obj: Any) -> dict[str, dataclasses.Field]:
    """A description's (class or instance) fields by config key."""
    return {config_key(f): f for f in dataclasses.fields(obj) if configurable(f)}


def _unknown(key: str, known: Any) -> ConfigError:
    return ConfigError(f"unknown key '{key}' (known keys: {', '.join(sorted(known))})")


def resolve(obj: Any, key: str, where: str) -> tuple[tuple[str, ...], dataclasses.Field]:
    """The one way into a nested description by dotted key (in the spirit of equinox's ``tree_at``): the
    attribute path and the field of ``key`` in ``obj``, whose own dotted name is ``where``. A key is a field's
    config key (``gains.K4``) or a nested description's field name and a key in it (``model.mass``, the
    controller's model): ``resolve(loop.controller, "gains.K4", "controller")`` -> (("K4",), its field). An
    unknown key is a one-line ConfigError naming it (``where.key``) with the known keys where the walk stopped."""
    path: tuple[str, ...] = ()
    rest = key
    while True:
        fields = _keyed(obj)
        if rest in fields:
            return (*path, fields[rest].name), fields[rest]
        head, _, tail = rest.partition(".")
        subs = {f.name: f for f in dataclasses.fields(obj)
                if f.init and dataclasses.is_dataclass(getattr(obj, f.name, None))}
        if not tail or head not in subs:
            known = [*fields, *(f"{n}.*" for n in subs if n not in fields)]
            raise _unknown(f"{where}.{key}", [".".join((*path, k)) for k in known])
        obj, path, rest = getattr(obj, head), (*path, head), tail


def table_get(table: Mapping[str, Any], key: str) -> Any:
    """The value at dotted ``key`` in a nested table; KeyError (the key) where there is none."""
    node: Any = table
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def table_set(table: dict[str, Any], key: str, value: Any) -> None:
    """``value`` at dotted ``key`` in a nested table, making the tables on the way; a ConfigError where a value
    stands on the way."""
    *parents, leaf = key.split(".")
    node = table
    for part in parents:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"'{key}': '{part}' is a value, not a table")
    node[leaf] = value


def flatten_table(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"gains": {"K4": 1}}`` -> ``{"gains.K4": 1}``."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_table(v, name + "."))
        else:
            out[name] = v
    return out


def _coerce(value: Any, f: dataclasses.Field, hint: Any, where: str) -> Any:
    meta = f.metadata
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        if meta.get("choices") and value not in meta["choices"]:
            raise ConfigError(f"{where}: {value!r} is not one of {', '.join(meta['choices'])}")
        return value
    if isinstance(value, str) and value == "none" and meta.get("allow_inf"):  # "no limit" in words: +inf
        shape = meta.get("shape")
        return np.full(shape, np.inf) if shape and min(shape) > 0 else np.inf
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    # arrays: nested lists of numbers
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected a number or a list of numbers, got {value!r}") from None
    if arr.dtype == object:
        raise ConfigError(f"{where}: expected a regular list of numbers, got {value!r}")
    shape = meta.get("shape")
    if shape is not None and (len(shape) != arr.ndim or any(s not in (-1, n) for s, n in zip(shape, arr.shape,
                                                                                               strict=False))):
        want = "x".join("N" if s == -1 else str(s) for s in shape)
        raise ConfigError(f"{where}: expected shape {want}, got {'x'.join(map(str, arr.shape)) or 'scalar'}")
    return arr


def _check(value: Any, f: dataclasses.Field, where: str) -> None:
    if isinstance(value, str | bool):
        return
    check = f.metadata.get("check")
    arr = np.asarray(value, dtype=float)
    if np.any(np.isnan(arr)):
        raise ConfigError(f"{where}: must be a number, got {_shown(value)}")
    if not np.all(np.isfinite(arr)) and not (f.metadata.get("allow_inf") and np.all(arr > -np.inf)):
        raise ConfigError(f"{where}: must be finite, got {_shown(value)}")
    if check == "positive" and not np.all(arr > 0):
        raise ConfigError(f"{where}: must be positive, got {value!r}")
    if check == "nonneg" and not np.all(arr >= 0):
        raise ConfigError(f"{where}: must be non-negative, got {value!r}")


def _shown(value: Any) -> str:
    """A value as a user wrote it (nan, inf, lists), not numpy's repr."""
    return str(np.asarray(value).tolist()) if isinstance(value, np.ndarray) else repr(value)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints`` of a description class, once: evaluating the annotations' strings was most of
    building a scenario (a league builds thousands)."""
    return typing.get_type_hints(cls)


def build(cls: type, table: Mapping[str, Any], where: str, ignore: tuple[str, ...] = ("kind",)) -> Any:
    """Build description ``cls`` from a config table; unknown keys, wrong types, bad values -> ConfigError."""
    hints = _hints(cls)
    fields = _keyed(cls)
    flat = {k: v for k, v in flatten_table(table).items() if k not in ignore}
    kwargs: dict[str, Any] = {}
    for key, value in flat.items():
        if key not in fields:
            raise _unknown(f"{where}.{key}", fields)
        f = fields[key]
        coerced = _coerce(value, f, hints[f.name], f"{where}.{key}")
        _check(coerced, f, f"{where}.{key}")
        kwargs[f.name] = coerced
    for key, f in fields.items():
        if f.name in kwargs:
            continue
        if f.default is _NO_DEFAULT and f.default_factory is _NO_DEFAULT:
            raise ConfigError(f"missing key '{where}.{key}'")
        if not f.metadata.get("static", False):
            kwargs[f.name] = _coerce(f.default, f, hints[f.name], f"{where}.{key}")
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(where)
    return obj


def to_table(obj: Any) -> dict[str, Any]:
    """The config table of a description (inverse of ``build``), nested by dotted keys."""
    out: dict[str, Any] = {}
    kind = getattr(type(obj), "kind", None)
    if kind:
        out["kind"] = kind
    for f in dataclasses.fields(obj):
        if not configurable(f):
            continue
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray | jax.Array):
            value = np.asarray(value).tolist()
        table_set(out, config_key(f), value)
    return out


def describe_fields(cls: type) -> list[tuple[str, Any, str]]:
    """(key, default, doc) for every configurable field: what `neurotrack show` documents."""
    return [(config_key(f), f.default, f.metadata.get("doc", "")) for f in dataclasses.fields(cls) if configurable(f)]

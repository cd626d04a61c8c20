"""A runtime's state (learned weights, estimates, integrators, the reference's state) as named arrays in a file.

The file is a NumPy ``.npz``: one array per state leaf, named by its path (``ctrl.W``, ``ref``), and
``__meta__``, a JSON string with the scenario's name and the precision, for the messages when a file does not fit.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.infra.errors import ConfigError

META = "__meta__"


def leaf_name(path: tuple) -> str:
    """``("ctrl", "W")`` -> ``"ctrl.W"`` for a pytree key path."""
    parts = []
    for k in path:
        for attr in ("key", "idx", "name"):
            if hasattr(k, attr):
                parts.append(str(getattr(k, attr)))
                break
        else:
            parts.append(str(k))
    return ".".join(parts) or "state"


def named_leaves(tree: Any) -> dict[str, np.ndarray]:
    """The leaves of ``tree`` by ``leaf_name``, in pytree order."""
    return {leaf_name(p): np.asarray(x) for p, x in jax.tree_util.tree_flatten_with_path(tree)[0]}


def save(path: str | Path, tree: Any, meta: dict[str, Any]) -> Path:
    """Write ``tree``'s leaves to ``path`` (exactly that name: no ``.npz`` appended)."""
    path = Path(path).expanduser()
    arrays = named_leaves(tree)
    try:
        with open(path, "wb") as fh:
            np.savez(fh, **arrays, **{META: np.asarray(json.dumps(meta))})
    except OSError as e:
        raise ConfigError(f"state file {path}: cannot write it ({e.strerror})") from None
    return path


def load(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(arrays by name, meta) of a state file, or a one-line ConfigError."""
    path = Path(path).expanduser()
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.array(data[k]) for k in data.files}
    except FileNotFoundError:
        raise ConfigError(f"state file {path}: no such file") from None
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise ConfigError(f"state file {path}: not a saved runtime state ({e})") from None
    try:
        meta = json.loads(str(arrays.pop(META)))
    except (KeyError, ValueError):
        raise ConfigError(f"state file {path}: not a saved runtime state (no {META})") from None
    return arrays, meta


def fitted(arrays: dict[str, Any], want: dict[str, Any], where: str) -> dict[str, np.ndarray]:
    """``arrays`` checked against ``want`` (name -> anything with ``shape`` and ``dtype``: the same names, shapes and
    finite numbers) and cast to its dtypes, in ``want``'s order; a one-line ConfigError naming ``where`` otherwise."""
    if set(arrays) != set(want):
        extra, missing = sorted(set(arrays) - set(want)), sorted(set(want) - set(arrays))
        raise ConfigError(f"{where}: does not fit this controller (unknown {extra or 'none'}, missing "
                          f"{missing or 'none'})")
    out = {}
    for name, ref in want.items():
        a = np.asarray(arrays[name])
        if a.shape != tuple(ref.shape):
            raise ConfigError(f"{where}: {name} has shape {a.shape}, this controller's is {tuple(ref.shape)}")
        if not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
            raise ConfigError(f"{where}: {name} is not finite numbers")
        out[name] = a.astype(ref.dtype)
    return out

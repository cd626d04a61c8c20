"""Layers point one way (numerics → models → engine → scenarios → core API → workflows → commands), with
no import cycle; model code keeps library calls that break XLA's one-function loops out."""

from __future__ import annotations

import ast
from pathlib import Path

import neurotrack

SRC = Path(neurotrack.__file__).parent

# lowest first; a module may import from its own layer or below
LAYERS = [
    ("numerics", ("_ops", "_autoload", "infra", "description", "registry")),
    ("models", ("signals", "references", "tasks", "networks", "plants", "controllers")),
    ("engine", ("sim",)),
    ("scenarios", ("scenarios",)),
    ("core", ("metrics", "results")),
    ("services", ("services",)),
    ("workflows", ("workflows", "runtime", "envs")),
    ("commands", ("commands", "cli")),
]
RANK = {top: i for i, (_, tops) in enumerate(LAYERS) for top in tops}
MODEL_PACKAGES = ("plants", "references", "tasks", "networks", "controllers")


def _modules() -> dict[str, Path]:
    mods = {}
    for f in SRC.rglob("*.py"):
        parts = f.relative_to(SRC).with_suffix("").parts
        name = ".".join(("neurotrack", *parts)).removesuffix(".__init__")
        mods[name] = f
    return mods


def _imports(path: Path, name: str) -> set[str]:
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = pkg.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            out |= {base} | {f"{base}.{a.name}" for a in node.names}
    return {m for m in out if m.startswith("neurotrack.")}


def _top(module: str) -> str:
    return module.split(".")[1]


def test_every_module_belongs_to_a_layer():
    unplaced = {_top(m) for m in _modules() if m != "neurotrack" and _top(m) not in RANK}
    assert not unplaced, f"modules outside the layer map: {sorted(unplaced)}"


def test_no_import_reaches_a_higher_layer():
    upward = []
    for name, path in _modules().items():
        if name == "neurotrack":  # the package's public API imports from every layer by design
            continue
        for imp in _imports(path, name):
            if _top(imp) in RANK and RANK[_top(imp)] > RANK[_top(name)]:
                upward.append(f"{name} -> {imp}")
    assert not upward, "imports from a higher layer:\n" + "\n".join(sorted(upward))


def test_no_import_cycle():
    mods = _modules()

    def target(imp: str) -> str | None:
        while imp and imp not in mods:
            imp = imp.rpartition(".")[0]
        return imp or None

    graph = {m: {t for i in _imports(p, m) if (t := target(i)) and t != m and not m.startswith(t + ".")}
             for m, p in mods.items()}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m: str, path: list[str]) -> bool:
        state[m] = 1
        for n in graph[m]:
            if state.get(n) == 1:
                cycle.extend([*path[path.index(n):], n] if n in path else [m, n])
                return True
            if n not in state and visit(n, [*path, n]):
                return True
        state[m] = 2
        return False

    for m in mods:
        if m not in state and visit(m, [m]):
            break
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_model_code_has_no_matmul_operator_outside_its_exceptions():
    """``@`` on small arrays is a library call (a dot) that splits a compiled loop into kernels; new model
    code uses ``_ops.smallmat.mm`` (ruff's TID251 bans einsum, jnp.linalg and libm sin/cos there). The uses
    below predate that rule and stay: rewriting them as ``mm`` changes the last bits of the bundled
    scenarios' results (a dot and a reduction round differently), which must stay as published."""
    allowed = {
        "plants/diffdrive_wheels.py": 1, "plants/double_pendulum.py": 2, "networks/dynamic.py": 4,
        "networks/rbf.py": 1, "controllers/rnn_pi.py": 6, "controllers/torque_rbf.py": 2,
    }
    found = {}
    for pkg in MODEL_PACKAGES:
        for f in (SRC / pkg).rglob("*.py"):
            n = sum(isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult)
                    for node in ast.walk(ast.parse(f.read_text())))
            if n:
                found[str(f.relative_to(SRC))] = n
    assert found == allowed


_IMPORT_EACH_FIRST = """
import importlib, pkgutil, sys
import neurotrack
names = [m.name for m in pkgutil.walk_packages(neurotrack.__path__, "neurotrack.")]
for name in names:
    for k in [k for k in sys.modules if k == "neurotrack" or k.startswith("neurotrack.")]:
        del sys.modules[k]
    try:
        importlib.import_module(name)
    except Exception as exc:
        print(f"{name}: {type(exc).__name__}: {exc}")
"""


def test_every_module_imports_first_in_a_fresh_interpreter():
    """What the static graph above does not see: a package's __init__ that imports all its modules (the plants,
    the controllers) runs them when any one is imported, so a reference importing a plant module once closed a
    cycle that broke ``from neurotrack.references.base import RefView`` as a program's first import."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _IMPORT_EACH_FIRST], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "", "modules that fail as a program's first import:\n" + out.stdout

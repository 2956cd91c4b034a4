"""The Python packages obey the layer order of docs/layout.md (DESIGN.md Sec. 2): a module imports only its own
package and the layers above it, and no import (at module level or inside a function) closes a cycle.

The imports are read from the sources with ``ast``, so nothing is executed and a lazy import inside a function
counts the same as one at the top of the file.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

# Top to bottom; a package may import the ones in earlier rows. Packages in one row are independent of each other.
LAYERS = [
    ("slamlens",),  # the package itself: its docstring and __version__
    ("slamlens._core", "slamlens._wrap", "slamlens.version"),
    # --set parsing (by the C++ schema's rules) and the one list of which estimator name is a GTSAM peer.
    ("slamlens.settings_overrides", "slamlens.estimator_names"),
    # The thin wrappers of the C++ layers, in the C++ order.
    ("slamlens.lie",),
    ("slamlens.manifold",),
    ("slamlens.cost",),
    ("slamlens.models",),
    ("slamlens.solve",),
    ("slamlens.io",),
    ("slamlens.datasets",),
    ("slamlens.sim",),
    ("slamlens.frontend",),
    ("slamlens.eval",),
    # The back ends fed a stream: the engine's presets and runner, and the GTSAM peers.
    ("slamlens.estimators", "slamlens.peers"),
    ("slamlens.experiments",),
    ("slamlens.cli",),
]
RANK = {package: rank for rank, row in enumerate(LAYERS) for package in row}


SOURCES = sorted(SRC.rglob("*.py"))


def module_name(path, src=SRC):
    parts = list(path.relative_to(src).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p) for p in SOURCES} | {"slamlens._core"}


def package_of(module):
    """The layer a module belongs to: the longest entry of LAYERS that is the module or contains it."""
    candidates = [p for p in RANK if module == p or module.startswith(p + ".")]
    return max(candidates, key=len) if candidates else None


def imported_modules(path, src=SRC):
    """(line, module) of every ``slamlens`` import in the file, relative imports resolved."""
    module = module_name(path, src)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            # ``from slamlens import lie`` imports the module slamlens.lie; ``from slamlens import __version__``
            # and ``from slamlens.io.tum import x`` import a name of the module slamlens / slamlens.io.tum.
            for alias in node.names:
                child = f"{base}.{alias.name}"
                found.append((node.lineno, child if child in MODULES else base))
    return [(line, name) for line, name in found if name == "slamlens" or name.startswith("slamlens.")]




def test_every_module_belongs_to_a_layer():
    orphans = [module_name(p) for p in SOURCES if package_of(module_name(p)) is None]
    assert not orphans, f"modules outside every layer of LAYERS (add them to one): {orphans}"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(SRC)))
def test_imports_only_layers_above(path):
    own = package_of(module_name(path))
    wrong = []
    for line, name in imported_modules(path):
        target = package_of(name)
        if target is None or target == own:
            continue
        if RANK[target] >= RANK[own]:
            wrong.append(f"line {line}: imports {name} ({target} is not above {own})")
    assert not wrong, f"{path.relative_to(SRC)}:\n  " + "\n  ".join(wrong)


def test_no_import_cycles():
    graph = {module_name(p): {n for _, n in imported_modules(p)} for p in SOURCES}
    # Importing a submodule runs its package's __init__ first; the edge to the package is not a cycle.
    state, stack, cycles = {}, [], []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for target in sorted(graph.get(node, ())):
            if target not in graph or node.startswith(target + "."):
                continue
            if state.get(target) == "open":
                cycles.append(stack[stack.index(target) :] + [target])
            elif target not in state:
                visit(target)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_checker_sees_a_violation(tmp_path):
    """The parser resolves relative and ``from slamlens import x`` imports (a checker that saw none would pass)."""
    package = tmp_path / "slamlens" / "io"
    package.mkdir(parents=True)
    probe = package / "probe.py"
    probe.write_text("from slamlens import cli\nfrom ..eval import ate\n\ndef f():\n    import slamlens.frontend.run\n")
    found = [name for _, name in imported_modules(probe, src=tmp_path)]
    assert found == ["slamlens.cli", "slamlens.eval.ate", "slamlens.frontend.run"]
    assert all(RANK[package_of(n)] > RANK["slamlens.io"] for n in found)

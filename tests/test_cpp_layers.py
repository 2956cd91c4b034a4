"""The C++ core's layers (DESIGN.md Sec. 2): lie -> manifold -> cost -> models -> solve -> estimators -> sim (the
photometric replay's renderer, DESIGN.md's "sim: Python + C++ where speed needs it"). A file includes only its own
layer and the ones above it; this reads every #include line of cpp/slamlens and fails on one that reaches a layer
below."""

import re
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / "cpp" / "slamlens"
LAYERS = ("lie", "manifold", "cost", "models", "solve", "estimators", "sim")
INCLUDE = re.compile(r'^\s*#\s*include\s*"slamlens/([a-z_]+)/', re.MULTILINE)


def _sources():
    return sorted(p for p in CORE.rglob("*") if p.suffix in (".hpp", ".cpp"))


def test_the_core_has_exactly_the_layers():
    assert sorted(p.name for p in CORE.iterdir() if p.is_dir()) == sorted(LAYERS)


def test_no_file_includes_a_layer_below_its_own():
    violations = []
    for path in _sources():
        layer = path.relative_to(CORE).parts[0]
        for included in INCLUDE.findall(path.read_text()):
            if included not in LAYERS or LAYERS.index(included) > LAYERS.index(layer):
                violations.append(f"{path.relative_to(CORE)} ({layer}) includes slamlens/{included}/")
    assert not violations, "\n".join(violations)


def test_the_pattern_reads_every_layers_includes():
    """The pattern matches the include lines as the sources write them (a regex that never matched would pass)."""
    found = {included for path in _sources() for included in INCLUDE.findall(path.read_text())}
    assert found == set(LAYERS)


def test_chart_jacobians_live_in_manifold():
    assert (CORE / "manifold" / "chart_jacobians.hpp").exists()
    assert not list(CORE.glob("models/chart_jacobians.hpp")) and not list(CORE.glob("cost/chart_jacobians.hpp"))

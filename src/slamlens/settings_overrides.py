"""``--set key=value`` overrides of a settings dataclass (the GTSAM peers'), typed from its fields.

The engine's settings are declared and parsed in C++ (``slamlens.estimators.presets.resolve``); a dataclass'
values are spelled by the same rules, parsed by the same C++ function (``_core.estimators.parse_setting_text``:
true/false/yes/no/on/off/1/0, whole integers, finite numbers)."""

from dataclasses import fields

from slamlens import _core


def _parse(field, text):
    type_name = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", str(field.type))
    # An optional field (``int | None``) takes its base type, or "none" for None (e.g. "use the per-peer default").
    parts = [part.strip() for part in type_name.split("|")]
    if "None" in parts and len(parts) == 2:
        if text.lower() == "none":
            return None
        type_name = next(part for part in parts if part != "None")
    return _core.estimators.parse_setting_text(field.name, type_name, text)


def parse_overrides(settings_class, items):
    """A dict of typed values from ``key=value`` strings; unknown keys and bad values are clear errors."""
    by_name = {f.name: f for f in fields(settings_class)}
    changes = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--set {item}: expected key=value")
        if key not in by_name:
            raise ValueError(f"--set {item}: unknown setting '{key}' (known: {', '.join(by_name)})")
        try:
            changes[key] = _parse(by_name[key], value)
        except ValueError as exc:
            raise ValueError(f"--set {item}: {exc}") from exc
    return changes

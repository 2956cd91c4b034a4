"""``--set key=value`` overrides of a settings dataclass, typed from its fields (shared by presets and peers)."""

from dataclasses import fields

_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def _parse(field, text, choices):
    type_name = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", str(field.type))
    # An optional field (``int | None``) takes its base type, or "none" for None (e.g. "use the per-peer default").
    parts = [part.strip() for part in type_name.split("|")]
    if "None" in parts and len(parts) == 2:
        if text.lower() == "none":
            return None
        type_name = next(part for part in parts if part != "None")
    if type_name == "bool":
        if text.lower() in _TRUE:
            return True
        if text.lower() in _FALSE:
            return False
        raise ValueError(f"--set {field.name}={text}: expected true or false")
    caster = {"int": int, "float": float}.get(type_name, str)
    try:
        value = caster(text)
    except ValueError as exc:
        raise ValueError(f"--set {field.name}={text}: expected {'an integer' if caster is int else 'a number'}") from exc
    if field.name in choices and value not in choices[field.name]:
        raise ValueError(f"--set {field.name}={text}: expected one of {', '.join(choices[field.name])}")
    return value


def parse_overrides(settings_class, items, choices=None):
    """A dict of typed values from ``key=value`` strings; unknown keys and bad values are clear errors."""
    by_name = {f.name: f for f in fields(settings_class)}
    changes = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--set {item}: expected key=value")
        if key not in by_name:
            raise ValueError(f"--set {item}: unknown setting '{key}' (known: {', '.join(by_name)})")
        changes[key] = _parse(by_name[key], value, choices or {})
    return changes

"""``slamlens presets``: the estimator presets, their settings, and the settings' schema.

``--json`` prints the schema (every setting: type, default, choices or range, where it applies, doc), the presets
(their values and descriptions) and the GTSAM peers; ``--markdown`` prints docs/settings.md's generated table."""

import json
from pathlib import Path

from slamlens.estimator_names import PEERS
from slamlens.estimators.presets import DESCRIPTIONS, PRESETS, resolve, schema


def register(subparsers):
    p = subparsers.add_parser("presets", help="list the estimator presets, their settings and the settings' schema")
    p.add_argument("name", nargs="?", help="show one preset: every setting it runs with")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a setting (with NAME)")  # fmt: skip
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="machine-readable: the schema, the presets and the peers")
    out.add_argument("--markdown", action="store_true", help="the settings table of docs/settings.md")
    out.add_argument("--write-doc", metavar="PATH", help="replace the generated table in PATH (docs/settings.md)")
    p.set_defaults(func=run)


def as_json(names=None, overrides=()):
    """The schema, the presets (values that differ from the defaults, and every setting as resolved) and peers."""
    names = list(PRESETS) if names is None else names
    return {
        "settings": schema(),
        "presets": {name: {"description": DESCRIPTIONS[name], "values": dict(PRESETS[name]),
                           "resolved": resolve(name, overrides).to_dict()} for name in names},  # fmt: skip
        "peers": list(PEERS),
    }


def _cell(text):
    return str(text).replace("|", "\\|")


def settings_markdown():
    """The generated part of docs/settings.md: one row per setting, then one per preset."""
    def value(v):
        return "true" if v is True else "false" if v is False else str(v)

    lines = ["| setting | type | default | valid | applies to | what it does |", "|---|---|---|---|---|---|"]
    for row in schema():
        valid = ", ".join(row["choices"]) if "choices" in row else row.get("range", "true, false")
        lines.append("| " + " | ".join(_cell(c) for c in (f"`{row['name']}`", row["type"], value(row["default"]),
                                                            valid, row["applies_to"], row["doc"])) + " |")
    lines += ["", "| preset | settings (beside the defaults) | what it is |", "|---|---|---|"]
    for name, values in PRESETS.items():
        text = ", ".join(f"{k}={value(v)}" for k, v in values.items())
        lines.append(f"| `{name}` | {_cell(text)} | {_cell(DESCRIPTIONS[name])} |")
    return "\n".join(lines) + "\n"


GENERATED_BEGIN = "<!-- generated: slamlens presets --markdown -->\n"
GENERATED_END = "<!-- end generated -->"


def write_doc(path):
    """Replace the text between docs/settings.md's markers with settings_markdown()."""
    text = Path(path).read_text()
    if GENERATED_BEGIN not in text or GENERATED_END not in text:
        raise ValueError(f"{path}: no '{GENERATED_BEGIN.strip()}' ... '{GENERATED_END}' markers to fill")
    head, rest = text.split(GENERATED_BEGIN, 1)
    Path(path).write_text(head + GENERATED_BEGIN + settings_markdown() + GENERATED_END + rest.split(GENERATED_END, 1)[1])


def run(args):
    if args.write_doc:
        write_doc(args.write_doc)
        print(f"wrote {args.write_doc}")
        return 0
    if args.json:
        print(json.dumps(as_json([args.name] if args.name else None, args.overrides), indent=2))
        return 0
    if args.markdown:
        print(settings_markdown(), end="")
        return 0
    if args.name:
        used = resolve(args.name, args.overrides).to_dict()
        print(f"{args.name:<8} {DESCRIPTIONS[args.name]}")
        for key, value in used.items():
            print(f"         {key}={'(does not apply)' if value is None else value}")
        return 0
    for name, values in PRESETS.items():
        print(f"{name:<8} {DESCRIPTIONS[name]}")
        print("         " + (", ".join(f"{k}={v}" for k, v in values.items()) or "(all defaults)"))
    return 0

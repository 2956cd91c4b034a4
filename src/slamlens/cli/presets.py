"""``slamlens presets``: the estimator presets and their settings."""

import json

from slamlens.estimators.presets import DESCRIPTIONS, PRESETS, Settings, as_dict, resolve


def register(subparsers):
    p = subparsers.add_parser("presets", help="list the estimator presets and their settings")
    p.add_argument("name", nargs="?", help="show one preset")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a setting (with NAME)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args):
    names = [args.name] if args.name else list(PRESETS)
    table = {name: as_dict(resolve(name, args.overrides if args.name else ())) for name in names}
    if args.json:
        print(json.dumps(table, indent=2))
        return 0
    defaults = as_dict(Settings())
    for name, settings in table.items():
        print(f"{name:<8} {DESCRIPTIONS[name]}")
        changed = {k: v for k, v in settings.items() if v != defaults[k] or args.name}
        print("         " + (", ".join(f"{k}={v}" for k, v in changed.items()) or "(all defaults)"))
    return 0

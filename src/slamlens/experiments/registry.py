"""The experiments ``slamlens reproduce`` knows, by name; a figure's name runs the experiment that draws it."""

import importlib

# name -> (module, what it reproduces)
EXPERIMENTS = {
    "table1": ("table1", "P1 Table I (+ Fig. 1): nine estimators on replayed EuRoC, ATE"),
    "fig1": ("table1", "P1 Fig. 1: drift vs distance (runs table1)"),
    "table2": ("table2", "P2 Table 2 (+ Figs. 2-4): torus Monte Carlo, NEES over the last 10 s"),
    "fig2": ("table2", "P2 Fig. 2: pose NEES history (runs table2)"),
    "fig3": ("table2", "P2 Fig. 3: RMSE per axis (runs table2)"),
    "fig4": ("table2", "P2 Fig. 4: NEES of RI-FLS variants (runs table2)"),
    "table3": ("table3", "P2 Table 3: FLS variants on replayed EuRoC, mean ATE over 3 runs"),
}
ALL = ("table1", "table2", "table3")


def _module(name):
    return importlib.import_module(f"slamlens.experiments.{EXPERIMENTS[name][0]}")


def visions(name):
    """What experiment ``name`` runs on (``Options.vision``): its module's VISIONS, else simulated observations."""
    return getattr(_module(name), "VISIONS", ("simulated",))


def reproduce(name, options):
    """Run experiment ``name`` ("all" for every table) with ``options``; returns the paths written."""
    names = ALL if name == "all" else (name,)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise ValueError(f"unknown experiment '{unknown[0]}': expected one of {', '.join([*EXPERIMENTS, 'all'])}")
    unable = [n for n in names if options.vision not in visions(n)]
    if unable:
        able = [n for n in EXPERIMENTS if options.vision in visions(n)]
        raise ValueError(f"--vision {options.vision} is implemented for {', '.join(able)} only, not for "
                         f"{', '.join(unable)}")  # fmt: skip
    written = []
    for module in dict.fromkeys(_module(n) for n in names):  # each module once, in order
        written += module.reproduce(options)
    return written

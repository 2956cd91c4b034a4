"""slamlens: visual-inertial back ends as presets of one Gauss-Newton + marginalization engine.

Layers (DESIGN.md Sec. 2): the C++ core (``lie``, ``manifold``, ``models``, ``cost``, ``solve``, ``estimators``)
is reached through the Python modules of the same names; ``io``, ``datasets``, ``sim``, ``frontend``, ``eval``,
``peers``, ``experiments`` and ``cli`` are Python.
"""

__version__ = "0.1.0"

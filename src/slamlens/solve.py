"""Gauss-Newton and marginalization steps (C++ ``cpp/slamlens/solve``), P1 Alg. 3 and Alg. 4.

``Solver().gn_step(problem)`` takes one Gauss-Newton step, ``lm_step`` a Levenberg-Marquardt one, ``solve`` steps
until converged; ``marginalize(problem, ids)`` removes variables and leaves one linear prior on their Markov
blanket; ``covariance(problem, ids)`` recovers their joint covariance. A system that is not positive definite
raises ``RankDeficientError`` (a ``ValueError``) naming the variables.
"""

from slamlens import _core

Solver = _core.solve.Solver
StepResult = _core.solve.StepResult
SolveSummary = _core.solve.SolveSummary
MarginalizationResult = _core.solve.MarginalizationResult
RankDeficientError = _core.solve.RankDeficientError
linearize = _core.solve.linearize

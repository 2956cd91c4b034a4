"""Estimators: the engine's policies (presets) and, once it lands, the engine that runs them.

``reanchor_inverse_depth(problem, [(landmark, old_anchor, new_anchor), ...], T_BC)`` re-expresses inverse-depth
landmarks in another anchor camera, their linear priors included (cpp/slamlens/estimators/landmark_reanchoring.hpp).
"""

from slamlens import _core

reanchor_inverse_depth = _core.estimators.reanchor_inverse_depth

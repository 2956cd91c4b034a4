"""Estimators: the engine's presets (:mod:`.presets`) and the runner that feeds it a stream (:mod:`.runner`).

``reanchor_inverse_depth(problem, [(landmark, old_anchor, new_anchor), ...], T_BC)`` re-expresses inverse-depth
landmarks in another anchor camera, their linear priors included (cpp/slamlens/estimators/landmark_reanchoring.hpp).
"""

from slamlens import _core

reanchor_inverse_depth = _core.estimators.reanchor_inverse_depth

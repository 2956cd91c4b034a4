"""The three GTSAM back ends behind one small interface: ``update(factors, values, stamps, remove)``,
``exists(key)``, ``pose/velocity/bias(key)``, ``joint_covariance(keys)`` and, for smart factors,
``new_factor_slots()`` / ``factor_exists(slot)``.

- ``gtsam-isam2``: ``ISAM2`` keeping every variable (P2's "iSAM2");
- ``gtsam-inc-fls``: ``IncrementalFixedLagSmoother`` (iSAM2 inside; P2's "Inc. FLS");
- ``gtsam-batch-fls``: ``BatchFixedLagSmoother`` (Levenberg-Marquardt on the window, P2's "Batch FLS").
"""

import numpy as np


def _isam2_params(gtsam, settings):
    params = gtsam.ISAM2Params()
    params.setRelinearizeThreshold(settings.relinearize_threshold)
    params.relinearizeSkip = int(settings.relinearize_skip)
    return params


def joint_blocks(joint, keys):
    """The full covariance of ``keys`` in the order given, assembled block by block (``JointMarginal.at``)."""
    return np.block([[joint.at(a, b) for b in keys] for a in keys])


class _Queries:
    """Per-key estimates (cheaper than a full ``calculateEstimate()`` on iSAM2's growing graph)."""

    solver = None

    def pose(self, key):
        return self.solver.calculateEstimatePose3(key)

    def velocity(self, key):
        return self.solver.calculateEstimateVector(key)

    def bias(self, key):
        return self.solver.calculateEstimateConstantBias(key)


class Isam2Backend(_Queries):
    def __init__(self, gtsam, settings):
        self.gtsam = gtsam
        self.solver = gtsam.ISAM2(_isam2_params(gtsam, settings))
        self.result = None

    def update(self, factors, values, stamps, remove=()):
        self.result = self.solver.update(factors, values, list(remove))

    def exists(self, key):
        return self.solver.valueExists(key)

    def new_factor_slots(self):
        return self.result.getNewFactorsIndices()

    def factor_exists(self, slot):
        return True  # iSAM2 keeps every factor (no marginalization)

    def joint_covariance(self, keys):
        return joint_blocks(self.solver.jointMarginalCovariance(list(keys)), keys)


class _FixedLagBackend(_Queries):
    """Both fixed-lag smoothers: ``stamps`` (key -> seconds) tell them which variables left the horizon."""

    alive = frozenset()
    _graph = None

    def update(self, factors, values, stamps, remove=()):
        if self.module is self.gtsam:
            self.solver.update(factors, values, stamps, list(remove))
            self.alive = frozenset(self.solver.timestamps())  # the window's keys after marginalization
        else:  # GTSAM 4.2's wrapper: typed arguments, a timestamp map that cannot be iterated, no per-key queries
            self.solver.update(factors, values, _stamp_map(self.module, stamps), self.gtsam.KeyVector(list(remove)))
            self._estimate = self.solver.calculateEstimate()
            self.alive = frozenset(self._estimate.keys())
        self._graph = None

    _estimate = None  # GTSAM 4.2: the window's estimate after the last update

    def pose(self, key):
        return super().pose(key) if self._estimate is None else self._estimate.atPose3(key)

    def velocity(self, key):
        return super().velocity(key) if self._estimate is None else self._estimate.atVector(key)

    def bias(self, key):
        return super().bias(key) if self._estimate is None else self._estimate.atConstantBias(key)

    def exists(self, key):
        return key in self.alive

    def factor_exists(self, slot):
        """False once marginalization took the factor out (the window's graph, fetched once per update)."""
        if self._graph is None:
            self._graph = self.solver.getFactors()
        return self._graph.exists(slot)


def fixed_lag_smoothers(gtsam):
    """The module holding GTSAM's fixed-lag smoothers: gtsam since 4.3, gtsam_unstable in 4.2 (where
    ``FixedLagSmoother.update`` takes a FixedLagSmootherKeyTimestampMap, not a dict)."""
    if hasattr(gtsam, "IncrementalFixedLagSmoother"):
        return gtsam
    try:
        import gtsam_unstable
    except ImportError as exc:
        raise ValueError("this GTSAM has no fixed-lag smoothers (neither gtsam nor gtsam_unstable holds "
                         "IncrementalFixedLagSmoother)") from exc
    return gtsam_unstable


def _stamp_map(module, stamps):
    out = module.FixedLagSmootherKeyTimestampMap()
    for key, t in stamps.items():
        out.insert((key, t))
    return out


class IncrementalFlsBackend(_FixedLagBackend):
    def __init__(self, gtsam, settings):
        self.gtsam = gtsam
        self.module = fixed_lag_smoothers(gtsam)
        self.solver = self.module.IncrementalFixedLagSmoother(settings.lag_s, _isam2_params(gtsam, settings))

    def new_factor_slots(self):
        return self.solver.getISAM2Result().getNewFactorsIndices()

    def joint_covariance(self, keys):
        isam = self.solver.getISAM2()
        if hasattr(isam, "jointMarginalCovariance"):
            return joint_blocks(isam.jointMarginalCovariance(list(keys)), keys)
        # GTSAM 4.2's wrapper lacks it: the same marginal from iSAM2's graph at its linearization point, where its
        # Bayes tree factorizes it
        marginals = self.gtsam.Marginals(isam.getFactorsUnsafe(), isam.getLinearizationPoint())
        return joint_blocks(marginals.jointMarginalCovariance(list(keys)), keys)


class BatchFlsBackend(_FixedLagBackend):
    def __init__(self, gtsam, settings):
        self.gtsam = gtsam
        self.module = fixed_lag_smoothers(gtsam)
        self.solver = self.module.BatchFixedLagSmoother(settings.lag_s, gtsam.LevenbergMarquardtParams())

    def new_factor_slots(self):
        raise ValueError("gtsam-batch-fls does not report factor slots, so it cannot replace smart factors")

    def joint_covariance(self, keys):
        # The window graph holds the marginalization prior; linearize it at the current estimate.
        if not hasattr(self.solver, "getFactors"):
            raise ValueError("this GTSAM's BatchFixedLagSmoother does not expose its window graph (getFactors, "
                             "GTSAM >= 4.3), so its marginal covariance cannot be queried")
        marginals = self.gtsam.Marginals(self.solver.getFactors(), self.solver.calculateEstimate())
        return joint_blocks(marginals.jointMarginalCovariance(list(keys)), keys)


BACKENDS = {"gtsam-isam2": Isam2Backend, "gtsam-inc-fls": IncrementalFlsBackend, "gtsam-batch-fls": BatchFlsBackend}


def make_backend(gtsam, name, settings):
    if name not in BACKENDS:
        raise ValueError(f"unknown GTSAM peer '{name}'; expected one of {', '.join(BACKENDS)}")
    return BACKENDS[name](gtsam, settings)


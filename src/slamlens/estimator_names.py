"""The one registry of estimator names: the GTSAM peers (``slamlens.peers``) are listed here; every other name
is a preset of slamlens' engine (``slamlens.estimators.presets.PRESETS``, which refuses an unknown one). The CLI,
the experiments and the peers ask here, nowhere else."""

# P2 "Estimator Setup": Inc. FLS and Batch FLS with a 1 s horizon; iSAM2 keeps every variable.
PEERS = ("gtsam-isam2", "gtsam-inc-fls", "gtsam-batch-fls")


def is_peer(name):
    return name in PEERS

"""GTSAM peers fed the same measurement stream as slamlens' estimators (P2 "Estimator Setup"):
``gtsam-isam2`` (ISAM2), ``gtsam-inc-fls`` (IncrementalFixedLagSmoother), ``gtsam-batch-fls``
(BatchFixedLagSmoother). GTSAM is imported only when a peer runs (optional extra ``slamlens[peers]``).

``run_peer(name, stream_dir, out_dir, settings=None) -> PeerResult`` is the entry point ``slamlens run``
dispatches ``--estimator gtsam-*`` to;
``run_peer_spec(spec, run_dir)`` is the same for the experiment runner's ``run_fn``.
"""

from slamlens.peers.gtsam_import import PeerUnavailableError
from slamlens.peers.run import PeerResult, run_peer, run_peer_spec
from slamlens.peers.settings import PEER_NAMES, PeerSettings

__all__ = ["PEER_NAMES", "PeerResult", "PeerSettings", "PeerUnavailableError", "run_peer", "run_peer_spec"]

"""GTSAM peers fed the same measurement stream as slamlens' estimators (issue 7, P2 "Estimator Setup"):
``gtsam-isam2`` (ISAM2), ``gtsam-inc-fls`` (IncrementalFixedLagSmoother), ``gtsam-batch-fls``
(BatchFixedLagSmoother). GTSAM is imported only when a peer runs (optional extra ``slamlens[peers]``).

``run_peer(name, stream_dir, out_dir, settings=None) -> PeerResult`` is the entry point ``slamlens run``
dispatches ``--estimator gtsam-*`` to.
"""

from slamlens.peers.gtsam_import import PeerUnavailableError
from slamlens.peers.run import PeerResult, run_peer
from slamlens.peers.settings import PEER_NAMES, PeerSettings

__all__ = ["PEER_NAMES", "PeerResult", "PeerSettings", "PeerUnavailableError", "run_peer"]

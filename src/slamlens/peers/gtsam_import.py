"""GTSAM is an optional dependency (the ``peers`` extra): import it only when a peer runs."""


class PeerUnavailableError(RuntimeError):
    """The GTSAM peers were asked for but the ``gtsam`` package is not installed."""


def require_gtsam():
    """The ``gtsam`` module, or PeerUnavailableError saying how to install it."""
    try:
        import gtsam
    except ImportError as exc:
        raise PeerUnavailableError(
            "the GTSAM peers need the 'gtsam' package: pip install 'slamlens[peers]' (or pip install gtsam)"
        ) from exc
    return gtsam

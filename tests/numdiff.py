"""Central finite differences shared by the tests."""

import numpy as np


def central_jacobian(f, x, eps=1e-6):
    """d f / d x at x for a vector function f of a vector x."""
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(f(x))
    J = np.zeros((f0.size, x.size))
    for k in range(x.size):
        d = np.zeros_like(x)
        d[k] = eps
        J[:, k] = (np.asarray(f(x + d)).ravel() - np.asarray(f(x - d)).ravel()) / (2 * eps)
    return J

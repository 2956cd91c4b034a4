"""Test-side reference of P1's planar EKF-SLAM models (App. C2), written independently of the C++ code:
unicycle dynamics g and G = dg/dx, point observation h with its Jacobians, inverse observation map l with L_x, L_z.
Used by the Thm 5.1-5.6 equivalence tests as the *standard* filters' models."""

import numpy as np


def wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


def rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def g(x, v, omega, dt):
    """Euler step of x' = v cos(theta), y' = v sin(theta), theta' = omega."""
    return np.array([x[0] + v * dt * np.cos(x[2]), x[1] + v * dt * np.sin(x[2]), x[2] + omega * dt])


def G(x, v, omega, dt):
    out = np.eye(3)
    out[0, 2] = -v * dt * np.sin(x[2])
    out[1, 2] = v * dt * np.cos(x[2])
    return out


def h(x, f, frame):
    d = np.asarray(f) - x[:2]
    return d if frame == "world" else rot(x[2]).T @ d


def H(x, f, frame):
    """(H_x 2x3, H_f 2x2) of h."""
    if frame == "world":
        return np.hstack([-np.eye(2), np.zeros((2, 1))]), np.eye(2)
    c, s = np.cos(x[2]), np.sin(x[2])
    d = np.asarray(f) - x[:2]
    dRt = np.array([[-s, c], [-c, -s]])
    return np.hstack([-rot(x[2]).T, (dRt @ d)[:, None]]), rot(x[2]).T


def ell(x, z, frame):
    """Inverse observation map: h(x, ell(x, z)) = z."""
    return x[:2] + (np.asarray(z) if frame == "world" else rot(x[2]) @ z)


def L(x, z, frame):
    """(L_x 2x3, L_z 2x2) of ell."""
    if frame == "world":
        return np.hstack([np.eye(2), np.zeros((2, 1))]), np.eye(2)
    c, s = np.cos(x[2]), np.sin(x[2])
    dR = np.array([[-s, -c], [c, -s]])
    return np.hstack([np.eye(2), (dR @ z)[:, None]]), rot(x[2])


def sqrt_information(cov):
    """Upper-triangular S with S^T S = cov^{-1} (whitening of P1 eq. 3)."""
    return np.linalg.cholesky(np.linalg.inv(cov)).T


def random_spd(rng, n, scale=1.0):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T / n + 0.5 * np.eye(n))

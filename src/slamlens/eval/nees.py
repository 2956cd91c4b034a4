"""Consistency over Monte Carlo runs: NEES (P2 eq. 26) with its chi-square band, and RMSE (P2 eq. 27).

For n_s runs, the NEES of a component X with d degrees of freedom at epoch t is
``eps_X(t) = 1/n_s sum_i dX_i(t)^T Sigma_X,i(t)^-1 dX_i(t)``. For a consistent estimator each term is
chi-square with d dof, so ``n_s eps_X`` is chi-square with ``n_s d`` dof and the two-sided 95 % band for
``eps_X`` is ``[chi2_{0.025}(n_s d), chi2_{0.975}(n_s d)] / n_s`` (Bar-Shalom, Li and Kirubarajan 2004,
Sec. 5.4.2). RMSE: ``r_X(t) = sqrt(1/n_s sum_i |dX_i(t)|^2)``.
"""

import numpy as np


def nees_band(dof, runs, confidence=0.95):
    """Two-sided ``confidence`` interval of the run-averaged NEES of a ``dof``-dimensional consistent error."""
    if runs < 1 or dof < 1 or not 0 < confidence < 1:
        raise ValueError(f"NEES band needs runs >= 1, dof >= 1 and 0 < confidence < 1, got {runs}, {dof}, {confidence}")
    from scipy.stats import chi2  # imported here: scipy.stats takes ~1 s to import, only the band needs it

    alpha = 1.0 - confidence
    low, high = chi2.ppf([alpha / 2, 1 - alpha / 2], dof * runs) / runs
    return float(low), float(high)


def nees(errors, covariances, indices):
    """(N,) NEES ``e^T P^-1 e`` of the error components ``indices`` at each epoch.

    ``errors`` (N, 15) and ``covariances`` (N, 15, 15); a singular covariance block raises ValueError naming
    the epoch rather than returning inf or NaN.
    """
    idx = np.asarray(indices)
    e = errors[:, idx]
    P = covariances[:, idx[:, None], idx[None, :]]
    try:
        L = np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        bad = [k for k in range(P.shape[0]) if np.any(np.linalg.eigvalsh(P[k]) <= 0)]
        raise ValueError(f"covariance block {list(idx)} is not positive definite at epoch index {bad[0]}") from None
    y = np.linalg.solve(L, e[..., None])[..., 0]  # L y = e, so e^T P^-1 e = |y|^2
    return np.sum(y * y, axis=1)


def average_nees(errors_per_run, covariances_per_run, indices):
    """P2 eq. 26: (N,) NEES averaged over runs; inputs are (n_s, N, 15) and (n_s, N, 15, 15)."""
    values = [nees(e, P, indices) for e, P in zip(errors_per_run, covariances_per_run)]
    return np.mean(values, axis=0)


def rmse_over_runs(errors_per_run, indices):
    """P2 eq. 27: (N,) RMSE over runs of the error components ``indices``; input (n_s, N, 15)."""
    e = np.asarray(errors_per_run)[:, :, np.asarray(indices)]
    return np.sqrt(np.mean(np.sum(e * e, axis=2), axis=0))


def rmse_per_axis(errors_per_run, indices):
    """(N, len(indices)) RMSE over runs of each error component separately (P2 Fig. 3 draws these)."""
    e = np.asarray(errors_per_run)[:, :, np.asarray(indices)]
    return np.sqrt(np.mean(e * e, axis=0))


def average_last(t, values, seconds=10.0):
    """Mean of ``values`` over the epochs within the last ``seconds`` of ``t`` (P2 Table 2 uses 10 s)."""
    t = np.asarray(t, dtype=float)
    keep = t >= t[-1] - seconds
    return float(np.mean(np.asarray(values)[keep]))

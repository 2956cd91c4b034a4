"""Brute-force Hamming matching of binary descriptors (BRISK: 64 bytes = 512 bits), mutual best only."""

import numpy as np

NO_MATCH = np.iinfo(np.int32).max


def hamming_matrix(desc_a, desc_b):
    """All-pairs Hamming distances (Na x Nb int32).

    With bit vectors a, b: ``|a xor b| = |a| + |b| - 2 a.b``, one float32 matrix product (exact: counts < 2^24)."""
    if desc_a is None or desc_b is None or len(desc_a) == 0 or len(desc_b) == 0:
        return np.empty((0 if desc_a is None else len(desc_a), 0 if desc_b is None else len(desc_b)), np.int32)
    bits_a = np.unpackbits(np.asarray(desc_a, dtype=np.uint8), axis=1).astype(np.float32)
    bits_b = np.unpackbits(np.asarray(desc_b, dtype=np.uint8), axis=1).astype(np.float32)
    dist = bits_a.sum(axis=1)[:, None] + bits_b.sum(axis=1)[None, :] - 2.0 * (bits_a @ bits_b.T)
    return np.rint(dist).astype(np.int32)


def mutual_best(dist, max_distance, allowed=None):
    """Index pairs ``(i, j)`` where j is i's nearest and i is j's nearest, both within ``max_distance``.

    ``allowed`` (Na x Nb bool) excludes pairs before the search (e.g. a search radius)."""
    if dist.size == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    d = dist if allowed is None else np.where(allowed, dist, NO_MATCH)
    best_b = np.argmin(d, axis=1)
    best_a = np.argmin(d, axis=0)
    i = np.arange(d.shape[0])
    mutual = (best_a[best_b] == i) & (d[i, best_b] <= max_distance)
    return i[mutual], best_b[mutual]

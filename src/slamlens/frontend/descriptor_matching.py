"""Hamming matching of binary descriptors (BRISK: 64 bytes = 512 bits), mutual best only.

Two search regimes, one result (each descriptor's nearest neighbour in both directions, kept when each is the
other's nearest and their distance is small enough):
- dense: OpenCV's brute-force search (``cv2.batchDistance``, BFMatcher's core: popcount over 64-bit words)
  computes every distance, then applies the optional permission mask; right when most pairs are allowed (frame to
  frame within a 120 px radius);
- sparse: given the candidate pairs (:func:`window_pairs`, e.g. stereo keypoints within a few pixels of each
  other's rectified row, about 3% of all pairs), only their distances are computed (XOR and popcount, numpy) and
  the nearest of each descriptor is one unbuffered minimum per index; no Python loop per descriptor.
"""

import cv2
import numpy as np

_INDEX_BITS = 32  # packed key of the sparse search: distance * 2^32 + index
_NONE = np.iinfo(np.int64).max


def window_pairs(keys_a, keys_b, radius):
    """All index pairs ``(i, j)`` with ``|keys_a[i] - keys_b[j]| <= radius`` (1-D keys), via a sort of ``keys_b``."""
    keys_a, keys_b = np.asarray(keys_a, dtype=float), np.asarray(keys_b, dtype=float)
    order = np.argsort(keys_b, kind="stable")
    sorted_b = keys_b[order]
    lo = np.searchsorted(sorted_b, keys_a - radius, side="left")
    hi = np.searchsorted(sorted_b, keys_a + radius, side="right")
    counts = np.maximum(hi - lo, 0)
    i = np.repeat(np.arange(keys_a.size, dtype=np.int64), counts)
    starts = np.repeat(lo - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts).astype(np.int64)
    j = order[np.arange(i.size, dtype=np.int64) + starts]
    return i, j.astype(np.int64)


def _dense_nearest(desc_a, desc_b, mask):
    # batchDistance is the search BFMatcher.match runs (same distances, same ties), minus the DMatch objects.
    masked = {} if mask is None else {"mask": mask}
    distance, nearest = cv2.batchDistance(desc_a, desc_b, cv2.CV_32S, normType=cv2.NORM_HAMMING, K=1, **masked)
    nearest = nearest.ravel().astype(np.int64)
    found = nearest >= 0
    return np.where(found, nearest, -1), np.where(found, distance.ravel().astype(float), np.inf)


def _sparse_nearest(owner, other, distance, size):
    """Per owner index (0..size-1), the ``other`` index of its smallest distance (ties: smallest ``other``) and
    that distance; -1 / inf where it has no candidate."""
    key = np.full(size, _NONE, dtype=np.int64)
    np.minimum.at(key, owner, (distance << _INDEX_BITS) | other)
    found = key != _NONE
    return (np.where(found, key & ((1 << _INDEX_BITS) - 1), -1),
            np.where(found, (key >> _INDEX_BITS).astype(float), np.inf))  # fmt: skip


def hamming(desc_a, desc_b, i, j):
    """Bit distances of the descriptor pairs ``(desc_a[i], desc_b[j])``."""
    a = np.ascontiguousarray(desc_a).view(np.uint64)
    b = np.ascontiguousarray(desc_b).view(np.uint64)
    return np.bitwise_count(a[i] ^ b[j]).sum(axis=1, dtype=np.int64)


def mutual_best(desc_a, desc_b, max_distance, allowed=None, pairs=None):
    """Index pairs ``(i, j)``: descriptor ``b[j]`` is ``a[i]``'s nearest and ``a[i]`` is ``b[j]``'s, within
    ``max_distance`` bits. The search is restricted either by ``allowed`` (Na x Nb bool, dense search) or by
    ``pairs`` (the candidate index arrays ``(i, j)``, sparse search); neither: all pairs."""
    empty = np.empty(0, dtype=np.int64)
    if desc_a is None or desc_b is None or len(desc_a) == 0 or len(desc_b) == 0:
        return empty, empty
    if pairs is not None:
        i, j = (np.asarray(x, dtype=np.int64) for x in pairs)
        distance = hamming(desc_a, desc_b, i, j)
        best_b, dist = _sparse_nearest(i, j, distance, len(desc_a))
        best_a, _ = _sparse_nearest(j, i, distance, len(desc_b))
    else:
        mask = None if allowed is None else np.ascontiguousarray(allowed, dtype=np.uint8)
        best_b, dist = _dense_nearest(desc_a, desc_b, mask)
        best_a, _ = _dense_nearest(desc_b, desc_a, None if mask is None else np.ascontiguousarray(mask.T))
    a = np.flatnonzero(best_b >= 0)
    keep = (best_a[best_b[a]] == a) & (dist[a] <= max_distance)
    return a[keep], best_b[a[keep]]

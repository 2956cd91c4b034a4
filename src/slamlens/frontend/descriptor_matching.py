"""Brute-force Hamming matching of binary descriptors (BRISK: 64 bytes = 512 bits), mutual best only.

OpenCV's ``BFMatcher`` (popcount over 64-bit words, optional permission mask) finds each descriptor's nearest
neighbour in both directions; a pair is kept when each is the other's nearest and their distance is small
enough. Two batched calls per image pair, no distance matrix in Python.
"""

import cv2
import numpy as np

_MATCHER = cv2.BFMatcher(cv2.NORM_HAMMING)


def _nearest(desc_a, desc_b, mask):
    matches = _MATCHER.match(desc_a, desc_b, mask) if mask is not None else _MATCHER.match(desc_a, desc_b)
    nearest = np.full(len(desc_a), -1, dtype=np.int64)
    distance = np.full(len(desc_a), np.inf)
    if matches:
        query = np.fromiter((m.queryIdx for m in matches), np.int64, len(matches))
        nearest[query] = np.fromiter((m.trainIdx for m in matches), np.int64, len(matches))
        distance[query] = np.fromiter((m.distance for m in matches), float, len(matches))
    return nearest, distance


def mutual_best(desc_a, desc_b, max_distance, allowed=None):
    """Index pairs ``(i, j)``: descriptor ``b[j]`` is ``a[i]``'s nearest and ``a[i]`` is ``b[j]``'s, within
    ``max_distance`` bits. ``allowed`` (Na x Nb bool) excludes pairs before the search (e.g. a search radius)."""
    empty = np.empty(0, dtype=np.int64)
    if desc_a is None or desc_b is None or len(desc_a) == 0 or len(desc_b) == 0:
        return empty, empty
    mask = None if allowed is None else np.ascontiguousarray(allowed, dtype=np.uint8)
    best_b, dist = _nearest(desc_a, desc_b, mask)
    best_a, _ = _nearest(desc_b, desc_a, None if mask is None else np.ascontiguousarray(mask.T))
    i = np.flatnonzero(best_b >= 0)
    keep = (best_a[best_b[i]] == i) & (dist[i] <= max_distance)
    return i[keep], best_b[i[keep]]

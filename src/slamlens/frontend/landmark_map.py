"""Landmarks and the frames that see them, looked up both ways (P1 Appendix D2, last paragraph)."""

import numpy as np


class LandmarkMap:
    """World positions of landmarks (current estimates) and the two-way landmark <-> frame index."""

    def __init__(self):
        self.positions = {}  # landmark id -> (3,) point in W
        self._frames_of = {}  # landmark id -> list of frame indices
        self._landmarks_in = {}  # frame index -> (N,) landmark ids
        self.next_id = 0

    def __len__(self):
        return len(self.positions)

    def create(self, points_W):
        """New landmarks at ``points_W`` (N x 3); returns their ids."""
        points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
        ids = np.arange(self.next_id, self.next_id + points_W.shape[0], dtype=np.int64)
        self.next_id += points_W.shape[0]
        for i, p in zip(ids, points_W):
            self.positions[int(i)] = p.copy()
            self._frames_of[int(i)] = []
        return ids

    def observe(self, frame, ids):
        """Record that ``frame`` sees landmarks ``ids``."""
        ids = np.asarray(ids, dtype=np.int64)
        self._landmarks_in[int(frame)] = ids.copy()
        for i in ids:
            self._frames_of[int(i)].append(int(frame))

    def frames_seeing(self, landmark):
        return list(self._frames_of[int(landmark)])

    def landmarks_seen_in(self, frame):
        return self._landmarks_in.get(int(frame), np.empty(0, dtype=np.int64)).copy()

    def positions_of(self, ids):
        return np.array([self.positions[int(i)] for i in ids], dtype=float).reshape(-1, 3)

    def set_positions(self, ids, points_W):
        """Replace estimates, e.g. by the back end's refined landmarks."""
        for i, p in zip(np.asarray(ids).reshape(-1), np.asarray(points_W, dtype=float).reshape(-1, 3)):
            if int(i) not in self.positions:
                raise KeyError(f"landmark {int(i)} does not exist")
            self.positions[int(i)] = p.copy()

    def track_lengths(self):
        """Number of frames each landmark was seen in, as an array over all landmarks."""
        return np.array([len(f) for f in self._frames_of.values()], dtype=int)

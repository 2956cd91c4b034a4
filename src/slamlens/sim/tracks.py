"""A simulated front end: turns "which landmarks are visible" into feature tracks, like a tracker would.

P2 (Simulation Setup): observations are associated between consecutive frames and between the current frame
and a selected earlier reference frame. Per frame:

1. continue: each landmark tracked in the previous frame and still visible stays tracked with probability
   ``1 - p_loss`` (tracks end by leaving the view or by loss);
2. re-associate: a visible landmark observed in the reference frame whose track was lost since is matched to the
   reference again with probability ``p_reassociate`` and keeps its old track id;
3. detect: if fewer than ``target`` are tracked, new tracks start on randomly chosen visible landmarks not
   tracked now; each gets a fresh track id (a re-detected point is a new track, as in a real front end);
4. every ``reference_every`` frames the current frame becomes the reference frame.

Track ids are what the stream calls landmark ids; :attr:`track_point` maps each to the true point.
"""

import numpy as np


class TrackSimulator:
    def __init__(self, rng, target=40, p_loss=0.17, reference_every=5, p_reassociate=0.5):
        self.rng = rng
        self.target = target
        self.p_loss = p_loss
        self.reference_every = reference_every
        self.p_reassociate = p_reassociate
        self.active = {}  # point index -> track id (tracked in the previous frame)
        self.reference = {}  # point index -> track id in the reference frame
        self.track_point = []  # track id -> point index
        self.frames = 0

    def step(self, visible):
        """``visible``: indices of visible points. Returns (track_ids, point_indices) of this frame's observations."""
        visible = np.asarray(visible, dtype=np.int64)
        visible_set = set(visible.tolist())
        current = {}
        for point, track in self.active.items():
            if point in visible_set and self.rng.random() >= self.p_loss:
                current[point] = track
        for point, track in self.reference.items():
            if point in visible_set and point not in current and track not in current.values():
                if self.rng.random() < self.p_reassociate:
                    current[point] = track
        if len(current) < self.target:
            candidates = visible[[p not in current for p in visible.tolist()]] if visible.size else visible
            chosen = self.rng.permutation(candidates)[: self.target - len(current)]
            for point in chosen.tolist():
                current[point] = len(self.track_point)
                self.track_point.append(point)
        if self.frames % self.reference_every == 0:
            self.reference = dict(current)
        self.frames += 1
        self.active = current
        points = np.fromiter(current.keys(), dtype=np.int64, count=len(current))
        tracks = np.fromiter(current.values(), dtype=np.int64, count=len(current))
        order = np.argsort(tracks)
        return tracks[order], points[order]

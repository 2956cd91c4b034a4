"""Landmarks as variables: ``Point3`` keys ``l_n`` with one ``GenericProjectionFactorCal3_S2`` per observation,
inserted through :class:`slamlens.peers.tracks.TrackGate` (track length, parallax, depth, reprojection)."""

from slamlens.peers.tracks import Track


class LandmarkModel:
    """What both landmark models share: ``observe(lid, observations, poses, graph, values, stamps)`` per
    observed landmark, ``forget(poses)``, ``removals()`` before and ``after_update()`` after each update.
    ``keys(k)`` is the pose key of frame k; ``poses`` the adapter's cache of recent pose estimates."""

    def __init__(self, gtsam, keys, noise, backend):
        self.g = gtsam
        self.X = keys
        self.noise = noise
        self.backend = backend
        self.tracks = {}  # landmark id -> its track
        # The tracks not (or no longer) in the graph, the only ones ``forget`` looks at: ``tracks`` keeps every
        # landmark ever seen, so scanning it each frame would grow with the run.
        self.waiting = {}
        self.num_landmarks = 0
        self.num_factors = 0

    def removals(self):
        """Slots of factors to remove in this frame's update (none unless factors are replaced)."""
        return []

    def after_update(self):
        pass

    def _mark(self, lid, track, waiting):
        """Keep ``waiting`` in step with whether track ``lid`` is outside the graph."""
        if waiting:
            self.waiting[lid] = track
        else:
            self.waiting.pop(lid, None)


class ProjectionLandmarks(LandmarkModel):
    """Point3 landmarks behind the insertion gate, one projection factor per observation."""

    def __init__(self, gtsam, keys, K, body_P_cam, noise, gate, backend):
        super().__init__(gtsam, keys, noise, backend)
        self.K = K
        self.body_P_cam = body_P_cam
        self.gate = gate

    def observe(self, lid, observations, poses, graph, values, stamps):
        """Add this frame's observations of landmark ``lid`` (inserting it if its track passes the gate)."""
        track = self.tracks.setdefault(lid, Track())
        if track.key is not None and not self.backend.exists(track.key):
            track.key, track.pending = None, []  # a fixed-lag smoother marginalized it: start over
        if track.key is None:
            track.pending.extend(observations)
            self._try_insert(track, poses, graph, values)
        else:
            self._add(graph, track.key, observations)
        if track.key is not None:
            stamps[track.key] = observations[0].t  # a fixed-lag smoother keeps a landmark while it is observed
        self._mark(lid, track, track.key is None)

    def _try_insert(self, track, poses, graph, values):
        alive = {ob.frame: poses[ob.frame] for ob in track.pending if ob.frame in poses}
        point = self.gate.try_point(track.pending, alive)
        if point is None:
            return
        track.key = self.g.symbol("l", self.num_landmarks)
        self.num_landmarks += 1
        values.insert(track.key, self.g.Point3(*point))
        self._add(graph, track.key, [ob for ob in track.pending if ob.frame in alive])
        track.pending = []

    def _add(self, graph, key, observations):
        for ob in observations:
            graph.add(self.g.GenericProjectionFactorCal3_S2(ob.uv, self.noise, self.X(ob.frame), key, self.K[ob.camera],
                                                            self.body_P_cam[ob.camera]))  # fmt: skip
        self.num_factors += len(observations)

    def forget(self, poses):
        """Drop buffered observations on frames no longer cached, and tracks left with none."""
        for lid, track in list(self.waiting.items()):
            track.pending = [ob for ob in track.pending if ob.frame in poses]
            if not track.pending:
                del self.tracks[lid], self.waiting[lid]

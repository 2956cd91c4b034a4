"""Landmarks eliminated inside the factor: one ``SmartProjectionRigFactorPinholePoseCal3_S2`` per landmark
(Forster et al. 2017's smart factors, P2 "RI-FLS variants" and its EuRoC runs), over a camera rig of the
stream's cameras (mono or stereo).

A smart factor's observations cannot be appended inside the smoother, so each frame the factor of every
observed landmark is replaced: the new version (all its observations) is added and the old one removed by its
factor slot (``removeFactorIndices`` of ``ISAM2.update``, ``factorsToRemove`` of the fixed-lag smoother). When a
fixed-lag smoother marginalizes a pose, it also marginalizes every factor on it, smart factors included (their
information goes into the marginal); such a landmark starts over with its next observation. Degenerate tracks
give a zero factor (``ZERO_ON_DEGENERACY``) instead of an indeterminant system.
"""

from dataclasses import dataclass, field

from slamlens.peers.landmarks import LandmarkModel


@dataclass
class SmartTrack:
    observations: list = field(default_factory=list)  # Observation objects in the current factor
    slot: int | None = None  # the factor's index in the smoother
    position: int | None = None  # its position in this frame's new-factor graph, until the slot is known


class SmartLandmarks(LandmarkModel):
    """One smart factor per landmark, replaced whenever the landmark is observed again."""

    def __init__(self, gtsam, keys, K, body_P_cam, noise, settings, backend):
        super().__init__(gtsam, keys, noise, backend)
        self.min_track_length = max(2, settings.min_track_length)
        self.rig = gtsam.CameraSetPinholePoseCal3_S2()
        for k, body_P in zip(K, body_P_cam):
            self.rig.push_back(gtsam.PinholePoseCal3_S2(body_P, k))
        params = gtsam.SmartProjectionParams()
        params.setDegeneracyMode(gtsam.DegeneracyMode.ZERO_ON_DEGENERACY)
        params.setLandmarkDistanceThreshold(settings.max_depth_m)
        params.setDynamicOutlierRejectionThreshold(settings.max_reprojection_px)
        self.params = params
        self._remove = []
        self._placed = []

    def observe(self, lid, observations, poses, graph, values, stamps):
        track = self.tracks.setdefault(lid, SmartTrack())
        if track.slot is not None and not self.backend.factor_exists(track.slot):
            track.observations, track.slot = [], None  # marginalized with an old pose: start over
        self._mark(lid, track, track.slot is None)
        kept = [ob for ob in track.observations if ob.frame in poses or self.backend.exists(self.X(ob.frame))]
        track.observations = kept + list(observations)
        if len({ob.frame for ob in track.observations}) < self.min_track_length:
            return
        factor = self.g.SmartProjectionRigFactorPinholePoseCal3_S2(self.noise, self.rig, self.params)
        for ob in track.observations:
            factor.add(ob.uv, self.X(ob.frame), ob.camera)
        if track.slot is None:
            self.num_landmarks += 1
        else:
            self._remove.append(track.slot)
        track.position = graph.size()
        graph.add(factor)
        self._placed.append((lid, track))
        self.num_factors += 1

    def removals(self):
        """Slots of the factors this frame's new versions replace (taken once per frame)."""
        removed, self._remove = self._remove, []
        return removed

    def after_update(self):
        """Record the slots the smoother gave this frame's new factors."""
        slots = self.backend.new_factor_slots()
        for lid, track in self._placed:
            track.slot, track.position = int(slots[track.position]), None
            self._mark(lid, track, False)
        self._placed = []

    def forget(self, poses):
        """Drop landmarks that hold no factor and whose every observation is on a frame no longer cached."""
        for lid, track in list(self.waiting.items()):
            track.observations = [ob for ob in track.observations if ob.frame in poses]
            if not track.observations:
                del self.tracks[lid], self.waiting[lid]

"""Builds, frame by frame, the GTSAM factors and initial values that a peer's ``update()`` receives.

One key set per frame k: Pose3 ``x_k`` (T_WB), velocity ``v_k``, ConstantBias ``b_k``. Frame 0 gets priors from
the initial state; frame k > 0 gets a ``CombinedImuFactor`` from the preintegrated samples since frame k-1
(predicted from the previous estimate, which is also the initial value of the new state). Observations are
undistorted (``Camera.unproject``, then the ideal K) and go to the landmark model chosen by
``settings.landmarks``: ``"projection"`` (:mod:`slamlens.peers.landmarks`: Point3 variables behind the
insertion gate, a ``GenericProjectionFactorCal3_S2`` per observation with the camera's T_BC as body_P_sensor, so
the right camera of a stereo rig is simply a second factor) or ``"smart"`` (:mod:`slamlens.peers.smart`).
"""

import numpy as np

from slamlens import lie
from slamlens.peers.covariance import covariance_to_gtsam
from slamlens.peers.imu import ImuIntervals, combined_params
from slamlens.peers.landmarks import ProjectionLandmarks
from slamlens.peers.settings import nonzero
from slamlens.peers.smart import SmartLandmarks
from slamlens.peers.tracks import Observation, TrackGate


def pose3(gtsam, R, p):
    return gtsam.Pose3(gtsam.Rot3(np.asarray(R, dtype=float)), np.asarray(p, dtype=float))


class FrameFactors:
    """Holds the adapter's state between frames (tracks, pose cache, IMU carry) and builds each frame's update."""

    def __init__(self, gtsam, calibration, settings, prior, backend):
        self.g = gtsam
        self.s = settings
        self.prior = prior
        self.backend = backend
        self.imu = ImuIntervals(gtsam, combined_params(gtsam, calibration, settings))
        self.cameras = [c.camera() for c in calibration.cameras]
        self.K = [gtsam.Cal3_S2(c.intrinsics[0], c.intrinsics[1], 0.0, c.intrinsics[2], c.intrinsics[3])
                  for c in calibration.cameras]  # fmt: skip
        self.body_P_cam = [pose3(gtsam, c.T_BC[:3, :3], c.T_BC[:3, 3]) for c in calibration.cameras]
        sigma = float(nonzero(calibration.pixel_sigma, settings.pixel_sigma_if_zero))
        noise = gtsam.noiseModel.Isotropic.Sigma(2, sigma)
        if settings.huber_px > 0:
            noise = gtsam.noiseModel.Robust.Create(gtsam.noiseModel.mEstimator.Huber.Create(settings.huber_px), noise)
        if settings.landmarks == "smart":
            self.landmarks = SmartLandmarks(gtsam, self.X, self.K, self.body_P_cam, noise, settings, backend)
        else:
            cams = calibration.cameras
            gate = TrackGate([c.T_BC for c in cams], [c.intrinsics[:2] for c in cams], settings)
            self.landmarks = ProjectionLandmarks(gtsam, self.X, self.K, self.body_P_cam, noise, gate, backend)
        self.poses = {}  # frame index -> (R_WB, p_WB): latest estimates of recent frames (for triangulation)
        self.frame_t = {}  # frame index -> seconds
        self.previous = None  # (index, t_ns) of the previous frame
        self.newest = None  # (Pose3, velocity, ConstantBias) of the previous frame right after its update

    # -- keys -------------------------------------------------------------------------------------------------
    def X(self, k):
        return self.g.symbol("x", k)

    def V(self, k):
        return self.g.symbol("v", k)

    def B(self, k):
        return self.g.symbol("b", k)

    def nav_keys(self, k):
        return [self.X(k), self.V(k), self.B(k)]

    # -- one frame --------------------------------------------------------------------------------------------
    def build(self, frame):
        """``(factors, values, stamps, remove)`` for ``frame``: the new state, its IMU factor or priors, the
        landmarks' factors, and the slots of factors they replace."""
        g = self.g
        graph, values, stamps = g.NonlinearFactorGraph(), g.Values(), {}
        k = frame.index
        if self.previous is None:
            pose, velocity, bias = self._add_priors(graph)
            self.imu.remember(frame.imu)
        else:
            pose, velocity, bias = self._add_imu(graph, frame)
        values.insert(self.X(k), pose)
        values.insert(self.V(k), velocity)
        values.insert(self.B(k), bias)
        for key in self.nav_keys(k):
            stamps[key] = frame.t
        self.frame_t[k] = frame.t
        self.poses[k] = (pose.rotation().matrix(), pose.translation())
        self._add_observations(frame, graph, values, stamps)
        self.previous = (k, frame.t_ns)
        return graph, values, stamps, self.landmarks.removals()

    def _add_priors(self, graph):
        g, prior = self.g, self.prior
        R = lie.quat_to_rot(prior.q_wxyz)
        P = covariance_to_gtsam(prior.covariance, R)  # (omega, rho, v, b_a, b_g)
        pose = pose3(g, R, prior.p)
        velocity = np.asarray(prior.v, dtype=float)
        bias = g.imuBias.ConstantBias(np.asarray(prior.b_a, dtype=float), np.asarray(prior.b_g, dtype=float))
        graph.add(g.PriorFactorPose3(self.X(0), pose, g.noiseModel.Gaussian.Covariance(P[:6, :6])))
        graph.add(g.PriorFactorVector(self.V(0), velocity, g.noiseModel.Gaussian.Covariance(P[6:9, 6:9])))
        graph.add(g.PriorFactorConstantBias(self.B(0), bias, g.noiseModel.Gaussian.Covariance(P[9:, 9:])))
        return pose, velocity, bias

    def _add_imu(self, graph, frame):
        g = self.g
        i, t_prev_ns = self.previous
        pose_i, velocity_i, bias_i = self.newest  # no update since frame i's: its estimate is still current
        pim = self.imu.integrate(frame.imu, t_prev_ns, frame.t_ns, bias_i)
        if pim is None:
            raise ValueError("no IMU sample before this frame: the IMU factor cannot be built")
        graph.add(g.CombinedImuFactor(self.X(i), self.V(i), self.X(frame.index), self.V(frame.index), self.B(i),
                                      self.B(frame.index), pim))  # fmt: skip
        predicted = pim.predict(g.NavState(pose_i, velocity_i), bias_i)
        return predicted.pose(), predicted.velocity(), bias_i

    def _observations(self, frame, camera, uv):
        """Observation objects of one camera's pixels (rows of NaN are skipped)."""
        rows = np.flatnonzero(np.isfinite(uv[:, 0]))
        if rows.size == 0:
            return {}
        xy = self.cameras[camera].unproject(uv[rows])[:, :2]
        fx, fy, cx, cy = self.K[camera].fx(), self.K[camera].fy(), self.K[camera].px(), self.K[camera].py()
        ideal = np.column_stack([fx * xy[:, 0] + cx, fy * xy[:, 1] + cy])
        return {int(r): Observation(frame.index, frame.t, camera, ideal[n], np.array([xy[n, 0], xy[n, 1], 1.0]))
                for n, r in enumerate(rows)}  # fmt: skip

    def _add_observations(self, frame, graph, values, stamps):
        per_camera = [self._observations(frame, c, frame.uv[:, c]) for c in range(len(self.cameras))]
        for row, lid in enumerate(frame.landmark_ids):
            observations = [cam[row] for cam in per_camera if row in cam]
            if observations:
                self.landmarks.observe(int(lid), observations, self.poses, graph, values, stamps)
        self._forget_old(frame.t)

    def _forget_old(self, t):
        """Drop cached poses older than ``max_track_age_s`` (and the landmarks' buffered observations on them)."""
        horizon = t - self.s.max_track_age_s
        for k in [k for k, tk in self.frame_t.items() if tk < horizon]:
            self.poses.pop(k, None)
            self.frame_t.pop(k)
        self.landmarks.forget(self.poses)

    def refresh_poses(self, newest):
        """After an update: ``newest`` is the new frame's estimate (Pose3, velocity, ConstantBias), read back by
        the caller; the cached poses take the smoother's new estimates; marginalized frames leave."""
        self.newest = newest
        self.landmarks.after_update()
        k_new = self.previous[0]
        self.poses[k_new] = (newest[0].rotation().matrix(), newest[0].translation())
        for k in list(self.poses):
            if k == k_new:
                continue
            key = self.X(k)
            if self.backend.exists(key):
                pose = self.backend.pose(key)
                self.poses[k] = (pose.rotation().matrix(), pose.translation())
            else:
                self.poses.pop(k)
                self.frame_t.pop(k, None)

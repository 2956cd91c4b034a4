"""ROS 1 bags (``FILE.bag``) and ROS 2 bags (a folder with ``metadata.yaml`` and ``.db3`` / ``.mcap`` files), read
with the ``rosbags`` library (no ROS installation).

What slamlens takes from a bag: images (``sensor_msgs/Image`` or ``sensor_msgs/CompressedImage``) of the two
stereo topics, the IMU (``sensor_msgs/Imu``) and, when present, a pose ground truth (``geometry_msgs/
TransformStamped`` or ``PoseStamped``, as EuRoC's ``/vicon/firefly_sbx/firefly_sbx``) or a positions-only one
(``geometry_msgs/PointStamped``, EuRoC's ``/leica/position`` in the MH bags). Every time is the message
header's stamp (the sensor's clock, what EuRoC's ASL folders list), not the time the message was recorded.
Images are decoded one at a time as the front end asks for them (:class:`BagImage`), so a bag never sits in
memory as a whole.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamlens.io.errors import InputFileError
from slamlens.io.imu import ImuSamples
from slamlens.io.states import NavStates

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
IMU_TYPE = "sensor_msgs/msg/Imu"
POSE_TYPES = ("geometry_msgs/msg/TransformStamped", "geometry_msgs/msg/PoseStamped")
POSITION_TYPE = "geometry_msgs/msg/PointStamped"
# EuRoC's bags: stereo images, IMU, and the Vicon pose ground truth (V* sequences).
EUROC_TOPICS = {"cam0": "/cam0/image_raw", "cam1": "/cam1/image_raw", "imu": "/imu0"}
GROUNDTRUTH_TOPIC = "/vicon/firefly_sbx/firefly_sbx"
POSITION_TOPIC = "/leica/position"  # EuRoC's MH bags: the Leica total station's prism positions
TOPIC_ROLES = ("cam0", "cam1", "imu", "groundtruth")


def is_rosbag(path):
    """A ROS 1 bag file or a ROS 2 bag folder (by its ``metadata.yaml``)."""
    path = Path(path)
    return (path.is_file() and path.suffix == ".bag") or (path.is_dir() and (path / "metadata.yaml").is_file())


def parse_topics(text):
    """``--topics cam0=/left,cam1=/right,imu=/imu,groundtruth=/vicon/x`` as a dict (any subset of the roles)."""
    topics = {}
    for item in filter(None, (part.strip() for part in (text or "").split(","))):
        role, sep, topic = item.partition("=")
        if not sep or role not in TOPIC_ROLES or not topic.startswith("/"):
            raise ValueError(f"--topics: '{item}' is not ROLE=/topic with ROLE one of {', '.join(TOPIC_ROLES)}")
        topics[role] = topic
    return topics


def _stamp_ns(header):
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def decode_image(msg, where):
    """An 8-bit grayscale array of an Image (mono8, mono16, rgb8, bgr8, rgba8, bgra8) or CompressedImage message."""
    import cv2

    if hasattr(msg, "format"):  # CompressedImage
        image = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError(f"{where}: cannot decode the compressed image (format '{msg.format}')")
        return image
    channels = {"mono8": 1, "8UC1": 1, "mono16": 2, "16UC1": 2, "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4}
    encoding = msg.encoding
    if encoding not in channels:
        raise ValueError(f"{where}: image encoding '{encoding}' is not supported (expected one of "
                         f"{', '.join(channels)})")  # fmt: skip
    data = np.asarray(msg.data, dtype=np.uint8)
    if data.size != msg.height * msg.step or msg.step < msg.width * channels[encoding]:
        raise ValueError(f"{where}: {data.size} bytes do not hold a {msg.width}x{msg.height} '{encoding}' image "
                         f"with row step {msg.step}")  # fmt: skip
    rows = data.reshape(msg.height, msg.step)[:, : msg.width * channels[encoding]]
    if channels[encoding] == 1:
        return np.ascontiguousarray(rows)
    if channels[encoding] == 2:
        order = ">u2" if msg.is_bigendian else "<u2"
        return (np.ascontiguousarray(rows).view(order).reshape(msg.height, msg.width) >> 8).astype(np.uint8)
    pixels = rows.reshape(msg.height, msg.width, channels[encoding])
    code = {"rgb8": cv2.COLOR_RGB2GRAY, "bgr8": cv2.COLOR_BGR2GRAY, "rgba8": cv2.COLOR_RGBA2GRAY,
            "bgra8": cv2.COLOR_BGRA2GRAY}[encoding]  # fmt: skip
    return cv2.cvtColor(np.ascontiguousarray(pixels), code)


@dataclass
class TopicInfo:
    topic: str
    msgtype: str
    count: int


class RosBag:
    """An open bag: ``RosBag(path)``, then :meth:`topics`, :meth:`read_imu`, :meth:`image_stamps`, ..."""

    def __init__(self, path):
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        if not is_rosbag(self.path):
            raise InputFileError(self.path, "not a ROS bag (expected a ROS 1 '.bag' file or a ROS 2 bag folder "
                                            "with metadata.yaml)")  # fmt: skip
        # Bags that carry no message definitions (ROS 2 before Iron) are read with the standard types.
        self._reader = AnyReader([self.path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        try:
            self._reader.open()
        except (AnyReaderError, OSError, ValueError) as exc:
            raise InputFileError(self.path, f"cannot read the bag: {exc}") from exc

    def close(self):
        self._reader.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def topics(self):
        """Every topic of the bag: {topic: TopicInfo}."""
        out = {}
        for c in self._reader.connections:
            info = out.setdefault(c.topic, TopicInfo(c.topic, c.msgtype, 0))
            info.count += c.msgcount
        return out

    def describe_topics(self):
        return ", ".join(f"{t.topic} ({t.msgtype}, {t.count})" for t in self.topics().values()) or "no topics"

    def connections(self, topic, role, types):
        """The connections of ``topic``, checked to exist and to carry one of ``types``."""
        found = [c for c in self._reader.connections if c.topic == topic]
        if not found:
            raise InputFileError(self.path, f"{role} topic '{topic}' is not in the bag; its topics: "
                                            f"{self.describe_topics()} (choose them with --topics)")  # fmt: skip
        wrong = [c.msgtype for c in found if c.msgtype not in types]
        if wrong:
            raise InputFileError(self.path, f"{role} topic '{topic}' carries {wrong[0]}, expected "
                                            f"{' or '.join(types)}")  # fmt: skip
        return found

    def _messages(self, connections):
        for connection, _t, raw in self._reader.messages(connections=connections):
            yield connection.topic, self._reader.deserialize(raw, connection.msgtype)

    def read_imu(self, topic):
        """The IMU topic as ImuSamples, ordered by header stamp (repeated stamps refused)."""
        t, omega, accel = [], [], []
        for _topic, msg in self._messages(self.connections(topic, "IMU", (IMU_TYPE,))):
            t.append(_stamp_ns(msg.header))
            w, a = msg.angular_velocity, msg.linear_acceleration
            omega.append((w.x, w.y, w.z))
            accel.append((a.x, a.y, a.z))
        if not t:
            raise InputFileError(self.path, f"IMU topic '{topic}' has no messages")
        t = np.asarray(t, dtype=np.int64)
        order = np.argsort(t, kind="stable")
        t = t[order]
        repeated = np.flatnonzero(np.diff(t) <= 0)
        if repeated.size:
            raise InputFileError(self.path, f"IMU topic '{topic}': two messages share the header stamp "
                                            f"{int(t[repeated[0]])} ns")  # fmt: skip
        return ImuSamples(t, np.asarray(omega, float)[order], np.asarray(accel, float)[order])

    def image_stamps(self, topic, role):
        """Header stamps (int64 ns, in bag order) of an image topic."""
        stamps = [_stamp_ns(msg.header) for _t, msg in self._messages(self.connections(topic, role, IMAGE_TYPES))]
        if not stamps:
            raise InputFileError(self.path, f"{role} image topic '{topic}' has no messages")
        return np.asarray(stamps, dtype=np.int64)

    def iter_images(self, topics):
        """(topic, stamp ns, message) of the image topics in bag order (decode with :func:`decode_image`)."""
        connections = [c for c in self._reader.connections if c.topic in topics]
        for topic, msg in self._messages(connections):
            yield topic, _stamp_ns(msg.header), msg

    def read_poses(self, topic):
        """A ground-truth topic as NavStates ordered by header stamp: poses (TransformStamped, PoseStamped) or
        positions only (PointStamped: ``q_wxyz`` None); repeated stamps refused."""
        t, p, q = [], [], []
        for _topic, msg in self._messages(self.connections(topic, "ground-truth", (*POSE_TYPES, POSITION_TYPE))):
            t.append(_stamp_ns(msg.header))
            if hasattr(msg, "point"):
                position, rotation = msg.point, None
            elif hasattr(msg, "transform"):
                position, rotation = msg.transform.translation, msg.transform.rotation
            else:
                position, rotation = msg.pose.position, msg.pose.orientation
            p.append((position.x, position.y, position.z))
            if rotation is not None:
                q.append((rotation.w, rotation.x, rotation.y, rotation.z))
        if not t:
            raise InputFileError(self.path, f"ground-truth topic '{topic}' has no messages")
        t = np.asarray(t, dtype=np.int64)
        order = np.argsort(t, kind="stable")
        repeated = np.flatnonzero(np.diff(t[order]) <= 0)
        if repeated.size:
            raise InputFileError(self.path, f"ground-truth topic '{topic}': two messages share the header stamp "
                                            f"{int(t[order][repeated[0]])} ns")  # fmt: skip
        if len(q) != len(t):
            if q:
                raise InputFileError(self.path, f"ground-truth topic '{topic}' mixes positions ({POSITION_TYPE}) "
                                                "and poses")  # fmt: skip
            return NavStates(t_ns=t[order], p=np.asarray(p, float)[order], q_wxyz=None)
        q = np.asarray(q, float)[order]
        norm = np.linalg.norm(q, axis=1)
        if np.any(np.abs(norm - 1.0) > 1e-3):
            k = int(np.argmax(np.abs(norm - 1.0)))
            raise InputFileError(self.path, f"ground-truth topic '{topic}': quaternion norm {norm[k]:.6f} at "
                                            f"t = {int(t[order][k])} ns, expected 1")  # fmt: skip
        return NavStates(t_ns=t[order], p=np.asarray(p, float)[order], q_wxyz=q / norm[:, None])

    def groundtruth_topic(self):
        """The bag's ground-truth topic: the pose topic by EuRoC's name (or any ``/vicon/...`` pose topic), else
        EuRoC's positions-only ``/leica/position``, else None."""
        topics = self.topics()
        poses = {t: info for t, info in topics.items() if info.msgtype in POSE_TYPES}
        if GROUNDTRUTH_TOPIC in poses:
            return GROUNDTRUTH_TOPIC
        vicon = next((t for t in poses if t.startswith("/vicon/")), None)
        if vicon is None and POSITION_TOPIC in topics and topics[POSITION_TOPIC].msgtype == POSITION_TYPE:
            return POSITION_TOPIC
        return vicon


class BagImageCursor:
    """Hands out decoded images of the stereo topics by (topic, stamp) while reading the bag once in order.

    The front end asks for the images in time order, so messages passed over on the way are kept only until a
    later stamp is asked for; a request behind the reading position restarts the reading.
    """

    def __init__(self, bag, topics):
        self.bag = bag
        self.topics = tuple(topics)
        self._iter = None
        self._pending = {}

    def get(self, topic, t_ns):
        key = (topic, int(t_ns))
        if key not in self._pending:
            self._read_until(key)
        msg = self._pending.pop(key)
        for stale in [k for k in self._pending if k[1] < key[1]]:
            del self._pending[stale]
        return decode_image(msg, f"{self.bag.path}: topic {topic}, image at t = {t_ns} ns")

    def _read_until(self, key):
        for restart in (False, True):
            if restart or self._iter is None:
                self._iter = self.bag.iter_images(self.topics)
                self._pending.clear()
            for topic, t_ns, msg in self._iter:
                if t_ns >= key[1] or (topic, t_ns) == key:
                    self._pending[(topic, t_ns)] = msg
                if (topic, t_ns) == key:
                    return
        raise ValueError(f"{self.bag.path}: topic {key[0]} has no image at t = {key[1]} ns")


@dataclass(frozen=True)
class BagImage:
    """One image of a bag, decoded when read (what the front end gets in place of a PNG path)."""

    cursor: BagImageCursor
    topic: str
    t_ns: int

    def read_gray(self):
        return self.cursor.get(self.topic, self.t_ns)

    def __str__(self):
        return f"{self.cursor.bag.path} {self.topic} t={self.t_ns}"

"""Write ROS 1 / ROS 2 bags from an ASL folder with rosbags' writer (EuRoC's topics and message types), for the
bag reader's tests: mono8 images stamped with the ASL times, sensor_msgs/Imu, and a Vicon pose topic."""

from pathlib import Path

import cv2
import numpy as np
from rosbags.typesys import Stores, get_typestore

from slamlens.datasets.euroc import read_image_list
from slamlens.io.imu import read_imu_csv


def _types(ros2):
    store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    return store, (store.serialize_cdr if ros2 else store.serialize_ros1)


def _header(store, t_ns, frame_id=""):
    Time = store.types["builtin_interfaces/msg/Time"]
    Header = store.types["std_msgs/msg/Header"]
    stamp = Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))
    if "seq" in Header.__dataclass_fields__:
        return Header(seq=0, stamp=stamp, frame_id=frame_id)
    return Header(stamp=stamp, frame_id=frame_id)


def write_bag(path, mav0, ros2=False, frames=None, imu_until_ns=None, groundtruth=None, cam1_offset_ns=0,
              topics=("/cam0/image_raw", "/cam1/image_raw", "/imu0")):
    """A bag at ``path`` with the first ``frames`` stereo images of ``mav0``, its IMU up to ``imu_until_ns`` and
    ``groundtruth`` (NavStates) as /vicon/firefly_sbx/firefly_sbx (positions only, ``q_wxyz`` None: as
    /leica/position, geometry_msgs/PointStamped, EuRoC's MH bags); cam1's stamps shifted by ``cam1_offset_ns``."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2

    store, serialize = _types(ros2)
    T = store.types
    mav0 = Path(mav0)
    writer = Writer2(path, version=9) if ros2 else Writer1(path)
    with writer:
        add = lambda topic, kind: writer.add_connection(topic, kind, typestore=store)  # noqa: E731
        cams = [add(topics[0], "sensor_msgs/msg/Image"), add(topics[1], "sensor_msgs/msg/Image")]
        imu_conn = add(topics[2], "sensor_msgs/msg/Imu")
        for k, cam in enumerate(("cam0", "cam1")):
            images = read_image_list(mav0 / cam)
            for t_ns, png in list(zip(images.t_ns, images.paths))[:frames]:
                if not png.is_file():
                    continue
                pixels = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
                t_ns = int(t_ns) + (cam1_offset_ns if k == 1 else 0)
                msg = T["sensor_msgs/msg/Image"](header=_header(store, t_ns, cam), height=pixels.shape[0],
                                                 width=pixels.shape[1], encoding="mono8", is_bigendian=0,
                                                 step=pixels.shape[1], data=pixels.reshape(-1))  # fmt: skip
                writer.write(cams[k], t_ns, serialize(msg, "sensor_msgs/msg/Image"))
        imu = read_imu_csv(mav0 / "imu0" / "data.csv", euroc=True)
        Vector3, Quaternion = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        zero9 = np.zeros(9)
        for t_ns, w, a in zip(imu.t_ns, imu.omega, imu.accel):
            if imu_until_ns is not None and t_ns > imu_until_ns:
                break
            msg = T["sensor_msgs/msg/Imu"](header=_header(store, int(t_ns), "imu4"),
                                           orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                                           orientation_covariance=zero9, angular_velocity=Vector3(x=w[0], y=w[1], z=w[2]),
                                           angular_velocity_covariance=zero9,
                                           linear_acceleration=Vector3(x=a[0], y=a[1], z=a[2]),
                                           linear_acceleration_covariance=zero9)  # fmt: skip
            writer.write(imu_conn, int(t_ns), serialize(msg, "sensor_msgs/msg/Imu"))
        if groundtruth is not None and groundtruth.q_wxyz is None:
            conn = add("/leica/position", "geometry_msgs/msg/PointStamped")
            for t_ns, p in zip(groundtruth.t_ns, groundtruth.p):
                msg = T["geometry_msgs/msg/PointStamped"](header=_header(store, int(t_ns), "leica"),
                                                          point=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]))
                writer.write(conn, int(t_ns), serialize(msg, "geometry_msgs/msg/PointStamped"))
        elif groundtruth is not None:
            conn = add("/vicon/firefly_sbx/firefly_sbx", "geometry_msgs/msg/TransformStamped")
            for t_ns, p, q in zip(groundtruth.t_ns, groundtruth.p, groundtruth.q_wxyz):
                msg = T["geometry_msgs/msg/TransformStamped"](
                    header=_header(store, int(t_ns), "vicon"), child_frame_id="firefly_sbx",
                    transform=T["geometry_msgs/msg/Transform"](translation=Vector3(x=p[0], y=p[1], z=p[2]),
                                                               rotation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0])))
                writer.write(conn, int(t_ns), serialize(msg, "geometry_msgs/msg/TransformStamped"))
    return Path(path)

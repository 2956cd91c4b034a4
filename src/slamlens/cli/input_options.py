"""The command-line options of a sensor input (an ASL folder or a ROS bag), shared by ``run``, ``frontend`` and
``info``: ``--groundtruth``, and for bags ``--calibration``, ``--imu-calibration``, ``--topics``."""


def add_input_arguments(parser, groundtruth=True):
    if groundtruth:
        parser.add_argument("--groundtruth", default=None,
                            help="ground truth (TUM file, ASL states or pose CSV) instead of the input's own")
    parser.add_argument("--calibration", default=None, metavar="PATH",
                        help="ROS bags: an EuRoC / TUM-VI ASL folder (its calibration files) or a Kalibr camchain yaml")
    parser.add_argument("--imu-calibration", default=None, metavar="YAML",
                        help="ROS bags with a Kalibr camchain: Kalibr's IMU yaml (noise densities, random walks)")
    parser.add_argument("--topics", default=None, metavar="ROLE=TOPIC,...",
                        help="ROS bags: cam0=/cam0/image_raw,cam1=/cam1/image_raw,imu=/imu0 (EuRoC's, the default), "
                             "groundtruth=/vicon/...")  # fmt: skip


def sequence_input(args, path=None):
    """The SequenceInput the parsed options describe (``path``: the input, default ``args.input``)."""
    from slamlens.datasets.inputs import SequenceInput
    from slamlens.io.rosbag import parse_topics

    return SequenceInput.of(path if path is not None else args.input, getattr(args, "groundtruth", None),
                            args.calibration, args.imu_calibration, parse_topics(args.topics))  # fmt: skip

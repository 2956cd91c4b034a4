"""``slamlens simulate torus|euroc-replay``: write a simulated measurement stream (format: docs/stream-format.md),
or with ``euroc-replay --render`` a rendered EuRoC ASL folder (docs/rendered-replay.md)."""

from slamlens.cli.ranges import DURATION, PROBABILITY, SEED, number_in


def register(subparsers):
    p = subparsers.add_parser("simulate", help="simulate a measurement stream (P2 torus scene, EuRoC replay)")
    sims = p.add_subparsers(dest="simulator", metavar="SIMULATOR", required=True)

    torus = sims.add_parser("torus", help="P2's torus trajectory among landmarks on four walls (mono, 10 Hz)")
    torus.add_argument("--out", required=True, help="output stream directory")
    torus.add_argument("--seed", type=SEED, default=0)
    torus.add_argument("--duration", type=DURATION, default=300.0, help="seconds (default 300, P2's five minutes)")
    torus.add_argument("--no-noise", action="store_true", help="no IMU noise/bias walk and no pixel noise")
    torus.add_argument("--stereo-baseline", type=number_in(0.0, 10.0, unit="m"), default=0.0, metavar="M",
                       help="add a right camera this far along the left camera's x axis (P2's scene is mono: 0); "
                            "e.g. 0.11 as EuRoC's rig, for ekf/iekf, which need stereo")  # fmt: skip
    torus.add_argument("--quiet", action="store_true", help="no progress bar")
    torus.set_defaults(func=run_torus)

    replay = sims.add_parser("euroc-replay", help="replay a real EuRoC ground truth with EuRoC's (or TUM-VI's) stereo "
                                                  "cameras and IMU")  # fmt: skip
    source = replay.add_mutually_exclusive_group(required=True)
    source.add_argument("--groundtruth", help="ground truth: TUM file or ASL states CSV")
    source.add_argument("--builtin", action="store_true", help="a built-in synthetic flight (no data files)")
    replay.add_argument("--out", required=True, help="output stream directory")
    replay.add_argument("--imu", choices=["synthetic", "real"], default="synthetic")
    replay.add_argument("--imu-file", help="EuRoC imu0/data.csv for --imu real")
    replay.add_argument("--camera", choices=["euroc", "tumvi"], default="euroc",
                        help="the rig: EuRoC's 752x480 pinhole + radial-tangential pair and ADIS16448 IMU, or TUM-VI's "
                             "512x512 equidistant fisheye pair and BMI160 IMU (both 20 Hz, 200 Hz IMU)")  # fmt: skip
    replay.add_argument("--mono", action="store_true", help="left camera only")
    replay.add_argument("--seed", type=SEED, default=0)
    replay.add_argument("--start", type=number_in(0.0, unit="s"), default=0.0,
                        help="seconds after the first ground-truth pose")  # fmt: skip
    replay.add_argument("--duration", type=DURATION, help="seconds (default: to the end; built-in: 30)")
    replay.add_argument("--pixel-sigma", type=number_in(0.0, 100.0, unit="px"), default=1.0, help="pixel noise (px)")
    replay.add_argument("--track-loss", type=number_in(0.0, 1.0, high_open=True), default=0.05,
                        help="probability a track is lost per frame, in [0, 1)")  # fmt: skip
    replay.add_argument("--outlier-rate", type=PROBABILITY, default=0.0,
                        help="fraction of observations made outliers, in [0, 1]")  # fmt: skip
    replay.add_argument("--landmarks-per-frame", type=number_in(1, 100000, kind=int), default=150,
                        help="tracked landmarks per frame")  # fmt: skip
    replay.add_argument("--no-imu-noise", action="store_true", help="synthetic IMU without noise or bias walk")
    replay.add_argument("--render", action="store_true",
                        help="render stereo images into a EuRoC ASL folder (mav0/cam0, cam1, imu0, ground truth) "
                             "instead of a feature stream (docs/rendered-replay.md)")  # fmt: skip
    replay.add_argument("--render-config", metavar="YAML",
                        help="with --render: renderer settings (scene: ..., sensor: ..., png_compression: N)")
    replay.add_argument("--quiet", action="store_true", help="no progress bar")
    replay.set_defaults(func=run_replay)


def _report(out, counts):
    print(f"wrote {out}: {counts['frames']} frames, {counts['observations']} observations "
          f"({counts['observations'] / max(counts['frames'], 1):.1f} per frame), {counts['outliers']} outliers; "
          f"`slamlens info {out}` for track statistics")  # fmt: skip


def run_torus(args):
    from dataclasses import replace

    from slamlens.sim.torus import TorusConfig, simulate_torus

    config = TorusConfig(duration=args.duration, stereo_baseline=args.stereo_baseline)
    if args.no_noise:
        config = replace(config, imu_noise=False, pixel_sigma=0.0)
    _report(args.out, simulate_torus(args.out, seed=args.seed, config=config, progress=not args.quiet))
    return 0


def run_replay(args):
    from slamlens.sim.euroc_replay import ReplayConfig, simulate_builtin_replay, simulate_euroc_replay

    if args.imu == "real" and (args.builtin or not args.imu_file):
        raise ValueError("--imu real needs --groundtruth and --imu-file (the recorded EuRoC imu0/data.csv)")
    config = ReplayConfig(imu=args.imu, camera=args.camera, mono=args.mono, start=args.start, duration=args.duration,
                          pixel_sigma=args.pixel_sigma, imu_noise=not args.no_imu_noise, p_loss=args.track_loss,
                          outlier_rate=args.outlier_rate, target_per_frame=args.landmarks_per_frame)  # fmt: skip
    if args.render:
        return run_render(args, config)
    if args.render_config:
        raise ValueError("--render-config needs --render")
    if args.builtin:
        counts = simulate_builtin_replay(args.out, seed=args.seed, duration=args.duration or 30.0, config=config,
                                         progress=not args.quiet)  # fmt: skip
    else:
        counts = simulate_euroc_replay(args.out, args.groundtruth, seed=args.seed, config=config,
                                       imu_file=args.imu_file, progress=not args.quiet)  # fmt: skip
    _report(args.out, counts)
    return 0


def run_render(args, replay_config):
    from slamlens.sim.euroc_replay import builtin_trajectory
    from slamlens.sim.image_replay import render_config_from_yaml, render_euroc_replay, render_euroc_replay_file

    config = render_config_from_yaml(args.render_config, replay_config)
    if args.builtin:
        summary = render_euroc_replay(args.out, builtin_trajectory(args.duration or 30.0), seed=args.seed,
                                      config=config, progress=not args.quiet, meta={"groundtruth_file": "builtin"})
    else:
        summary = render_euroc_replay_file(args.out, args.groundtruth, seed=args.seed, config=config,
                                           imu_file=args.imu_file, progress=not args.quiet)  # fmt: skip
    print(f"wrote {args.out}: {summary['frames']} stereo frames ({summary['duration_s']:.1f} s), "
          f"{summary['subframes_mean']:.1f} sub-frames per image on average; `slamlens info {args.out}`")
    return 0

"""CPU cost of the photometric replay (``slamlens simulate euroc-replay --render``) on one core.

Renders ``--frames`` stereo frames of a real ground truth from ``--start`` s (default V1_02_medium, whose motion is
among the fastest of the Vicon-room flights) and splits the CPU time (``time.process_time``) into ray casting +
texture sampling, sub-frame count, sensor model and PNG encoding; prints ms per stereo frame and the projected
CPU minutes for a 140 s flight (2,800 stereo frames). The floor beside it: one bilinear ``cv2.remap`` of a full
752 x 480 image from a texture of the scene's size, OpenCV's own cost for one texture lookup alone, with the ratio
of one sub-frame render (the C++ renderer, cpp/slamlens/sim: ray cast + trilinear lookup, two levels) to it.

Measured (--frames 30, shared 2-core machine under load, alternating with the numpy renderer it replaced):
5.3-5.6 ms per sub-frame against a 2.1-2.8 ms remap (ratio 1.9-2.6; numpy: 17.5-17.9 ms, ratio 5.6-6.5, 3.2-3.4x
slower); 56-58 ms per stereo frame (render 30, sensor 13, PNG 14; numpy 124-127); ~2.7 CPU-min per 140 s flight.

Run: ``.venv/bin/python benchmarks/render_speed.py [--groundtruth FILE] [--frames 40] [--start 20]``
"""

import bench_common  # noqa: F401  (pins BLAS to one thread first)

import argparse  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.io.states import read_groundtruth  # noqa: E402
from slamlens.sim.euroc_replay import ReplayConfig, replay_signals, room_box  # noqa: E402
from slamlens.sim.image_replay import RenderConfig, make_renderer, render_frame  # noqa: E402
from slamlens.sim.photometry import expose  # noqa: E402


def measure(groundtruth, frames, start, seed=0):
    config = RenderConfig(replay=ReplayConfig(start=start, duration=frames / 20.0 + 0.5))
    rng = np.random.default_rng(seed)
    signals = replay_signals(groundtruth, config.replay, rng)
    lo, hi = room_box(groundtruth.p, config.replay)
    t0 = time.process_time()
    renderer, _ = make_renderer(config, groundtruth.p, lo, hi, rng)
    setup = time.process_time() - t0
    t_frames = (signals.t_ns[:: config.replay.frame_every][:frames] - groundtruth.t_ns[0]) * 1e-9
    render_s = sensor_s = png_s = 0.0
    subframes = 0
    for k, t in enumerate(t_frames):
        for cam in (0, 1):
            a = time.process_time()
            radiance, n = render_frame(renderer, config.sensor, signals.spline, t, config.sensor.exposure_ms, cam, 1.0)
            b = time.process_time()
            image = expose(config.sensor, radiance, config.sensor.exposure_ms, 1.0, np.random.default_rng([k, cam]))
            c = time.process_time()
            ok, _ = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, config.png_compression])
            png_s += time.process_time() - c
            render_s, sensor_s, subframes = render_s + b - a, sensor_s + c - b, subframes + n
    # A texture of the scene's size: the floor's cost depends on the sizes, not on the texels.
    side = config.scene.texture_size
    texture = np.random.default_rng(1).random((side, side), np.float32)
    maps = np.random.default_rng(1).uniform(0, side - 1, size=(2, 480, 752)).astype(np.float32)
    a = time.process_time()
    for _ in range(20):
        cv2.remap(texture, maps[0], maps[1], cv2.INTER_LINEAR)
    remap_ms = (time.process_time() - a) / 20 * 1e3
    per_frame = (render_s + sensor_s + png_s) / len(t_frames)
    per_render_ms = render_s / subframes * 1e3
    print(f"scene + texture setup: {setup:.2f} s CPU")
    print(f"{len(t_frames)} stereo frames from t = {start:g} s, {subframes / (2 * len(t_frames)):.2f} sub-frames "
          f"per image")  # fmt: skip
    print(f"per stereo frame: {per_frame * 1e3:.0f} ms CPU (render {render_s / len(t_frames) * 1e3:.0f}, "
          f"sensor {sensor_s / len(t_frames) * 1e3:.0f}, PNG {png_s / len(t_frames) * 1e3:.0f})")
    print(f"per sub-frame render: {per_render_ms:.1f} ms; one full-image cv2.remap (floor): {remap_ms:.2f} ms; "
          f"ratio {per_render_ms / remap_ms:.1f}")  # fmt: skip
    print(f"projected 140 s flight (2800 stereo frames): {per_frame * 2800 / 60:.1f} CPU min + setup")
    return per_frame


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--groundtruth", help="TUM or ASL states CSV (default: shared V1_02_medium_states.csv)")
    p.add_argument("--frames", type=int, default=40)
    p.add_argument("--start", type=float, default=20.0)
    args = p.parse_args()
    path = args.groundtruth or shared_data_dir() / "euroc" / "groundtruth" / "V1_02_medium_states.csv"
    measure(read_groundtruth(path), args.frames, args.start)


if __name__ == "__main__":
    main()

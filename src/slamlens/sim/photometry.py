"""The image sensor of the photometric replay: exposure, motion blur, vignetting, lighting, noise, 8-bit output.

Per frame and camera (EuRoC's MT9V034 pair has independent auto-exposure):

- exposure ``tau = exposure_ms * exp(x)``, ``x`` an Ornstein-Uhlenbeck drift (stationary std
  ``exposure_drift``, time constant ``exposure_drift_s``), so brightness wanders slowly as auto-exposure does;
- motion blur: the frame is the mean of ``n`` sub-frame renders at poses spread uniformly over the exposure
  (the image timestamp is the exposure's middle), ``n`` chosen so consecutive sub-frames move the image by at
  most ``blur_step_px`` (estimated from the body's rate of turn and speed), capped at ``max_subframes``;
- vignetting ``cos(theta)^vignetting`` of the ray's angle to the optical axis (0: none);
- an optional lighting change: the scene's illumination ramps by ``lighting_factor`` over ``lighting_ramp_s``
  starting ``lighting_change_s`` after the first frame (lights switched, a cloud);
- photo-electrons ``e = radiance * gain_dn * tau / exposure_ms * electrons_per_dn``; shot noise (Poisson,
  as a Gaussian of variance ``e``) and read noise (``read_noise_dn``), then quantized to 8 bits with clipping.
"""

from dataclasses import dataclass

import numpy as np


@dataclass
class SensorConfig:
    """Settings of the camera sensor (defaults: a few-ms indoor exposure, ~1.5 DN noise at mid grey)."""

    exposure_ms: float = 4.0
    exposure_drift: float = 0.15  # std of the log-exposure drift
    exposure_drift_s: float = 8.0  # its time constant
    right_gain: float = 0.92  # cam1's response relative to cam0's (EuRoC's two exposures differ)
    gain_dn: float = 255.0  # DN of radiance 1 at the nominal exposure
    electrons_per_dn: float = 60.0
    read_noise_dn: float = 1.0
    blur_step_px: float = 1.0
    max_subframes: int = 6
    blur_depth_m: float = 1.5  # depth assumed when converting speed to image motion
    vignetting: float = 0.0  # exponent of cos(theta); 0 disables, ~3 is a strong lens falloff
    lighting_change_s: float = None  # None: constant lighting
    lighting_factor: float = 0.6
    lighting_ramp_s: float = 2.0


def exposure_series(config, t, rng):
    """Exposure time (ms) at frame times ``t`` (s) for one camera: an Ornstein-Uhlenbeck drift of its log."""
    x = np.empty(len(t))
    x[0] = rng.normal(scale=config.exposure_drift)
    for k in range(1, len(t)):
        a = np.exp(-(t[k] - t[k - 1]) / config.exposure_drift_s)
        x[k] = a * x[k - 1] + np.sqrt(1 - a * a) * config.exposure_drift * rng.normal()
    return config.exposure_ms * np.exp(x)


def lighting(config, t_since_start):
    """Scene illumination factor at a time after the first frame."""
    if config.lighting_change_s is None:
        return 1.0
    ramp = np.clip((t_since_start - config.lighting_change_s) / max(config.lighting_ramp_s, 1e-9), 0.0, 1.0)
    return 1.0 + (config.lighting_factor - 1.0) * float(ramp)


def subframe_count(config, exposure_ms, omega_B, v_W, focal_px):
    """Sub-frames needed so the image moves at most ``blur_step_px`` between two of them."""
    rate = np.linalg.norm(omega_B) + np.linalg.norm(v_W) / config.blur_depth_m  # rad/s of image motion
    motion_px = rate * exposure_ms * 1e-3 * focal_px
    return int(np.clip(np.ceil(motion_px / config.blur_step_px), 1, config.max_subframes))


def vignette(config, rays):
    """Per-pixel factor (H, W) of the lens falloff for a camera's :func:`~slamlens.sim.raycast.pixel_rays`."""
    if config.vignetting <= 0:
        return None
    cos_theta = rays.directions[:, :, 2]  # unit rays: z is the cosine of the angle to the optical axis
    return (cos_theta**config.vignetting).astype(np.float32)


def expose(config, radiance, exposure_ms, gain, rng):
    """8-bit image of a mean radiance (H, W): scale, shot and read noise, quantization."""
    dn = radiance * (config.gain_dn * gain * exposure_ms / config.exposure_ms)
    electrons = np.maximum(dn, 0.0) * config.electrons_per_dn
    noisy = electrons + rng.standard_normal(dn.shape, dtype=np.float32) * np.sqrt(electrons)
    dn = noisy / config.electrons_per_dn + rng.standard_normal(dn.shape, dtype=np.float32) * config.read_noise_dn
    return np.clip(np.rint(dn), 0, 255).astype(np.uint8)

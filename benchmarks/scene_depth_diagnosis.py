"""Where the 2D-only shoulder depth goes wrong on real motion (issue 12): the width route
with the TRUE lateral axis against the estimate, on the tennis serve.

    python benchmarks/scene_depth_diagnosis.py [--seed 0]

Per viewpoint (first camera setup, σ 5 px, the benchmark's observation seeds): the
shoulder-midpoint depth from ``armpose.scene.depth.from_shoulder_width`` with the true body
lateral axis and the true median shoulder width, relative to the true depth (median and
interquartile range); the spread of the per-frame shoulder width over its median; the
angle between the shoulder line and the body's lateral axis; and the estimated scene's
depth error (``benchmarks/real_motion.py --scene estimated``'s estimate).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from armpose.realmotion import load_trial
from armpose.realmotion.cameras import camera_setups
from armpose.realmotion.observation import ObservationModel, observation_seed, observe
from armpose.scene import depth

sys.path.insert(0, str(Path(__file__).parent))
import real_motion  # noqa: E402  (the benchmark's estimated-scene provider)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    trial = load_trial("kst_tennis_serve")
    for vp in ("front", "oblique", "side"):
        setup = camera_setups(vp, 2, args.seed)[0]
        obs = observe(trial, setup, observation_seed(args.seed, vp, 0, 5.0), ObservationModel(pixel_sigma_px=5.0))
        cam, track = obs.camera, obs.track
        rays = []
        for name in ("right_shoulder", "left_shoulder"):
            px = track.points_px[:, track.joints.index(name)]
            rays.append(np.stack([(px[:, 0] - cam.cx_px) / cam.fx_px, (px[:, 1] - cam.cy_px) / cam.fy_px,
                                  np.ones(len(px))], axis=-1))
        s_r, s_l = obs.arms["right"].shoulder_in_camera_m, obs.arms["left"].shoulder_in_camera_m
        width = np.linalg.norm(s_r - s_l, axis=1)
        median_width = float(np.nanmedian(width))
        x_true = obs.R_camera_body[:, :, 0]
        z_true = 0.5 * (s_r[:, 2] + s_l[:, 2])
        z_route = depth.from_shoulder_width(np.stack(rays, axis=1), x_true, median_width)[..., 2].mean(axis=-1)
        scene = real_motion._scene_of(obs)
        z_est = 0.5 * (scene.shoulder_in_camera_m["right"][:, 2] + scene.shoulder_in_camera_m["left"][:, 2])
        ok = np.isfinite(z_route) & np.isfinite(z_true) & np.isfinite(z_est) & obs.arms["right"].available
        rel, rel_est = z_route[ok] / z_true[ok] - 1, z_est[ok] / z_true[ok] - 1
        line = (s_r - s_l) / width[:, None]
        angle = np.degrees(np.arccos(np.clip(np.sum(line * x_true, axis=1), -1, 1)))
        print(f"{vp:>7}: width route, true axis: median {100 * np.median(rel):+.1f} % "
              f"(IQR {100 * np.percentile(rel, 25):+.1f} … {100 * np.percentile(rel, 75):+.1f} %); "
              f"width sd / median {np.std(width[ok]) / median_width:.3f}; shoulder line vs body x "
              f"{np.median(angle[ok]):.0f}° median; estimate: median {100 * np.median(rel_est):+.1f} %")


if __name__ == "__main__":
    main()

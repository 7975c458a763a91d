"""Build the committed ``armpose track`` example (examples/track/): OpenPose BODY_25 JSON,
one file per frame, of a synthetic person (armpose.scene.synthetic: known truth, seeded)
with 2 px noise, two left/right swaps and one absent wrist, plus the camera as an
OpenCV FileStorage calibration.

    python tools/make_track_example.py [--out examples/track]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from armpose.keypoints import skeleton_named
from armpose.model.spec import load_model
from armpose.scene.synthetic import synthetic_body_track

FRAMES = 60
SEED = 7


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="examples/track")
    args = p.parse_args(argv)
    out = Path(args.out)
    (out / "keypoints").mkdir(parents=True, exist_ok=True)
    track, truth = synthetic_body_track(np.random.default_rng(SEED), load_model(), n_frames=FRAMES, sigma_px=2.0,
                                        yaw_amplitude_deg=25.0)
    px, conf = track.points_px.copy(), track.confidence.copy()
    for frame, pair in ((20, "wrist"), (41, "elbow")):          # detector label swaps
        a, b = track.joints.index(f"left_{pair}"), track.joints.index(f"right_{pair}")
        px[frame, [a, b]] = px[frame, [b, a]]
    j = track.joints.index("right_wrist")
    px[33, j], conf[33, j] = np.nan, 0.0                         # an absent wrist: OpenPose writes 0, 0, 0
    body25 = skeleton_named("body25")
    for i in range(FRAMES):
        flat = np.zeros((body25.n_points, 3))
        for joint, k in body25.index.items():
            if track.has(joint):
                col = track.joints.index(joint)
                if np.isfinite(px[i, col]).all():
                    flat[k] = [*px[i, col], conf[i, col]]
        doc = {"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": np.round(flat, 3).ravel().tolist()}]}
        (out / "keypoints" / f"clip_{i:012d}_keypoints.json").write_text(json.dumps(doc) + "\n", encoding="utf-8")
    truth.camera.save(out / "camera.yaml")
    tpl = truth.template
    (out / "TRUTH.md").write_text(
        "# Truth of the example (tools/make_track_example.py)\n\n"
        f"Synthetic person, seed {SEED}, {FRAMES} frames at 30 fps, BODY_25 layout, 2 px noise, label swaps at "
        "frames 20 (wrists) and 41 (elbows), right wrist absent at frame 33.\n\n"
        f"- shoulder width {tpl.shoulder_width_m} m, torso height {tpl.torso_height_m} m, "
        f"height for `--height-m`: {tpl.torso_height_m / 0.28:.3f} m (torso = 0.28 height)\n"
        f"- upper arm right/left {tpl.upper_arm_m} m, forearm {tpl.forearm_m} m\n"
        f"- shoulder midpoint 2.5 m from the camera, turning ±25° about the vertical (6 s period)\n", encoding="utf-8")
    print(f"wrote {FRAMES} keypoint files and camera.yaml to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

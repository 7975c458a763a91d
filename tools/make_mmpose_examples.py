"""Write the MMPose-layout example files of tests/data/mmpose/ from real COCO keypoint
annotations (COCO val2017, CC-BY 4.0) as MMPose's own test data holds them
(open-mmlab/mmpose, Apache-2.0, ``tests/data/coco/test_coco.json``).

The keypoints are real human annotations; the file layouts are those MMPose writes
(``MMPoseInferencer(pred_out_dir=...)`` per image and per video,
``demo/topdown_demo_with_mmdet.py --save-predictions``); MMPose did not write these files.
Scores come from COCO's visibility flag: v = 2 -> 1.0, v = 1 -> 0.5, v = 0 -> 0.0.

Usage: python tools/make_mmpose_examples.py PATH/TO/test_coco.json tests/data/mmpose
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def instances(annotations: list[dict], image_id: int) -> list[dict]:
    """MMPose ``split_instances`` output for the people annotated in one image."""
    out = []
    for a in annotations:
        if a["image_id"] != image_id or a["num_keypoints"] == 0:
            continue
        flat = a["keypoints"]
        x, y, w, h = a["bbox"]
        out.append({"keypoints": [[float(flat[i]), float(flat[i + 1])] for i in range(0, len(flat), 3)],
                    "keypoint_scores": [{2: 1.0, 1: 0.5, 0: 0.0}[int(flat[i + 2])] for i in range(0, len(flat), 3)],
                    "bbox": [[x, y, x + w, y + h]], "bbox_score": 1.0})
    return out


def main(source: str, out_dir: str) -> None:
    doc = json.loads(Path(source).read_text())
    out = Path(out_dir)
    (out / "per_image").mkdir(parents=True, exist_ok=True)
    ids = [im["id"] for im in doc["images"]]
    for image_id in ids:
        name = f"{image_id:012d}.json"
        (out / "per_image" / name).write_text(json.dumps(instances(doc["annotations"], image_id), indent=1))
    # The four images as the frames of a "video" (they are not one), in both per-video layouts.
    frames = [{"frame_id": i, "instances": instances(doc["annotations"], image_id)} for i, image_id in enumerate(ids)]
    (out / "video_inferencer.json").write_text(json.dumps(frames, indent=1))
    meta = {"dataset_name": "coco", "num_keypoints": 17,
            "keypoint_id2name": {str(i): n for i, n in enumerate(doc["categories"][0]["keypoints"])}}
    demo = [{"frame_id": i + 1, "instances": f["instances"]} for i, f in enumerate(frames)]
    (out / "video_demo_predictions.json").write_text(json.dumps({"meta_info": meta, "instance_info": demo}, indent=1))


if __name__ == "__main__":
    main(*sys.argv[1:3])

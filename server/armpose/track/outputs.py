"""What ``armpose track`` writes: a per-frame table (CSV, and Parquet when pyarrow is
installed), a JSON file with every frame's candidates, and an OpenSim TRC of the joint
centres (docs/TRACK.md, "Outputs").

Convention:
    The table and the JSON are in the camera frame (OpenCV: x right, y down, z forward)
    [m]. The TRC is in the world frame of the calibration when it has extrinsics, else in
    the camera frame turned y-up for OpenSim (X = x, Y = −y, Z = −z) [m].
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from armpose.solver.flags import FrameStatus
from armpose.io_json import frame_to_dict
from armpose.scene.swaps import PAIRS
from armpose.track.pipeline import TrackResult

_XYZ = ("x", "y", "z")


def table(result: TrackResult) -> dict[str, list]:
    """Columns of the long table: one row per frame and arm (column names carry units)."""
    cols: dict[str, list] = {k: [] for k in (
        "frame_index", "timestamp_s", "side", "status", "chosen_slot", "plausible", "total_cost",
        *(f"shoulder_{a}_m" for a in _XYZ), *(f"elbow_{a}_m" for a in _XYZ), *(f"wrist_{a}_m" for a in _XYZ),
        *(f"q{j}_rad" for j in range(1, 5)), "upper_arm_m", "forearm_m", "torso_yaw_deg", "torso_std_deg",
        "swapped", "reason")}
    scene = result.scene
    swapped = scene.swapped.any(axis=1)
    for side, arm in result.arms.items():
        elbow, wrist, q = arm.chosen_points()
        sol, n = arm.solution, arm.solution.n
        rows = np.arange(n)
        slot = np.where(arm.chosen >= 0, arm.chosen, 0)
        lengths = scene.lengths[side]
        for i in range(n):
            ok = arm.chosen[i] >= 0
            cols["frame_index"].append(int(result.frame_index[i]))
            cols["timestamp_s"].append(float(result.timestamps_s[i]))
            cols["side"].append(side)
            cols["status"].append(FrameStatus(int(sol.status[i])).name)
            cols["chosen_slot"].append(int(arm.chosen[i]))
            cols["plausible"].append(bool(sol.plausible[i, slot[i]]) if ok else False)
            cols["total_cost"].append(float(sol.total_cost[rows[i], slot[i]]) if ok else float("nan"))
            for name, arr in (("shoulder", scene.shoulder_in_camera_m[side]), ("elbow", elbow), ("wrist", wrist)):
                for a, v in zip(_XYZ, arr[i]):
                    cols[f"{name}_{a}_m"].append(float(v))
            for j in range(4):
                cols[f"q{j + 1}_rad"].append(float(q[i, j]))
            cols["upper_arm_m"].append(lengths.upper_arm_m)
            cols["forearm_m"].append(lengths.forearm_m)
            cols["torso_yaw_deg"].append(float(scene.yaw_deg[i]))
            cols["torso_std_deg"].append(float(scene.R_std_deg[i]))
            cols["swapped"].append(bool(swapped[i]))
            cols["reason"].append(arm.reasons[i])
    return cols


def write_csv(path: Path, cols: dict[str, list]) -> None:
    """The table as CSV (NaN written as empty cells)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for row in zip(*cols.values()):
            w.writerow(["" if isinstance(v, float) and not np.isfinite(v) else
                        (f"{v:.6f}" if isinstance(v, float) else v) for v in row])


def write_parquet(path: Path, cols: dict[str, list]) -> bool:
    """The table as Parquet when pyarrow is installed; False (nothing written) otherwise."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    pq.write_table(pa.table(cols), str(path))
    return True


def write_json(path: Path, result: TrackResult) -> None:
    """The scene estimate and, per frame and arm, the status, the reason, the chosen slot
    and every candidate (docs/JSON.md candidate layout)."""
    scene = result.scene
    frames = []
    per_arm = {side: arm.solution.frames() for side, arm in result.arms.items()}
    for i in range(scene.n):
        arms = {}
        for side, arm in result.arms.items():
            d = frame_to_dict(per_arm[side][i])
            d.update(chosen_slot=int(arm.chosen[i]), reason=arm.reasons[i],
                     shoulder_in_camera_m=scene.shoulder_in_camera_m[side][i].tolist(),
                     shoulder_depth_std_m=float(scene.shoulder_depth_std_m[side][i]))
            arms[side] = d
        frames.append({"frame_index": int(result.frame_index[i]), "timestamp_s": float(result.timestamps_s[i]),
                       "R_camera_body": scene.R_camera_body[i].tolist(), "R_std_deg": float(scene.R_std_deg[i]),
                       "yaw_deg": float(scene.yaw_deg[i]),
                       "swapped": [p for p, s in zip(PAIRS, scene.swapped[i]) if s], "arms": arms})
    doc = {"scene": scene_summary(result), "frames": frames}
    path.write_text(json.dumps(_finite(doc), allow_nan=False) + "\n", encoding="utf-8")


def _finite(obj):
    """``obj`` with every non-finite float as None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def scene_summary(result: TrackResult) -> dict:
    """JSON-ready summary of the scene: lengths ± std, what was used, the profile."""
    scene = result.scene
    return {"used": scene.used, "pixel_sigma_px": scene.pixel_sigma_px,
            "lengths": {s: {"upper_arm_m": a.upper_arm_m, "upper_arm_std_m": a.upper_arm_std_m,
                            "forearm_m": a.forearm_m, "forearm_std_m": a.forearm_std_m, "method": a.method}
                        for s, a in scene.lengths.items()},
            "torso_std_deg_median": float(np.median(scene.R_std_deg)),
            "swapped_frames": int(scene.swapped.any(axis=1).sum()),
            "profile": scene.profile.to_dict() if scene.profile is not None else None}


def trc_points(result: TrackResult) -> tuple[list[str], np.ndarray]:
    """Marker names and (N, M, 3) positions for the TRC (module Convention)."""
    names, cols = [], []
    for side, arm in result.arms.items():
        elbow, wrist, _ = arm.chosen_points()
        tag = "R" if side == "right" else "L"
        names += [f"{tag}_Shoulder", f"{tag}_Elbow", f"{tag}_Wrist"]
        cols += [result.scene.shoulder_in_camera_m[side], elbow, wrist]
    pts = np.stack(cols, axis=1)
    geo = result.camera
    if getattr(geo, "R_camera_world", None) is not None:
        pts = (pts - geo.t_camera_world_m) @ geo.R_camera_world  # x_world = Rᵀ (x_camera − t)
    else:
        pts = pts * np.array([1.0, -1.0, -1.0])
    return names, pts


def write_trc(path: Path, result: TrackResult) -> None:
    """OpenSim TRC (PathFileType 4, units m); missing markers are NaN."""
    names, pts = trc_points(result)
    t = result.timestamps_s
    n = len(t)
    rate = float(1.0 / np.median(np.diff(t))) if n > 1 else 30.0
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate:.3f}\t{rate:.3f}\t{n}\t{len(names)}\tm\t{rate:.3f}\t1\t{n}",
             "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
             "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(len(names)) for a in "XYZ"), ""]
    for i in range(n):
        values = "\t".join("NaN" if not np.isfinite(v) else f"{v:.6f}" for v in pts[i].ravel())
        lines.append(f"{i + 1}\t{t[i]:.6f}\t{values}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")

"""Pictures of a track: each frame with its keypoints and chosen posture, beside a top
view of every candidate (the candidates of a frame all project onto the same keypoints,
so only a view from above tells them apart); and a 3D plot of the trajectories.

Frames are drawn with OpenCV (PNG per frame, or one MP4 through ``cv2.VideoWriter``), on
the user's images or video when given, else on a blank canvas of the image size.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armpose.errors import InvalidInputError
from armpose.solver.flags import FrameStatus
from armpose.track.pipeline import TrackResult

SIDE_COLOUR = {"right": (40, 120, 255), "left": (230, 180, 40)}      # BGR
SLOT_COLOUR = [(90, 90, 220), (90, 200, 90), (220, 120, 90), (200, 90, 200)]
PANEL_PX = 420
BONES = [("left_shoulder", "right_shoulder"), ("left_hip", "right_hip"), ("left_shoulder", "left_hip"),
         ("right_shoulder", "right_hip"), ("nose", "neck")]


def canvas_size(result: TrackResult) -> tuple[int, int]:
    """(width, height) [px]: the track's image size, else the camera's, else 1280×720."""
    track = result.scene.track
    if track.image_size_px:
        return int(track.image_size_px[0]), int(track.image_size_px[1])
    cam = result.camera.camera
    if cam.width_px and cam.height_px:
        return int(cam.width_px), int(cam.height_px)
    return 1280, 720


def _pt(p) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def person_box(result: TrackResult, margin: float = 0.35) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) [px]: every keypoint of the sequence, plus ``margin`` of its size
    on each side, within the canvas (the crop of a blank canvas)."""
    width, height = canvas_size(result)
    pts = result.scene.track.points_px.reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(1)]
    if pts.size == 0:
        return 0, 0, width, height
    lo, hi = pts.min(0), pts.max(0)
    pad = margin * (hi - lo).max()
    x0, y0 = np.maximum(lo - pad, 0).astype(int)
    x1, y1 = np.minimum(hi + pad, [width, height]).astype(int)
    return int(x0), int(y0), max(int(x1), int(x0) + 2), max(int(y1), int(y0) + 2)


def draw_frame(result: TrackResult, i: int, image: np.ndarray | None = None,
               crop: tuple[int, int, int, int] | None = None) -> np.ndarray:
    """(H, W + panel, 3) BGR picture of frame ``i`` (the image cut to ``crop`` when given)."""
    import cv2

    width, height = canvas_size(result)
    img = np.full((height, width, 3), 255, np.uint8) if image is None else image.copy()
    height, width = img.shape[:2]
    track, cam = result.scene.track, result.camera.camera
    thin = max(1, width // 900)
    for a, b in BONES:
        if track.has(a) and track.has(b):
            pa, pb = track.point(a)[i], track.point(b)[i]
            if np.isfinite(pa).all() and np.isfinite(pb).all():
                cv2.line(img, _pt(pa), _pt(pb), (150, 150, 150), thin, cv2.LINE_AA)
    lines = [f"frame {int(result.frame_index[i])}  t {result.timestamps_s[i]:.2f} s  "
             f"torso yaw {result.scene.yaw_deg[i]:+.0f} deg (+/- {result.scene.R_std_deg[i]:.0f})"]
    for side, arm in result.arms.items():
        colour = SIDE_COLOUR[side]
        for joint in ("shoulder", "elbow", "wrist"):
            p = track.point(f"{side}_{joint}")[i]
            if np.isfinite(p).all():
                cv2.circle(img, _pt(p), 4 * thin + 2, (60, 60, 60), thin, cv2.LINE_AA)
        elbow, wrist, q = arm.chosen_points()
        if arm.chosen[i] >= 0:
            chain = cam.project(np.stack([result.scene.shoulder_in_camera_m[side][i], elbow[i], wrist[i]]))
            cv2.polylines(img, [np.round(chain).astype(np.int32)], False, colour, 3 * thin, cv2.LINE_AA)
            sol = arm.solution
            lines.append(f"{side}: slot {int(arm.chosen[i])} of {int(sol.count[i])}, elbow z "
                         f"{elbow[i, 2]:.2f} m, flexion {np.degrees(q[i, 3]):.0f} deg"
                         + ("" if sol.plausible[i, arm.chosen[i]] else " (implausible)"))
        else:
            lines.append(f"{side}: {arm.reasons[i] or FrameStatus(int(arm.solution.status[i])).name}")
    if crop is not None:
        x0, y0, x1, y1 = crop
        img = np.ascontiguousarray(img[y0:y1, x0:x1])
        height, width = img.shape[:2]
    scale = max(0.55, height / 1000)
    for k, text in enumerate(lines):
        cv2.putText(img, text, (10, int(30 * scale) * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, (20, 20, 20),
                    max(1, int(1.5 * scale)), cv2.LINE_AA)
    return np.concatenate([img, _top_view(result, i, height)], axis=1)


def _top_view(result: TrackResult, i: int, height: int) -> np.ndarray:
    """Panel: the candidates seen from above (camera x to the right, depth z upwards)."""
    import cv2

    panel = np.full((height, PANEL_PX, 3), 245, np.uint8)
    pts = [result.scene.shoulder_in_camera_m[s][i] for s in result.arms]
    for arm in result.arms.values():
        sol = arm.solution
        for k in range(4):
            if sol.valid[i, k]:
                pts += [sol.elbow_in_camera_m[i, k], sol.wrist_in_camera_m[i, k]]
    pts = np.array([p for p in pts if np.isfinite(p).all()])
    if pts.size == 0:
        return panel
    centre = np.array([pts[:, 0].mean(), pts[:, 2].mean()])
    span = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 2]), 0.6) * 1.2
    px_per_m = min(PANEL_PX, height) / span

    def to_px(p):
        return (int(PANEL_PX / 2 + (p[0] - centre[0]) * px_per_m), int(height / 2 - (p[2] - centre[1]) * px_per_m))

    cv2.putText(panel, "top view: x right, depth up", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (60, 60, 60), 1,
                cv2.LINE_AA)
    for side, arm in result.arms.items():
        sol, s = arm.solution, result.scene.shoulder_in_camera_m[side][i]
        for k in range(4):
            if sol.valid[i, k]:
                chosen = k == arm.chosen[i]
                chain = [to_px(s), to_px(sol.elbow_in_camera_m[i, k]), to_px(sol.wrist_in_camera_m[i, k])]
                cv2.polylines(panel, [np.array(chain, np.int32)], False,
                              SIDE_COLOUR[side] if chosen else SLOT_COLOUR[k], 3 if chosen else 1, cv2.LINE_AA)
        cv2.circle(panel, to_px(s), 5, (40, 40, 40), -1)
    return panel


def _frame_source(images: list[Path] | None, video: Path | None):
    """Yields the user's frames in order (or None forever)."""
    import cv2

    if images:
        for path in images:
            img = cv2.imread(str(path))
            if img is None:
                raise InvalidInputError("images", f"{path}: cannot read the image")
            yield img
    elif video is not None:
        cap = cv2.VideoCapture(str(video))
        if not cap.isOpened():
            raise InvalidInputError("video", f"{video}: OpenCV cannot open it")
        try:
            while True:
                ok, img = cap.read()
                yield img if ok else None
        finally:
            cap.release()
    while True:
        yield None


def write_pictures(result: TrackResult, out_dir: Path, images: list[Path] | None = None, video: Path | None = None,
                   every: int = 1, mp4: bool = False, progress=None) -> list[Path]:
    """PNG per drawn frame (``frame_000123.png``) or one ``overlay.mp4``; returns the paths."""
    import cv2

    if every < 1:
        raise InvalidInputError("every", f"must be >= 1, got {every}")
    out_dir.mkdir(parents=True, exist_ok=True)
    frames = _frame_source(images, video)
    crop = person_box(result) if images is None and video is None else None
    written, writer = [], None
    fps = float(1.0 / np.median(np.diff(result.timestamps_s))) if len(result.timestamps_s) > 1 else 30.0
    for i in range(result.scene.n):
        image = next(frames)
        if i % every:
            continue
        picture = draw_frame(result, i, image, crop)
        if mp4:
            if writer is None:
                path = out_dir / "overlay.mp4"
                writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps / every,
                                         (picture.shape[1], picture.shape[0]))
                written.append(path)
            writer.write(picture)
        else:
            path = out_dir / f"frame_{int(result.frame_index[i]):06d}.png"
            cv2.imwrite(str(path), picture)
            written.append(path)
        if progress is not None:
            progress.update(every)
    if writer is not None:
        writer.release()
    return written


def plot_trajectory(result: TrackResult, path: Path) -> None:
    """3D plot (matplotlib) of the chosen elbow and wrist paths and the shoulders, camera
    frame turned so that up is up (x, depth, −y)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for side, arm in result.arms.items():
        elbow, wrist, _ = arm.chosen_points()
        colour = np.array(SIDE_COLOUR[side][::-1]) / 255.0
        shoulder = result.scene.shoulder_in_camera_m[side]
        for pts, style, name in ((shoulder, ":", "shoulder"), (elbow, "--", "elbow"), (wrist, "-", "wrist")):
            ax.plot(pts[:, 0], pts[:, 2], -pts[:, 1], style, color=colour, label=f"{side} {name}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("depth z [m]")
    ax.set_zlabel("up (−y) [m]")
    ax.set_title("armpose track: chosen postures (camera frame)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

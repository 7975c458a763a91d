"""``armpose demo``: the main job, a synthetic gesture sequence through the gRPC service,
end to end.

Starts the server on a free 127.0.0.1 port (in this process), generates a seeded
gesture sequence (SPEC §11), sends it through :mod:`armpose_client` as single frames,
as one batch and as one stream, prints a summary per path and stops the server. It lives
in the command line, not in the library: the library never imports the client.

Metrics per path: plausible fraction (the chosen candidate is plausible), mean 3D error
of the chosen elbow and wrist against the truth [mm], top-1 accuracy (the chosen slot is
the true slot: the valid slot nearest the noise-free truth) and throughput [frames/s].
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from armpose.model.spec import load_model
from armpose.synthetic import add_noise, gesture_sequence, random_scene


@dataclass
class PathResult:
    """Summary of one path through the service."""

    name: str
    frames: int
    seconds: float
    plausible: float
    error_mm: float
    top1: float

    @property
    def frames_per_s(self) -> float:
        """Throughput [frames/s]."""
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


def _score(name: str, seconds: float, chosen_slot: np.ndarray, elbow_all: np.ndarray, wrist_all: np.ndarray,
           slots_all: np.ndarray, plausible_all: np.ndarray, elbow_true: np.ndarray, wrist_true: np.ndarray
           ) -> PathResult:
    """Score frames given every candidate (N, K) and the chosen slot (N,)."""
    dist = (np.linalg.norm(elbow_all - elbow_true[:, None], axis=-1)
            + np.linalg.norm(wrist_all - wrist_true[:, None], axis=-1))
    dist = np.where(slots_all >= 0, dist, np.inf)
    true_slot = np.where(np.isfinite(dist.min(axis=1)), slots_all[np.arange(len(dist)), dist.argmin(axis=1)], -1)
    pick = (slots_all == chosen_slot[:, None]) & (chosen_slot[:, None] >= 0)
    has = pick.any(axis=1)
    k = pick.argmax(axis=1)
    rows = np.arange(len(k))
    err = 0.5 * (np.linalg.norm(elbow_all[rows, k] - elbow_true, axis=-1)
                 + np.linalg.norm(wrist_all[rows, k] - wrist_true, axis=-1))
    return PathResult(name=name, frames=len(chosen_slot), seconds=seconds,
                      plausible=float(np.mean(has & plausible_all[rows, k])),
                      error_mm=float(1e3 * err[has].mean()) if has.any() else float("nan"),
                      top1=float(np.mean(has & (chosen_slot == true_slot))))


def run_demo(frames: int = 600, sigma_px: float = 2.0, seed: int = 7, single_frames: int = 200,
             chunk: int = 30, out=print) -> list[PathResult]:
    """Run the three paths and print the summary; returns the per-path results."""
    from armpose.service import create_server, stop
    from armpose_client import ArmPoseClient, Camera, SolveOptions

    rng = np.random.default_rng(seed)
    spec = load_model()
    scene = random_scene(rng)
    t, q = gesture_sequence(rng, spec, frames)
    elbow_true, wrist_true = scene.points_in_camera(spec, q)
    cam = scene.camera
    elbow_px = add_noise(rng, cam.project(elbow_true), sigma_px)
    wrist_px = add_noise(rng, cam.project(wrist_true), sigma_px)
    camera = Camera(cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px, cam.skew_px, cam.distortion, cam.width_px, cam.height_px)
    options = SolveOptions(pixel_sigma_px=max(sigma_px, 0.5))
    common = dict(shoulder_in_camera_m=scene.shoulder_in_camera_m, upper_arm_m=scene.upper_arm_m,
                  forearm_m=scene.forearm_m, rotation_camera_body=scene.R_camera_body, options=options)

    server, port = create_server("127.0.0.1:0")
    results = []
    try:
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=60.0) as client:
            out(f"armpose demo: server on 127.0.0.1:{port} ({client.health()}), model {client.get_model().name}; "
                f"{frames} frames at {1 / np.median(np.diff(t)):.0f} fps, σ = {sigma_px:g} px, seed {seed}")
            # 1. single frames
            m = min(single_frames, frames)
            start = time.perf_counter()
            answers = [client.solve_frame(camera, elbow_px[i], wrist_px[i], **common) for i in range(m)]
            seconds = time.perf_counter() - start
            slots = np.full((m, 4), -1)
            elbow_all, wrist_all, plaus = np.zeros((m, 4, 3)), np.zeros((m, 4, 3)), np.zeros((m, 4), bool)
            for i, a in enumerate(answers):
                for j, c in enumerate(a.candidates):
                    slots[i, j], elbow_all[i, j], wrist_all[i, j], plaus[i, j] = (
                        c.slot, c.elbow_in_camera_m, c.wrist_in_camera_m, c.plausible)
            results.append(_score("single frames (SolveFrame)", seconds, slots[:, 0], elbow_all, wrist_all, slots,
                                  plaus, elbow_true[:m], wrist_true[:m]))
            # 2. one batch
            start = time.perf_counter()
            batch = client.solve_batch(camera, elbow_px, wrist_px, **common)
            seconds = time.perf_counter() - start
            c = batch.candidates
            results.append(_score("one batch (SolveBatch)", seconds, c.slot[:, 0], c.elbow_in_camera_m,
                                  c.wrist_in_camera_m, c.slot, c.plausible, elbow_true, wrist_true))
            # 3. one stream, fixed-lag decoding
            chunks = [dict(elbow_px=elbow_px[i:i + chunk], wrist_px=wrist_px[i:i + chunk], timestamps_s=t[i:i + chunk],
                           shoulder_in_camera_m=scene.shoulder_in_camera_m) for i in range(0, frames, chunk)]
            session = {k: v for k, v in common.items() if k != "shoulder_in_camera_m"}
            start = time.perf_counter()
            chosen = np.full(frames, -1)
            stream_slots, e_all, w_all = np.full((frames, 4), -1), np.zeros((frames, 4, 3)), np.zeros((frames, 4, 3))
            plaus_all = np.zeros((frames, 4), bool)
            decoder = ""
            for r in client.track(camera, chunks, **session):
                decoder = r.decoder or decoder
                fin = r.is_final
                idx = r.frame_index[fin]
                chosen[idx] = r.chosen_slot[fin]
                cc = r.candidates
                stream_slots[idx] = cc.slot[fin]
                e_all[idx], w_all[idx] = cc.elbow_in_camera_m[fin], cc.wrist_in_camera_m[fin]
                plaus_all[idx] = cc.plausible[fin]
            seconds = time.perf_counter() - start
            results.append(_score(f"one stream (TrackSequence, {decoder}, {chunk} frames/chunk)", seconds, chosen,
                                  e_all, w_all, stream_slots, plaus_all, elbow_true, wrist_true))
    finally:
        stop(server, grace_s=2.0)
    out(f"{'path':<52} {'frames':>7} {'plausible':>9} {'err mm':>8} {'top-1':>7} {'frames/s':>10}")
    for r in results:
        out(f"{r.name:<52} {r.frames:>7d} {r.plausible:>9.1%} {r.error_mm:>8.1f} {r.top1:>7.1%} "
            f"{r.frames_per_s:>10.0f}")
    out("armpose demo: server stopped")
    return results


def register(sub) -> None:
    p = sub.add_parser("demo", help="start the server, send a synthetic gesture sequence through the client, summarise")
    p.add_argument("--frames", type=int, default=600, help="frames in the sequence (default %(default)s)")
    p.add_argument("--sigma-px", type=float, default=2.0, help="Gaussian keypoint noise [px] (default %(default)s)")
    p.add_argument("--seed", type=int, default=7, help="random seed (default %(default)s)")
    p.add_argument("--single-frames", type=int, default=200,
                   help="how many of the frames also go one by one through SolveFrame (default %(default)s)")
    p.add_argument("--chunk", type=int, default=30, help="frames per TrackSequence message (default %(default)s)")
    p.set_defaults(run=run)


def run(args) -> int:
    from armpose.cli._input import check_number
    from armpose.errors import InvalidInputError

    for flag, value, low in (("--frames", args.frames, 1), ("--single-frames", args.single_frames, 0),
                             ("--chunk", args.chunk, 1), ("--seed", args.seed, 0)):
        if not low <= value <= 10_000_000:
            raise InvalidInputError(flag, f"must be in {low}..10000000, got {value}")
    check_number(args.sigma_px, "--sigma-px", 0, 1e4)

    run_demo(frames=args.frames, sigma_px=args.sigma_px, seed=args.seed, single_frames=args.single_frames,
             chunk=args.chunk)
    return 0

"""Batch solver throughput vs the per-frame Pinocchio path, measured side by side.

Prints frames/s of the full pipeline (ray–sphere solve + IK of all branches + limits +
ranking) for the batch path (numpy preparation + the numba kernel) at two thread counts,
the latency of a single-frame call, the per-frame reference path, their ratio, and where
the batch path's time goes (cProfile, by stage).

    python benchmarks/solver.py [--frames 200000] [--repeats 5] [--single-calls 2000]
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import statistics
import time

import numpy as np

from armpose import ArmPose, SolveOptions
from armpose.batch import solve_batch
from armpose.reference import solve_frame
from armpose.runtime import tune_allocator
from armpose.synthetic import add_noise, random_postures, random_scene


def make_input(solver, n, seed=0, sigma=1.0):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    q = random_postures(rng, solver.spec, n)
    elbow, wrist = scene.points_in_camera(solver.spec, q)
    pe = add_noise(rng, scene.camera.project(elbow), sigma)
    pw = add_noise(rng, scene.camera.project(wrist), sigma)
    return scene.batch_input(pe, pw)


def median_rate(fn, frames, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return frames / statistics.median(times), statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--reference-frames", type=int, default=300)
    ap.add_argument("--single-calls", type=int, default=2000, help="calls timed for the N=1 latency")
    args = ap.parse_args()
    solver = ArmPose()
    options = SolveOptions(pixel_sigma_px=1.0)
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    print(f"machine: {platform.node()} · {os.cpu_count()} cores · {cpu} · numpy {np.__version__}")
    inp = make_input(solver, args.frames)
    t0 = time.perf_counter()
    solve_batch(solver.spec, make_input(solver, 1), options)  # warm-up: compiles the kernel or loads its cache
    print(f"first call: {time.perf_counter() - t0:.2f} s (numba compiles armpose.kernel, or loads it from __pycache__)")
    solve_batch(solver.spec, inp, options)
    print(f"\n{'path':<34}{'frames':>9}{'threads':>8}{'frames/s':>14}{'µs/frame':>10}")
    results = {}
    for tuned in (False, True):
        if tuned:  # as `armpose serve` runs it: glibc keeps freed memory (the outputs) for reuse (armpose.runtime)
            tune_allocator()
        label = "batch, allocator tuned (serve)" if tuned else "batch (numba kernel)"
        for threads in (1, 2):
            rate, _ = median_rate(lambda: solve_batch(solver.spec, inp, options, threads=threads), args.frames,
                                  args.repeats)
            results[(tuned, threads)] = rate
            print(f"{label:<34}{args.frames:>9}{threads:>8}{rate:>14,.0f}{1e6 / rate:>10.2f}")
    one = make_input(solver, 1, seed=2)
    latency = []
    for _ in range(args.single_calls):
        t0 = time.perf_counter()
        solve_batch(solver.spec, one, options)
        latency.append(time.perf_counter() - t0)
    print(f"{'batch, single frame (N=1), median':<34}{1:>9}{1:>8}{1 / statistics.median(latency):>14,.0f}"
          f"{1e6 * statistics.median(latency):>10.2f}")
    small = make_input(solver, args.reference_frames, seed=1)
    rate_ref, _ = median_rate(lambda: [solve_frame(solver.kinematics, small, i, options) for i in range(small.n)],
                              small.n, 3)
    print(f"{'per-frame (Pinocchio reference)':<34}{small.n:>9}{1:>8}{rate_ref:>14,.0f}{1e6 / rate_ref:>10.2f}")
    best = max(results.values())
    print(f"\nratio batch / per-frame: {best / rate_ref:,.0f}×   (target: batch ≥ 1,000,000 frames/s; "
          f"reached {best:,.0f})")

    prof = cProfile.Profile()
    prof.enable()
    solve_batch(solver.spec, inp, options, threads=1)
    prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values())
    rows = sorted(((v[2], f"{k[2]} ({os.path.basename(k[0])})") for k, v in stats.stats.items()), reverse=True)[:10]
    print("\nwhere the batch path's time goes (self time, 1 thread):")
    for t, name in rows:
        print(f"  {100 * t / total:5.1f}%  {name}")


if __name__ == "__main__":
    main()

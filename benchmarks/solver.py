"""Batch solver throughput vs the per-frame Pinocchio path, measured side by side.

Prints frames/s of the full pipeline (ray–sphere solve + IK of all branches + limits +
ranking) for the batch path (numpy preparation + the numba kernel) at two thread counts,
the latency of a single-frame call, the per-frame reference path, their ratio, and where
the batch path's time goes (cProfile, by stage).

    python benchmarks/solver.py [--frames 200000] [--repeats 5] [--single-calls 2000]
    python benchmarks/solver.py --against /tmp/before [--rounds 3]

``--against TREE`` measures this checkout and another source tree (e.g. a ``git worktree``
of an older commit) side by side in one run: each round runs both, alternately, in child
processes (``PYTHONPATH=TREE/server:TREE/client``), and the medians over the rounds are
printed with their ratio, so that the load of a shared machine falls on both alike.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from armpose import ArmPose, SolveOptions
from armpose.runtime import tune_allocator
from armpose.synthetic import add_noise, random_postures, random_scene

try:
    from armpose.solver.batch import solve_batch
except ImportError:  # a tree from before armpose.solver (benchmarked with --against)
    from armpose.batch import solve_batch

REPO = Path(__file__).resolve().parents[1]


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


def measure(frames: int, repeats: int, single_calls: int) -> dict[str, float]:
    """The figures compared by ``--against``: frames/s of the batch path (1 and 2 threads,
    with and without covariances) and the N = 1 latency [µs]."""
    solver = ArmPose()
    options = SolveOptions(pixel_sigma_px=1.0)
    inp = make_input(solver, frames)
    solve_batch(solver.spec, make_input(solver, 1), SolveOptions(covariance=True))  # compile / load the kernels
    out = {}
    cpu = []
    for _ in range(repeats):  # CPU time: what a loaded, shared machine disturbs least
        t0 = time.process_time()
        solve_batch(solver.spec, inp, options, threads=1)
        cpu.append(time.process_time() - t0)
    out["batch CPU µs/frame, 1 thread"] = 1e6 * statistics.median(cpu) / frames
    for threads in (1, 2):
        out[f"batch frames/s, {threads} thread(s)"] = median_rate(
            lambda: solve_batch(solver.spec, inp, options, threads=threads), frames, repeats)[0]
    cov = SolveOptions(pixel_sigma_px=1.0, covariance=True)
    small = make_input(solver, frames // 4, seed=3)
    out["batch + covariance frames/s, 2 threads"] = median_rate(
        lambda: solve_batch(solver.spec, small, cov, threads=2), small.n, repeats)[0]
    one = make_input(solver, 1, seed=2)
    latency = []
    for _ in range(single_calls):
        t0 = time.perf_counter()
        solve_batch(solver.spec, one, options)
        latency.append(time.perf_counter() - t0)
    out["single frame (N=1) µs"] = 1e6 * statistics.median(latency)
    return out


def against(tree: Path, args) -> None:
    """Side-by-side medians of :func:`measure` for this checkout and ``tree``."""
    trees = {"this tree": REPO, "other": tree.resolve()}
    runs: dict[str, list[dict]] = {name: [] for name in trees}
    for r in range(args.rounds):
        for name, root in (trees.items() if r % 2 == 0 else reversed(trees.items())):
            env = {**os.environ, "PYTHONPATH": f"{root / 'server'}:{root / 'client'}:{root / 'proto' / 'python'}"}
            cmd = [sys.executable, __file__, "--json", "--frames", str(args.frames), "--repeats", str(args.repeats),
                   "--single-calls", str(args.single_calls)]
            done = subprocess.run(cmd, env=env, cwd="/", capture_output=True, text=True, check=True)
            runs[name].append(json.loads(done.stdout.strip().splitlines()[-1]))
    print(f"{args.rounds} rounds, {args.frames} frames, median of {args.repeats} per round; other = {tree}")
    print(f"{'figure':<42}{'this tree':>14}{'other':>14}{'this/other':>12}")
    for key in runs["this tree"][0]:
        a = statistics.median(r[key] for r in runs["this tree"])
        b = statistics.median(r[key] for r in runs["other"])
        print(f"{key:<42}{a:>14,.3f}{b:>14,.3f}{a / b:>12.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--reference-frames", type=int, default=300)
    ap.add_argument("--single-calls", type=int, default=2000, help="calls timed for the N=1 latency")
    ap.add_argument("--against", type=Path, help="another source tree to measure side by side")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of --against (default %(default)s)")
    ap.add_argument("--json", action="store_true", help="print measure()'s figures as one JSON line")
    args = ap.parse_args()
    if args.json:
        print(json.dumps(measure(args.frames, args.repeats, args.single_calls)))
        return
    if args.against:
        against(args.against, args)
        return
    sys.path.insert(0, str(REPO / "tests"))
    from oracle.reference import solve_frame  # the per-frame oracle lives with the tests

    solver = ArmPose()
    options = SolveOptions(pixel_sigma_px=1.0)
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    print(f"machine: {platform.node()} · {os.cpu_count()} cores · {cpu} · numpy {np.__version__}")
    inp = make_input(solver, args.frames)
    t0 = time.perf_counter()
    solve_batch(solver.spec, make_input(solver, 1), options)  # warm-up: compiles the kernel or loads its cache
    print(f"first call: {time.perf_counter() - t0:.2f} s (numba compiles armpose.solver.kernel, or loads it from __pycache__)")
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
    print(f"{'per-frame (Pinocchio oracle)':<34}{small.n:>9}{1:>8}{rate_ref:>14,.0f}{1e6 / rate_ref:>10.2f}")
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

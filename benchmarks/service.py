#!/usr/bin/env python3
"""Service throughput and latency next to the in-process library, in one run.

    python benchmarks/service.py [--frames 100000] [--calls 2000] [--chunk 256] [--repeats 3]
    python benchmarks/service.py --compare-tree /tmp/before   # before/after: another checkout's server

Prints: unary SolveFrame latency p50/p99 next to the gRPC floor (a health Check on the
same server) and the in-process solve; SolveBatch frames/s with raw-bytes and
packed-double arrays (best candidate only and all candidates); TrackSequence frames/s;
each with the in-process library's figure and the ratio. A "transport only" column
replays the same request and answer sizes through a server that parses the request
and returns a precomputed answer (no solving), so the gRPC + protobuf cost is seen
apart from the solver's. The servers run in a child process (``--in-process``: this
one); both processes tune the allocator as ``armpose serve`` does (armpose.runtime).

Every figure is the median of ``--repeats`` runs (the machine is shared: single runs
vary by ±20 %). Latencies interleave the SolveFrame, floor and library calls, so the
three see the same load.
"""

from __future__ import annotations

import argparse
import asyncio
import multiprocessing
import os
import subprocess
import sys
import time
from concurrent import futures
from pathlib import Path

import grpc
import numpy as np

from armpose import ArmPose, Frame, Shoulder, SolveOptions, SolveRequest
from armpose.model.spec import load_model
from armpose.runtime import tune_allocator
from armpose.service import create_server, stop
from armpose.sequence import OnlineDecoder
from armpose.synthetic import add_noise, gesture_sequence, random_scene
from armpose_client import ArmPoseClient, Camera
from armpose_client.client import _frames_proto
from armpose_proto.v1 import armpose_service_pb2 as api

MAX_BYTES = 512 * 1024 * 1024
CHANNEL_OPTIONS = [("grpc.max_receive_message_length", MAX_BYTES), ("grpc.max_send_message_length", MAX_BYTES)]


def _data(n: int, seed: int = 0):
    """A synthetic gesture of ``n`` frames: spec, scene, timestamps, noisy elbow and wrist pixels."""
    rng = np.random.default_rng(seed)
    spec, scene = load_model(), random_scene(rng)
    t, q = gesture_sequence(rng, spec, n)
    elbow_px, wrist_px = (add_noise(rng, scene.camera.project(p), 1.0) for p in scene.points_in_camera(spec, q))
    return spec, scene, t, elbow_px, wrist_px


def _seconds(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def _median_seconds(fn, repeats: int) -> float:
    """Median wall time of ``repeats`` calls of ``fn`` [s]."""
    return float(np.median([_seconds(fn) for _ in range(repeats)]))


def _solver_name() -> str:
    return "numba kernel (armpose.solver.kernel)"


# --- servers ----------------------------------------------------------------------------

def _servers(max_bytes: int):
    """The real server and a transport-only one whose SolveBatch parses the request and
    returns the real servicer's answer to the first request of that shape (cached)."""
    from armpose.service.servicer import ArmPoseServicer, ServiceLimits

    limits = ServiceLimits(max_message_bytes=max_bytes, max_batch_frames=10 ** 7)
    real, port = create_server("127.0.0.1:0", max_workers=2, limits=limits)
    servicer, cache = ArmPoseServicer(limits=limits), {}

    class _Ctx:
        def time_remaining(self):
            return None

    def handler(request_bytes, context):
        req = api.SolveBatchRequest.FromString(request_bytes)
        key = (req.frames.elbow_px.shape[0], req.selection, req.response_encoding)
        if key not in cache:
            cache[key] = asyncio.run(servicer.SolveBatch(request_bytes, _Ctx())).SerializeToString()
        return cache[key]

    generic = grpc.method_handlers_generic_handler("armpose.v1.ArmPose", {
        "SolveBatch": grpc.unary_unary_rpc_method_handler(handler)})
    echo = grpc.server(futures.ThreadPoolExecutor(4), options=CHANNEL_OPTIONS)
    echo.add_generic_rpc_handlers((generic,))
    echo_port = echo.add_insecure_port("127.0.0.1:0")
    echo.start()
    return real, port, echo, echo_port


def _child(conn, max_bytes: int) -> None:
    tune_allocator()  # as `armpose serve` does (armpose.runtime)
    real, port, echo, echo_port = _servers(max_bytes)
    conn.send((port, echo_port))
    conn.recv()
    echo.stop(0)
    stop(real, 1.0)


# --compare-tree: the server of another checkout (e.g. `git worktree add /tmp/before
# 9f9b3e4`) in its own process, next to this tree's, both driven by this tree's client.
_TREE_SERVER = r"""
import sys
from armpose.runtime import tune_allocator
tune_allocator()
import armpose
from armpose.service import create_server
server, port = create_server("127.0.0.1:0", max_message_bytes=%d, max_batch_frames=10 ** 7)
print(port, armpose.__file__, flush=True)
sys.stdin.readline()
"""


def _tree_server(path: str):
    """(process, port) of the server of the checkout at ``path``."""
    env = dict(os.environ, PYTHONPATH=f"{path}/server:{path}/client")
    proc = subprocess.Popen([sys.executable, "-c", _TREE_SERVER % MAX_BYTES], env=env, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, cwd=path)
    port, where = proc.stdout.readline().split()
    assert where.startswith(str(Path(path).resolve())), f"{path}: imported {where}"
    return proc, int(port)


def _compare_trees(before: str, camera, common, elbow_px, wrist_px, t, args) -> None:
    """SolveFrame latency, SolveBatch and TrackSequence frames/s of two checkouts' servers,
    calls interleaved (each figure the median of ``--repeats`` runs)."""
    here = str(Path(__file__).resolve().parents[1])
    running = [(name, *_tree_server(path)) for name, path in (("before", before), ("after", here))]
    clients = {name: ArmPoseClient(f"127.0.0.1:{port}", timeout_s=600, options=CHANNEL_OPTIONS)
               for name, _, port in running}
    fns = {}
    for name, c in clients.items():
        fns[(name, "SolveFrame")] = lambda i, c=c: c.solve_frame(camera, elbow_px[i % 1000], wrist_px[i % 1000],
                                                                 **common)
        fns[(name, "floor")] = lambda i, c=c: c.health()
    lat = _median_latencies(fns, max(args.calls, 2000), args.repeats)
    n = args.frames
    chunks = [dict(elbow_px=elbow_px[a:a + args.chunk], wrist_px=wrist_px[a:a + args.chunk],
                   timestamps_s=t[a:a + args.chunk], **{k: v for k, v in common.items() if k == "shoulder_in_camera_m"})
              for a in range(0, args.stream_frames, args.chunk)]
    shared = {k: v for k, v in common.items() if k != "shoulder_in_camera_m"}
    viterbi = chunks[:max(1, args.viterbi_frames // args.chunk)]
    m = sum(len(ch["timestamps_s"]) for ch in viterbi)
    for c in clients.values():  # warm-up: a server compiles the decoder's kernels on first use
        list(c.track(camera, viterbi[:2], decoder="viterbi", **shared))
        c.solve_batch(camera, elbow_px[:1000], wrist_px[:1000], **common)
    rates: dict = {}
    for _ in range(args.repeats):
        for name, c in clients.items():
            for best in (True, False):
                s = _seconds(lambda: c.solve_batch(camera, elbow_px[:n], wrist_px[:n], best_only=best, **common))
                rates.setdefault((name, f"SolveBatch bytes, {'best' if best else 'all 4'}"), []).append(n / s)
            s = _seconds(lambda: list(c.track(camera, chunks, decoder="single", best_only=True, **shared)))
            rates.setdefault((name, f"TrackSequence single, best, {args.chunk}-frame chunks"), []).append(
                args.stream_frames / s)
            s = _seconds(lambda: list(c.track(camera, viterbi, decoder="viterbi", best_only=True, **shared)))
            rates.setdefault((name, "TrackSequence viterbi, best"), []).append(m / s)
    print(f"\nbefore ({before}) / after (this tree), side by side in one run, calls interleaved, "
          f"median of {args.repeats}:")
    print(f"  {'figure':<44} {'before':>12} {'after':>12}")
    for what in ("SolveFrame", "floor"):
        for q, label in ((0, "p50"), (1, "p99")):
            print(f"  {what + ' ' + label + ' [ms]':<44} {lat[('before', what)][q]:>12.3f} {lat[('after', what)][q]:>12.3f}")
    for key in dict.fromkeys(k for _, k in rates):
        print(f"  {key + ' [frames/s]':<44} {np.median(rates[('before', key)]):>12,.0f} "
              f"{np.median(rates[('after', key)]):>12,.0f}")
    for c in clients.values():
        c.close()
    for _, proc, _ in running:
        proc.stdin.close()
        proc.kill()
        proc.wait(10)


# --- measurements -----------------------------------------------------------------------

def _latencies(fns: dict, calls: int, warmup: int = 300) -> dict[str, np.ndarray]:
    """p50 and p99 [ms] of each ``fn(i)``; the functions take turns call by call (the
    order alternating), so a change in the machine's load hits them all alike."""
    names = list(fns)
    for i in range(warmup):
        for name in names:
            fns[name](i)
    out = {name: np.empty(calls) for name in names}
    for i in range(calls):
        for name in (names if i % 2 == 0 else names[::-1]):
            start = time.perf_counter()
            fns[name](i)
            out[name][i] = time.perf_counter() - start
    return {name: np.percentile(v, [50, 99]) * 1e3 for name, v in out.items()}


def _median_latencies(fns: dict, calls: int, repeats: int) -> dict[str, np.ndarray]:
    runs = [_latencies(fns, calls) for _ in range(repeats)]
    return {name: np.median([r[name] for r in runs], axis=0) for name in fns}


def _unary(client, arm, camera, common, scene, elbow_px, wrist_px, calls: int, repeats: int) -> None:
    req = SolveRequest(scene.camera, [Frame(elbow_px[0], wrist_px[0],
                                            Shoulder("position", position_in_camera_m=scene.shoulder_in_camera_m))],
                       upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m,
                       R_camera_body=scene.R_camera_body)
    got = _median_latencies({
        "service": lambda i: client.solve_frame(camera, elbow_px[i % 1000], wrist_px[i % 1000], **common),
        "floor": lambda i: client.health(),
        "library": lambda i: arm.solve(req)}, calls, repeats)
    (p50, p99), (f50, f99), (l50, l99) = got["service"], got["floor"], got["library"]
    print(f"SolveFrame unary latency, {calls} calls per run after 300 warm-up calls, median of {repeats} runs: "
          f"p50 {p50:.3f} ms, p99 {p99:.3f} ms")
    print(f"  gRPC floor (grpc.health.v1 Check, an empty unary on the same server): p50 {f50:.3f} ms, "
          f"p99 {f99:.3f} ms")
    print(f"  in-process ArmPose.solve of one frame: p50 {l50:.3f} ms, p99 {l99:.3f} ms; service/library p50 "
          f"{p50 / l50:.1f}x, service - floor p50 {p50 - f50:.3f} ms")


def _batch(client, echo_client, arm, scene, camera, common, e, w, repeats: int) -> None:
    n = len(e)
    inp = scene.batch_input(e, w)
    arm.solve_arrays(inp, SolveOptions())
    lib_s = _median_seconds(lambda: arm.solve_arrays(inp, SolveOptions()), repeats)
    print(f"\nSolveBatch, {n} frames per call, median of {repeats} calls (in-process solve_arrays: "
          f"{n / lib_s:,.0f} frames/s)")
    print(f"{'encoding':<8} {'answer':<7} {'req MB':>7} {'ans MB':>7} {'service f/s':>12} {'service/lib':>11} "
          f"{'transport-only f/s':>19}")
    for packed in (False, True):
        for best_only in (True, False):
            times = {}
            for name, c in (("service", client), ("echo", echo_client)):
                def call(c=c):
                    c.solve_batch(camera, e, w, best_only=best_only, packed=packed, **common)
                call()  # warm-up (fills the echo server's cache)
                times[name] = _median_seconds(call, repeats)
            req_msg = api.SolveBatchRequest()
            _frames_proto(req_msg.frames, packed, elbow_px=e, wrist_px=w,
                          shoulder_in_camera_m=scene.shoulder_in_camera_m)
            ans = client.stub.SolveBatch(api.SolveBatchRequest(
                camera=camera.to_proto(), frames=req_msg.frames, selection=1 if best_only else 2,
                response_encoding=2 if packed else 1), timeout=600).ByteSize()
            print(f"{'packed' if packed else 'bytes':<8} {'best' if best_only else 'all 4':<7} "
                  f"{req_msg.ByteSize() / 1e6:>7.2f} {ans / 1e6:>7.2f} {n / times['service']:>12,.0f} "
                  f"{lib_s / times['service']:>10.2f}x {n / times['echo']:>19,.0f}")


def _streams(client, arm, spec, scene, camera, common, t, elbow_px, wrist_px, args) -> None:
    session = {k: v for k, v in common.items() if k != "shoulder_in_camera_m"}

    def stream_chunks(m):
        return [dict(elbow_px=elbow_px[i:min(i + args.chunk, m)], wrist_px=wrist_px[i:min(i + args.chunk, m)],
                     timestamps_s=t[i:min(i + args.chunk, m)], shoulder_in_camera_m=scene.shoulder_in_camera_m)
                for i in range(0, m, args.chunk)]

    print(f"\nTrackSequence, chunks of {args.chunk} frames, median of {args.repeats} streams:")
    for decoder in ("single", "viterbi"):
        m = args.stream_frames if decoder == "single" else args.viterbi_frames
        chunks = stream_chunks(m)
        # Warm-up: the server compiles the decoder's kernels on their first use.
        list(client.track(camera, chunks[:2], decoder=decoder, **session))
        for best_only in (True, False):
            def service():
                got = sum(int(r.is_final.sum()) for r in client.track(camera, chunks, decoder=decoder,
                                                                       best_only=best_only, **session))
                assert got == m, (got, m)

            def library():
                dec = OnlineDecoder(spec, "viterbi", 5) if decoder == "viterbi" else None
                for ch in chunks:
                    sol = arm.solve_arrays(scene.batch_input(ch["elbow_px"], ch["wrist_px"]))
                    if dec is not None:
                        dec.push(sol, ch["timestamps_s"])
                if dec is not None:
                    dec.finish()

            library()
            svc_s, lib_s = _median_seconds(service, args.repeats), _median_seconds(library, args.repeats)
            print(f"  decoder {decoder:<8} {'best' if best_only else 'all 4':<6} {m:>6} frames: {m / svc_s:>9,.0f} f/s "
                  f"(in-process solve{' + OnlineDecoder' if decoder == 'viterbi' else ''} of the same chunks: "
                  f"{m / lib_s:,.0f} frames/s; service/library {lib_s / svc_s:.2f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000, help="frames per SolveBatch call")
    parser.add_argument("--calls", type=int, default=2000, help="SolveFrame calls per latency run (>= 2000)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure; the median is printed")
    parser.add_argument("--chunk", type=int, default=256, help="frames per TrackSequence message")
    parser.add_argument("--stream-frames", type=int, default=20_000, help="frames through TrackSequence")
    parser.add_argument("--viterbi-frames", type=int, default=2_000,
                        help="frames through TrackSequence with the (slower) Viterbi decoder")
    parser.add_argument("--in-process", action="store_true",
                        help="run the servers in this process (default: a child process, as a real deployment)")
    parser.add_argument("--compare-tree", metavar="PATH",
                        help="only compare this tree's server with the one of the checkout at PATH (before/after)")
    args = parser.parse_args()
    tune_allocator()  # the library figures get the server's allocator setting
    spec, scene, t, elbow_px, wrist_px = _data(max(args.frames, args.stream_frames))
    arm = ArmPose(spec)
    camera = Camera(scene.camera.fx_px, scene.camera.fy_px, scene.camera.cx_px, scene.camera.cy_px)
    common = dict(shoulder_in_camera_m=scene.shoulder_in_camera_m, rotation_camera_body=scene.R_camera_body,
                  upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m)
    if args.compare_tree:
        _compare_trees(args.compare_tree, camera, common, elbow_px, wrist_px, t, args)
        return
    if args.in_process:
        real, port, echo, echo_port = _servers(MAX_BYTES)
    else:
        ctx = multiprocessing.get_context("spawn")
        parent, child_conn = ctx.Pipe()
        proc = ctx.Process(target=_child, args=(child_conn, MAX_BYTES), daemon=True)
        proc.start()
        port, echo_port = parent.recv()
    print(f"servers: {'this process' if args.in_process else 'a child process'}; solver: {_solver_name()}; "
          f"client, servers and solver share the machine's cores")
    client = ArmPoseClient(f"127.0.0.1:{port}", timeout_s=600, options=CHANNEL_OPTIONS)
    echo_client = ArmPoseClient(f"127.0.0.1:{echo_port}", timeout_s=600, options=CHANNEL_OPTIONS)
    try:
        _unary(client, arm, camera, common, scene, elbow_px, wrist_px, max(args.calls, 2000), args.repeats)
        _batch(client, echo_client, arm, scene, camera, common, elbow_px[:args.frames], wrist_px[:args.frames],
               args.repeats)
        _streams(client, arm, spec, scene, camera, common, t, elbow_px, wrist_px, args)
    finally:
        client.close()
        echo_client.close()
        if args.in_process:
            echo.stop(0)
            stop(real, 1.0)
        else:
            parent.send("stop")
            proc.join(10)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Service throughput and latency next to the in-process library, in one run.

    python benchmarks/service.py [--frames 100000] [--calls 2000] [--chunk 256] [--repeats 3]
    python benchmarks/service.py --compare-servers     # also: gRPC server settings side by side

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
import time
from concurrent import futures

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
    rng = np.random.default_rng(seed)
    spec = load_model()
    scene = random_scene(rng)
    t, q = gesture_sequence(rng, spec, n)
    e, w = scene.points_in_camera(spec, q)
    cam = scene.camera
    return spec, scene, t, add_noise(rng, cam.project(e), 1.0), add_noise(rng, cam.project(w), 1.0)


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

    real, port = create_server("127.0.0.1:0", max_workers=8, max_message_bytes=max_bytes, max_batch_frames=10 ** 7)
    servicer, cache = ArmPoseServicer(limits=ServiceLimits(10 ** 7, max_bytes)), {}

    class _Ctx:
        def time_remaining(self):
            return None

    class _Call:
        frames = 0

        def check_deadline(self):
            pass

    def handler(request_bytes, context):
        req = api.SolveBatchRequest.FromString(request_bytes)
        key = (req.frames.elbow_px.shape[0], req.selection, req.response_encoding)
        if key not in cache:
            cache[key] = ArmPoseServicer.SolveBatch.__wrapped__(servicer, req, _Ctx(), _Call()).SerializeToString()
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


# Server settings compared by --compare-servers: (name, grpc options, worker threads); the
# first is what create_server uses. "aio" is a grpc.aio server running the same servicer's
# SolveFrame on its event loop (happy path only: a prototype to measure, not a server).
SERVER_VARIANTS = (
    ("sync (create_server)", (), 16),
    ("sync, optimization_target=latency", (("grpc.optimization_target", "latency"),), 16),
    ("sync, 2 worker threads", (), 2),
    ("sync, so_reuseport=1", (("grpc.so_reuseport", 1),), 16),
    ("aio, handler on the event loop", None, 0),
)


def _variant_child(conn, options, workers: int) -> None:
    tune_allocator()
    if options is None:
        asyncio.run(_aio_server(conn))
        return
    server, port = create_server("127.0.0.1:0", max_workers=workers, grpc_options=options)
    conn.send(port)
    conn.recv()
    stop(server, 0.5)


async def _aio_server(conn) -> None:
    from grpc_health.v1 import health, health_pb2, health_pb2_grpc

    from armpose.service.servicer import ArmPoseServicer

    servicer = ArmPoseServicer()

    async def solve_frame(request, context):
        return servicer.SolveFrame(request, context)

    server = grpc.aio.server()
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler("armpose.v1.ArmPose", {
        "SolveFrame": grpc.unary_unary_rpc_method_handler(
            solve_frame, request_deserializer=api.SolveFrameRequest.FromString,
            response_serializer=lambda r: r.SerializeToString())}),))
    health_servicer = health.aio.HealthServicer()
    health_pb2_grpc.add_HealthServicer_to_server(health_servicer, server)
    port = server.add_insecure_port("127.0.0.1:0")
    await server.start()
    await health_servicer.set("", health_pb2.HealthCheckResponse.SERVING)
    conn.send(port)
    await asyncio.get_running_loop().run_in_executor(None, conn.recv)
    await server.stop(0.5)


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


def _compare_servers(camera, common, elbow_px, wrist_px, calls: int, repeats: int) -> None:
    """SolveFrame and floor latency of each of SERVER_VARIANTS, every server in its own
    child process, all measured in one interleaved loop."""
    ctx = multiprocessing.get_context("spawn")
    running = []
    for name, options, workers in SERVER_VARIANTS:
        parent, child_conn = ctx.Pipe()
        proc = ctx.Process(target=_variant_child, args=(child_conn, options, workers), daemon=True)
        proc.start()
        running.append((name, proc, parent, ArmPoseClient(f"127.0.0.1:{parent.recv()}")))
    fns = {}
    for name, _, _, c in running:
        fns[(name, "SolveFrame")] = lambda i, c=c: c.solve_frame(camera, elbow_px[i % 1000], wrist_px[i % 1000],
                                                                 **common)
        fns[(name, "floor")] = lambda i, c=c: c.health()
    got = _median_latencies(fns, calls, repeats)
    print(f"\ngRPC server settings side by side ({calls} calls per run, interleaved, median of {repeats} runs):")
    print(f"  {'server':<36} {'SolveFrame p50':>14} {'p99':>7} {'floor p50':>10} {'p99':>7}  [ms]")
    for name, proc, parent, c in running:
        (p50, p99), (f50, f99) = got[(name, "SolveFrame")], got[(name, "floor")]
        print(f"  {name:<36} {p50:>14.3f} {p99:>7.3f} {f50:>10.3f} {f99:>7.3f}")
        c.close()
        parent.send("stop")
        proc.join(10)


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
    parser.add_argument("--compare-servers", action="store_true",
                        help="also measure gRPC server settings (and a grpc.aio server) side by side")
    args = parser.parse_args()
    tune_allocator()  # the library figures get the server's allocator setting
    spec, scene, t, elbow_px, wrist_px = _data(max(args.frames, args.stream_frames))
    arm = ArmPose(spec)
    camera = Camera(scene.camera.fx_px, scene.camera.fy_px, scene.camera.cx_px, scene.camera.cy_px)
    common = dict(shoulder_in_camera_m=scene.shoulder_in_camera_m, rotation_camera_body=scene.R_camera_body,
                  upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m)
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
    if args.compare_servers:
        _compare_servers(camera, common, elbow_px, wrist_px, max(args.calls, 2000), args.repeats)


if __name__ == "__main__":
    main()

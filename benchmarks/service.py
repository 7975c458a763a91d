#!/usr/bin/env python3
"""Service throughput and latency next to the in-process library, in one run.

    python benchmarks/service.py [--frames 100000] [--calls 2000] [--chunk 256]

Prints: unary SolveFrame latency p50/p99; SolveBatch frames/s with raw-bytes and
packed-double arrays (best candidate only and all candidates); TrackSequence frames/s;
each with the in-process library's figure and the ratio. A "transport only" column
replays the same request and answer sizes through a server that parses the request
and returns a precomputed answer (no solving), so the gRPC + protobuf cost is seen
apart from the solver's. Server and client share this process (and the machine's cores).
"""

from __future__ import annotations

import argparse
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


def _data(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    spec = load_model()
    scene = random_scene(rng)
    t, q = gesture_sequence(rng, spec, n)
    e, w = scene.points_in_camera(spec, q)
    cam = scene.camera
    return spec, scene, t, add_noise(rng, cam.project(e), 1.0), add_noise(rng, cam.project(w), 1.0)


def _best_of(fn, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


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
    echo = grpc.server(futures.ThreadPoolExecutor(4), options=[("grpc.max_receive_message_length", max_bytes),
                                                               ("grpc.max_send_message_length", max_bytes)])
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000, help="frames per SolveBatch call")
    parser.add_argument("--calls", type=int, default=2000, help="SolveFrame calls for the latency (>= 2000)")
    parser.add_argument("--chunk", type=int, default=256, help="frames per TrackSequence message")
    parser.add_argument("--stream-frames", type=int, default=20_000, help="frames through TrackSequence")
    parser.add_argument("--viterbi-frames", type=int, default=2_000,
                        help="frames through TrackSequence with the (slower) Viterbi decoder")
    parser.add_argument("--in-process", action="store_true",
                        help="run the servers in this process (default: a child process, as a real deployment)")
    args = parser.parse_args()
    max_bytes = 512 * 1024 * 1024
    spec, scene, t, elbow_px, wrist_px = _data(max(args.frames, args.stream_frames))
    arm = ArmPose(spec)
    camera = Camera(scene.camera.fx, scene.camera.fy, scene.camera.cx, scene.camera.cy)
    common = dict(shoulder_in_camera_m=scene.shoulder_in_camera_m, rotation_camera_body=scene.rotation_camera_body,
                  upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m)
    if args.in_process:
        real, port, echo, echo_port = _servers(max_bytes)
    else:
        ctx = multiprocessing.get_context("spawn")
        parent, child_conn = ctx.Pipe()
        proc = ctx.Process(target=_child, args=(child_conn, max_bytes), daemon=True)
        proc.start()
        port, echo_port = parent.recv()
    print(f"servers: {'this process' if args.in_process else 'a child process'}; numpy solver shares the 2 cores")
    chan_opts = [("grpc.max_receive_message_length", max_bytes), ("grpc.max_send_message_length", max_bytes)]
    client = ArmPoseClient(f"127.0.0.1:{port}", timeout_s=600, options=chan_opts)
    try:
        # 1. unary latency
        req = SolveRequest(scene.camera, [Frame(elbow_px[0], wrist_px[0],
                                                Shoulder("position", position_in_camera_m=scene.shoulder_in_camera_m))],
                           upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m,
                           rotation_camera_body=scene.rotation_camera_body)
        def timed(fn, calls, warmup=300):
            for i in range(warmup):
                fn(i)
            out = np.empty(calls)
            for i in range(calls):
                s = time.perf_counter()
                fn(i)
                out[i] = time.perf_counter() - s
            return np.percentile(out, [50, 99]) * 1e3

        calls = max(args.calls, 2000)
        p50, p99 = timed(lambda i: client.solve_frame(camera, elbow_px[i % 1000], wrist_px[i % 1000], **common), calls)
        f50, f99 = timed(lambda i: client.health(), calls)
        l50, l99 = timed(lambda i: arm.solve(req), calls)
        print(f"SolveFrame unary latency over {calls} calls (after 300 warm-up calls): p50 {p50:.3f} ms, "
              f"p99 {p99:.3f} ms")
        print(f"  gRPC floor (grpc.health.v1 Check, an empty unary on the same server): p50 {f50:.3f} ms, "
              f"p99 {f99:.3f} ms")
        print(f"  in-process ArmPose.solve of one frame: p50 {l50:.3f} ms, p99 {l99:.3f} ms; "
              f"service/library p50 {p50 / l50:.1f}x, service - floor p50 {p50 - f50:.3f} ms")

        # 2. batch
        n = args.frames
        e, w = elbow_px[:n], wrist_px[:n]
        inp = scene.batch_input(e, w)
        lib_s = _best_of(lambda: arm.solve_arrays(inp, SolveOptions()))
        print(f"\nSolveBatch, {n} frames per call (in-process solve_arrays: {n / lib_s:,.0f} frames/s)")
        print(f"{'encoding':<8} {'answer':<7} {'req MB':>7} {'ans MB':>7} {'service f/s':>12} {'service/lib':>11} "
              f"{'transport-only f/s':>19}")
        with ArmPoseClient(f"127.0.0.1:{echo_port}", timeout_s=600, options=chan_opts) as echo_client:
            for packed in (False, True):
                for best_only in (True, False):
                    sizes = {}
                    for name, c in (("service", client), ("echo", echo_client)):
                        def call(c=c):
                            c.solve_batch(camera, e, w, best_only=best_only, packed=packed, **common)
                        call()  # warm-up (fills the echo server's cache)
                        sizes[name] = _best_of(call)
                    req_msg = api.SolveBatchRequest()
                    _frames_proto(req_msg.frames, packed, elbow_px=e, wrist_px=w,
                                  shoulder_in_camera_m=scene.shoulder_in_camera_m)
                    ans = client.stub.SolveBatch(api.SolveBatchRequest(
                        camera=camera.to_proto(), frames=req_msg.frames, selection=1 if best_only else 2,
                        response_encoding=2 if packed else 1), timeout=600).ByteSize()
                    print(f"{'packed' if packed else 'bytes':<8} {'best' if best_only else 'all 4':<7} "
                          f"{req_msg.ByteSize() / 1e6:>7.2f} {ans / 1e6:>7.2f} {n / sizes['service']:>12,.0f} "
                          f"{lib_s / sizes['service']:>10.2f}x {n / sizes['echo']:>19,.0f}")

        # 3. stream
        session = {k: v for k, v in common.items() if k != "shoulder_in_camera_m"}

        def stream_chunks(m):
            return [dict(elbow_px=elbow_px[i:min(i + args.chunk, m)], wrist_px=wrist_px[i:min(i + args.chunk, m)],
                         timestamps_s=t[i:min(i + args.chunk, m)], shoulder_in_camera_m=scene.shoulder_in_camera_m)
                    for i in range(0, m, args.chunk)]

        print(f"\nTrackSequence, chunks of {args.chunk} frames:")
        for decoder in ("single", "viterbi"):
            m = args.stream_frames if decoder == "single" else args.viterbi_frames
            chunks = stream_chunks(m)
            for best_only in (True, False):
                s = time.perf_counter()
                got = sum(int(r.is_final.sum()) for r in client.track(camera, chunks, decoder=decoder,
                                                                       best_only=best_only, **session))
                svc_s = time.perf_counter() - s
                assert got == m, (got, m)
                s = time.perf_counter()
                dec = OnlineDecoder(spec, "viterbi", 5) if decoder == "viterbi" else None
                for ch in chunks:
                    sol = arm.solve_arrays(scene.batch_input(ch["elbow_px"], ch["wrist_px"]))
                    if dec is not None:
                        dec.push(sol, ch["timestamps_s"])
                if dec is not None:
                    dec.finish()
                lib_s = time.perf_counter() - s
                print(f"  decoder {decoder:<8} {'best' if best_only else 'all 4':<6} {m:>6} frames: {m / svc_s:>9,.0f} f/s "
                      f"(in-process solve{' + OnlineDecoder' if dec else ''} of the same chunks: "
                      f"{m / lib_s:,.0f} frames/s; service/library {lib_s / svc_s:.2f}x)")
    finally:
        client.close()
        if args.in_process:
            echo.stop(0)
            stop(real, 1.0)
        else:
            parent.send("stop")
            proc.join(10)


if __name__ == "__main__":
    main()

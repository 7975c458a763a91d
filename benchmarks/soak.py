#!/usr/bin/env python3
"""Soak test of the gRPC service: many concurrent TrackSequence streams for minutes.

    python benchmarks/soak.py [--streams 64] [--duration-s 300] [--decoder viterbi]
    python benchmarks/soak.py --undecodable 16000       # RSS growth over undecodable requests

``armpose serve`` runs in a child process (127.0.0.1, an ephemeral port). Each of the
``--streams`` client tasks (one asyncio client) opens a stream, sends a random number
of frames (50-2000) in chunks of 8-64, checks the rows it gets back, closes it and
opens the next, until the duration is over. Checked per stream: every frame has exactly
one final row, final rows come in frame order, and a provisional row (at most one per
frame) comes before its final one. Printed: streams, frames, frames/s, lost /
duplicated / reordered frames, errors, and the server's RSS every ``--sample-s``
seconds with its spread after the warm-up (the first ``--warmup-s`` seconds).

``--undecodable N``: after ``--warmup-requests`` (16,000) undecodable requests of warm-up, N more (4 random bytes
each: unary calls over every unary rpc, and stream messages, first in their stream or,
with ``--after-config``, after a valid config); prints the server's RSS growth.
Exit status 1 when a frame was lost, duplicated or reordered, or RSS grew beyond the
bound (10 % after warm-up; 5 MB for --undecodable).
"""

from __future__ import annotations

import argparse
import asyncio
import random
import sys
import time

import grpc
import numpy as np

from armpose_proto.v1 import armpose_service_pb2 as api
from serve_child import rss_mb, start_server

PATH = "/armpose.v1.ArmPose/TrackSequence"
METHODS = [m.name for m in api.DESCRIPTOR.services_by_name["ArmPose"].methods]


def _array(msg, a, dtype: str) -> None:
    a = np.ascontiguousarray(a, dtype=dtype)
    msg.shape[:] = a.shape
    msg.data = a.tobytes()


def _config(decoder: str) -> bytes:
    config = api.TrackConfig(decoder=decoder, lag_frames=5, selection=1)  # BEST_ONLY
    config.camera.fx_px = config.camera.fy_px = 1400.0
    config.camera.cx_px, config.camera.cy_px = 960.0, 540.0
    return api.TrackSequenceRequest(config=config).SerializeToString()


def _chunk(rng: np.random.Generator, first: int, n: int) -> bytes:
    msg = api.TrackSequenceRequest()
    t = (first + np.arange(n)) / 30.0
    _array(msg.frames.elbow_px, rng.normal([900, 700], 5, (n, 2)) + 30 * np.sin(t)[:, None], "<f8")
    _array(msg.frames.wrist_px, rng.normal([880, 860], 5, (n, 2)) + 60 * np.cos(t)[:, None], "<f8")
    _array(msg.frames.shoulder_in_camera_m, [-0.1, 0.05, 2.5], "<f8")
    _array(msg.frames.timestamps_s, t, "<f8")
    return msg.SerializeToString()


def _ints(msg) -> np.ndarray:
    return np.frombuffer(msg.data, "<i4") if msg.data else np.asarray(msg.values, np.int32)


class Tally:
    def __init__(self) -> None:
        self.streams = self.frames = self.lost = self.duplicated = self.reordered = self.errors = 0
        self.error_kinds: dict[str, int] = {}


async def one_stream(channel, rng: np.random.Generator, config: bytes, tally: Tally) -> None:
    n = int(rng.integers(50, 2001))
    chunk = int(rng.integers(8, 65))

    async def messages():
        yield config
        for a in range(0, n, chunk):
            yield _chunk(rng, a, min(chunk, n - a))

    finals, provisional, seen_final = [], set(), set()
    bad_order = 0
    try:
        async for raw in channel.stream_stream(PATH)(messages(), timeout=600):
            answer = api.TrackSequenceResponse.FromString(raw)
            frames, is_final = _ints(answer.frame_index), _ints(answer.is_final).astype(bool)
            for f, fin in zip(frames.tolist(), is_final.tolist()):
                if fin:
                    finals.append(f)
                    seen_final.add(f)
                else:
                    if f in provisional or f in seen_final:
                        bad_order += 1
                    provisional.add(f)
    except grpc.aio.AioRpcError as err:
        tally.errors += 1
        tally.error_kinds[err.code().name] = tally.error_kinds.get(err.code().name, 0) + 1
        return
    tally.streams += 1
    tally.frames += n
    counts = np.bincount(np.asarray(finals, dtype=np.int64), minlength=n) if finals else np.zeros(n, int)
    tally.lost += int((counts[:n] == 0).sum())
    tally.duplicated += int((counts > 1).sum()) + int((counts[n:] > 0).sum())
    tally.reordered += int((np.diff(finals) <= 0).sum()) + bad_order if len(finals) > 1 else bad_order


async def soak(port: int, args, proc) -> int:
    tally = Tally()
    config = _config(args.decoder)
    channels = [grpc.aio.insecure_channel(f"127.0.0.1:{port}") for _ in range(max(1, args.streams // 16))]
    end = time.monotonic() + args.duration_s
    samples: list[tuple[float, float]] = []
    start = time.monotonic()

    async def worker(i: int):
        rng = np.random.default_rng(i)
        while time.monotonic() < end:
            await one_stream(channels[i % len(channels)], rng, config, tally)

    async def sampler():
        while time.monotonic() < end:
            samples.append((time.monotonic() - start, rss_mb(proc.pid)))
            await asyncio.sleep(args.sample_s)
        samples.append((time.monotonic() - start, rss_mb(proc.pid)))

    await asyncio.gather(sampler(), *(worker(i) for i in range(args.streams)))
    seconds = time.monotonic() - start
    for ch in channels:
        await ch.close()
    after = [r for t, r in samples if t >= args.warmup_s] or [samples[-1][1]]
    spread = (max(after) - min(after)) / min(after)
    print(f"{args.streams} concurrent streams, decoder {args.decoder}, {seconds:.0f} s: {tally.streams} streams, "
          f"{tally.frames} frames, {tally.frames / seconds:,.0f} frames/s")
    print(f"lost {tally.lost}, duplicated {tally.duplicated}, reordered {tally.reordered}, "
          f"failed streams {tally.errors} {tally.error_kinds}")
    print("server RSS [MB] every %g s: %s" % (args.sample_s, " ".join(f"{r:.0f}" for _, r in samples)))
    print(f"after the {args.warmup_s:g} s warm-up: min {min(after):.0f}, max {max(after):.0f} MB, "
          f"spread {100 * spread:.1f} % (bound 10 %)")
    ok = tally.lost == tally.duplicated == tally.reordered == tally.errors == 0 and spread <= 0.10
    return 0 if ok else 1


async def undecodable(port: int, args, proc) -> int:
    rng = random.Random(0)
    channel = grpc.aio.insecure_channel(f"127.0.0.1:{port}")
    config = _config("single")
    codes: dict[str, int] = {}

    unary = [m for m in METHODS if m != "TrackSequence"]

    async def one(i: int):
        bad = rng.randbytes(4)
        try:
            if i % 4:
                await channel.unary_unary(f"/armpose.v1.ArmPose/{unary[i % len(unary)]}")(bad, timeout=30)
            else:
                async def messages():
                    if args.after_config:
                        yield config
                    yield bad
                async for _ in channel.stream_stream(PATH)(messages(), timeout=30):
                    pass
            codes["OK"] = codes.get("OK", 0) + 1
        except grpc.aio.AioRpcError as err:
            codes[err.code().name] = codes.get(err.code().name, 0) + 1

    async def batch(count: int):
        for a in range(0, count, 200):
            await asyncio.gather(*(one(i) for i in range(a, min(a + 200, count))))

    await batch(args.warmup_requests)  # warm-up: allocator pools, gRPC buffers (RSS then stays: trim threshold)
    await asyncio.sleep(1)
    before = rss_mb(proc.pid)
    start = time.monotonic()
    await batch(args.undecodable)
    await asyncio.sleep(1)
    after = rss_mb(proc.pid)
    await channel.close()
    growth = after - before
    where = "after a valid config" if args.after_config else "as the first message"
    print(f"{args.undecodable} undecodable requests (4 random bytes: 3/4 unary calls over every unary rpc, "
          f"1/4 stream messages {where}) in "
          f"{time.monotonic() - start:.0f} s after {args.warmup_requests} of warm-up: server RSS {before:.1f} -> {after:.1f} MB "
          f"(growth {growth:+.1f} MB, bound 5 MB, {1024 * growth / args.undecodable:+.2f} kB per request); "
          f"status codes {codes}")
    return 0 if growth < 5 else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--streams", type=int, default=64)
    p.add_argument("--duration-s", type=float, default=300.0)
    p.add_argument("--warmup-s", type=float, default=60.0)
    p.add_argument("--sample-s", type=float, default=10.0)
    p.add_argument("--decoder", default="viterbi", choices=("viterbi", "single"))
    p.add_argument("--undecodable", type=int, default=0, help="run the undecodable-requests mode with N requests")
    p.add_argument("--warmup-requests", type=int, default=16000, help="undecodable requests before measuring")
    p.add_argument("--after-config", action="store_true", help="undecodable stream messages after a valid config")
    args = p.parse_args()
    proc, port = start_server([])
    try:
        return asyncio.run(undecodable(port, args, proc) if args.undecodable else soak(port, args, proc))
    finally:
        proc.terminate()
        proc.wait(15)


if __name__ == "__main__":
    sys.exit(main())

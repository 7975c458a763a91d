#!/usr/bin/env python3
"""Long fuzz run of the gRPC service: the cases of tests/service_fuzz_cases.py from a
seeded generator, over every rpc, in parallel client threads.

    python benchmarks/fuzz.py [--cases 100000] [--seed 0] [--threads 8] [--raw-share 0.3]

The server runs in a child process (``armpose serve`` on 127.0.0.1, an ephemeral port)
so that its memory and its log are its own. Prints the outcome counts per rpc and status
code, every problem found (the first 20 with the case's seed, reproducible with
``--replay SEED``), the cases per second and the server's RSS before and after. Exit
status 1 when a problem was found.
"""

from __future__ import annotations

import argparse
import collections
import random
import sys
import threading
import time
from pathlib import Path

import grpc

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import service_fuzz_cases as fc  # noqa: E402
from serve_child import rss_mb, start_server  # noqa: E402


def one_case(channel, seed: int, raw_share: float):
    """(method, code name, problem or None) of the case ``seed``."""
    rng = random.Random(seed)
    draw = fc.RandomDraw(rng)
    method = draw.choice(fc.METHODS)
    if rng.random() < raw_share:
        data = fc.raw_bytes(method, draw)
    else:
        data = fc.serialized(fc.mutated(method, draw))
    code, answers, err = fc.call(channel, method, data)
    return method, code.name, fc.check(method, data, code, answers, err)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=8, help="client threads (calls in flight)")
    p.add_argument("--raw-share", type=float, default=0.3, help="share of raw-bytes cases")
    p.add_argument("--replay", type=int, help="run the one case of this seed and print it")
    p.add_argument("--tree", help="fuzz the server of another checkout (e.g. the tree before issue 13)")
    args = p.parse_args()
    proc, port = start_server([] if args.tree else ["--max-lag-frames", "50"], args.tree)
    channel = grpc.insecure_channel(f"127.0.0.1:{port}")
    try:
        if args.replay is not None:
            print(one_case(channel, args.replay, args.raw_share))
            return 0
        rss0 = rss_mb(proc.pid)
        counts: collections.Counter = collections.Counter()
        problems: list[tuple[int, str, str]] = []
        lock = threading.Lock()
        seeds = iter(range(args.seed * 10 ** 9, args.seed * 10 ** 9 + args.cases))
        start = time.perf_counter()

        def worker():
            while True:
                with lock:
                    seed = next(seeds, None)
                if seed is None:
                    return
                method, code, problem = one_case(channel, seed, args.raw_share)
                with lock:
                    counts[(method, code)] += 1
                    if problem:
                        problems.append((seed, method, problem))

        threads = [threading.Thread(target=worker) for _ in range(args.threads)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        seconds = time.perf_counter() - start
        print(f"{args.cases} cases in {seconds:.0f} s ({args.cases / seconds:.0f} cases/s), "
              f"{args.threads} client threads; server RSS {rss0:.0f} -> {rss_mb(proc.pid):.0f} MB")
        for method in fc.METHODS:
            row = {code: n for (m, code), n in sorted(counts.items()) if m == method}
            print(f"  {method:<18} " + ", ".join(f"{code} {n}" for code, n in row.items()))
        print(f"problems: {len(problems)}")
        for seed, method, problem in problems[:20]:
            print(f"  seed {seed} {method}: {problem}")
        return 1 if problems else 0
    finally:
        channel.close()
        proc.terminate()
        proc.wait(10)


if __name__ == "__main__":
    sys.exit(main())

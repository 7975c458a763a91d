"""Corpus throughput: the same synthetic corpus in one process and on Dask (1 and 2 workers).

Writes N seeded gesture sequences (armpose.corpus.synthetic, JSON solve requests), then
solves + decodes (Viterbi) + writes them as Parquet:

- in one process: ``solve_source`` and ``write_table`` in a loop (no Dask at all);
- through ``run_corpus`` on a LocalCluster of 1 and of 2 worker processes (one thread each),
  the cluster started and warmed up before the clock starts (its start is printed apart).

Prints frames/s, the ratio to one process, the scheduling overhead per sequence
((Dask-1 time - one-process time) / N, and the round trip of an empty task), and checks
that each Dask output, read back from Parquet, equals the one-process answers.

    python benchmarks/corpus.py [--sequences 1000] [--frames 20 60] [--workers 1 2]
                                [--sequences-per-task 1 0]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
from distributed import Client, LocalCluster

from armpose.corpus import discover, run_corpus, solve_source
from armpose.corpus.run import WarmUp, output_file, write_table
from armpose.corpus.synthetic import write_synthetic_corpus
from armpose.evaluation.machine import machine_markdown
from armpose.model.spec import load_model
from armpose.runtime import warm_up


def one_process(sources, out: Path) -> tuple[float, dict[str, pa.Table]]:
    """Seconds, and the tables by sequence id."""
    tables = {}
    t0 = time.perf_counter()
    for source in sources:
        sequence_id, table, error = solve_source(source)
        if error:
            raise SystemExit(f"corpus benchmark: {error}")
        write_table(output_file(out, sequence_id), table)
        tables[sequence_id] = table
    return time.perf_counter() - t0, tables


def _noop(i: int) -> int:
    return i


def on_dask(src: Path, out: Path, workers: int, n: int, per_task: int | None) -> tuple[float, float, float]:
    """(cluster start + warm-up [s], run time [s], empty-task round trip per task [s])."""
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    client.register_plugin(WarmUp(None), name=f"{WarmUp.name}-None")
    startup = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        report = run_corpus([src], out, scheduler=client, sequences_per_task=per_task, progress=False)
        elapsed = time.perf_counter() - t0
        if report.failed or len(report.solved) != n:
            raise SystemExit(f"corpus benchmark: dask run incomplete: {report.failed[:3]}")
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(n), pure=False))
        noop = (time.perf_counter() - t0) / n
    finally:
        client.close()
        cluster.close()
    return startup, elapsed, noop


def identical(out: Path, tables: dict[str, pa.Table]) -> bool:
    """The Parquet dataset read back equals the one-process tables, sequence by sequence."""
    back = pq.read_table(out)
    if back.num_rows != sum(t.num_rows for t in tables.values()):
        return False
    return all(pq.read_table(output_file(out, k)).equals(t) for k, t in tables.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sequences", type=int, default=1000)
    parser.add_argument("--frames", type=int, nargs=2, default=(20, 60), metavar=("MIN", "MAX"))
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--sequences-per-task", type=int, nargs="+", default=[1, 0],
                        help="sequences per Dask task to compare; 0 = run_corpus's default")
    args = parser.parse_args()
    spec = load_model()
    warm_up(spec)
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "in"
        write_synthetic_corpus(src, spec, args.sequences, frames=tuple(args.frames), seed=1)
        sources = discover([src])
        (Path(tmp) / "serial").mkdir()
        serial_s, tables = one_process(sources, Path(tmp) / "serial")
        frames = sum(t.num_rows for t in tables.values())
        print(f"# corpus: {args.sequences} sequences, {frames} frames ({args.frames[0]}-{args.frames[1]} per "
              f"sequence), Viterbi; {machine_markdown()} Load average at start: "
              f"{' '.join(f'{x:.1f}' for x in os.getloadavg())} (shared machine: compare rows of one run only)")
        print(f"{'path':<28} {'start s':>8} {'run s':>8} {'frames/s':>10} {'vs 1 proc':>9} {'identical':>9}")
        print(f"{'one process':<28} {'-':>8} {serial_s:8.2f} {frames / serial_s:10.0f} {1.0:9.2f} {'(ref)':>9}")
        overhead = {}
        for per_task in args.sequences_per_task:
            for w in args.workers:
                out = Path(tmp) / f"dask{w}-{per_task}"
                startup, run_s, noop = on_dask(src, out, w, args.sequences, per_task or None)
                label = f"dask, {w} w, {per_task or 'auto'} seq/task"
                overhead[label] = ((run_s - serial_s) / args.sequences, noop)
                print(f"{label:<28} {startup:8.2f} {run_s:8.2f} {frames / run_s:10.0f} "
                      f"{serial_s / run_s:9.2f} {str(identical(out, tables)):>9}")
        for label, (per_seq, noop) in overhead.items():
            print(f"overhead ({label}): {per_seq * 1e3:+.2f} ms/sequence vs one process "
                  f"(empty-task round trip {noop * 1e3:.2f} ms)")


if __name__ == "__main__":
    main()

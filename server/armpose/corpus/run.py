"""Run a corpus on Dask: one task per sequence, results written as one Parquet file each.

The client (this process) lists the sequences, skips those whose file already exists in
the output directory (resumability: a file appears only once complete, written to a
temporary name and renamed), and submits the rest to a ``dask.distributed`` cluster in
tasks of a few whole sequences. Workers load, solve, decode and write their sequences
(as ``dask.dataframe.to_parquet`` does: the writes run in parallel, so on a real cluster
the output directory must be on storage every worker and the client see) and send back
only ids, row counts and errors. :class:`WarmUp` compiles the numba kernels once per
worker before its first task. Without ``scheduler`` an embedded LocalCluster is started.
"""

from __future__ import annotations

import os
import re
import threading
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
from distributed import Client, LocalCluster, as_completed
from distributed.diagnostics.plugin import WorkerPlugin

from armpose.api import ArmPose
from armpose.corpus.keypoints import KeypointOptions, keypoint_table
from armpose.corpus.sources import SequenceSource, discover, load_sequence
from armpose.corpus.table import sequence_table
from armpose.errors import ArmPoseError, InvalidInputError
from armpose.sequence import decode

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@lru_cache(maxsize=4)
def _solver(model: str | None) -> ArmPose:
    """One ArmPose per process and model file (tasks on a worker share it)."""
    return ArmPose(model)


class WarmUp(WorkerPlugin):
    """Worker plugin: load the model and run :func:`armpose.runtime.warm_up` once per worker."""

    name = "armpose-warm-up"

    def __init__(self, model: str | None = None):
        self.model = model

    def setup(self, worker) -> None:  # noqa: D401 - distributed's hook
        from armpose.runtime import warm_up

        warm_up(_solver(self.model).spec)


def solve_source(source: SequenceSource, model: str | None = None, method: str = "viterbi", fps: float = 30.0,
                 keypoints: KeypointOptions | None = None) -> tuple[str, pa.Table | None, str | None]:
    """Load, solve and decode one sequence: ``(sequence_id, table, None)``, or
    ``(sequence_id, None, error message)`` when the source is bad (the run goes on).
    Keypoint sources need ``keypoints`` (the calibration and what the tracks share)."""
    try:
        if source.kind == "keypoints":
            if keypoints is None:
                raise InvalidInputError("camera_file", "keypoint sources need a calibration (--camera-file)")
            return source.sequence_id, keypoint_table(source.sequence_id, source.path, keypoints, model, method,
                                                      fps), None
        seq = load_sequence(source, fps)
        solver = _solver(model)
        request = seq.request
        if method == "viterbi":  # as TrackSequence: covariances and kept wrist misses for the decoder
            request = replace(request, options=replace(request.options, covariance=True, keep_wrist_misses=True))
        solution = solver.solve_batch(request)
        chosen = decode(solver.spec, solution, seq.timestamps_s, method)
        table = sequence_table(source.sequence_id, solution, seq.timestamps_s, chosen, side=request.side)
        return source.sequence_id, table, None
    except ArmPoseError as exc:
        return source.sequence_id, None, f"{source.path}: {exc}"


def solve_and_write(sources: list[SequenceSource], out_dir: str, model: str | None = None, method: str = "viterbi",
                    fps: float = 30.0, keypoints: KeypointOptions | None = None) -> list[tuple[str, int, str | None]]:
    """One Dask task: :func:`solve_source` and :func:`write_table` for a few sequences;
    returns ``(sequence_id, rows written, error or None)`` for each."""
    done = []
    for source in sources:
        sequence_id, table, error = solve_source(source, model, method, fps, keypoints)
        if table is not None:
            write_table(output_file(Path(out_dir), sequence_id), table)
        done.append((sequence_id, 0 if table is None else table.num_rows, error))
    return done


def output_file(out_dir: Path, sequence_id: str) -> Path:
    """Where a sequence's rows go: ``out_dir/<id with / as __>.parquet``."""
    return out_dir / (_UNSAFE.sub("_", sequence_id.replace("/", "__")) + ".parquet")


def write_table(path: Path, table: pa.Table) -> None:
    """Write atomically: a half-written file never looks done to a resumed run."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


@dataclass
class CorpusReport:
    """What a run did: ids solved now, skipped (already written), failed (id, message)."""

    solved: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    frames: int = 0


def run_corpus(paths: list[str | Path], out: str | Path, *, scheduler: str | Client | None = None,
               workers: int | None = None, processes: bool = True, model: str | None = None,
               method: str = "viterbi", fps: float = 30.0, sequences_per_task: int | None = None,
               keypoints: KeypointOptions | None = None, progress: bool = True) -> CorpusReport:
    """Solve and decode every sequence of ``paths`` into the Parquet dataset ``out`` (a directory).

    Args:
        paths: source files or directories (:func:`armpose.corpus.sources.discover`).
        out: output directory (created); one ``.parquet`` file per sequence.
        scheduler: ``tcp://host:port`` of a running Dask scheduler, or a ``Client``;
            None starts a LocalCluster of ``workers`` workers (default: CPU count),
            one thread each, in ``processes`` (False: threads of this process).
        model: model file for every worker (default: the embedded model).
        method: decoder (``viterbi``, ``greedy`` or ``single``).
        fps: frame rate of sources without timestamps [frames/s].
        sequences_per_task: whole sequences per Dask task (default: enough tasks for
            8 per worker thread, at most 32 sequences each); results are still written
            (and resumed) sequence by sequence.
        keypoints: the sources are keypoint files (each path one sequence), solved with
            these options through :func:`armpose.track.run_track`.
        progress: show a tqdm bar on stderr.
    """
    if method not in ("viterbi", "greedy", "single"):
        raise InvalidInputError("method", f"must be viterbi, greedy or single, got {method!r}")
    if not fps > 0:
        raise InvalidInputError("fps", f"must be > 0, got {fps}")
    if sequences_per_task is not None and sequences_per_task < 1:
        raise InvalidInputError("sequences_per_task", f"must be >= 1, got {sequences_per_task}")
    sources = discover(paths, keypoints=keypoints is not None)
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise InvalidInputError("out", f"{out_dir} exists and is not a directory")
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {output_file(out_dir, s.sequence_id): s for s in sources}
    if len(files) != len(sources):
        raise InvalidInputError("sources", "two sequence ids map to the same output file name")
    report = CorpusReport(skipped=[s.sequence_id for f, s in files.items() if f.exists()])
    pending = [s for f, s in files.items() if not f.exists()]
    if not pending:
        return report
    with _client(scheduler, workers, processes) as client:
        client.register_plugin(WarmUp(model), name=f"{WarmUp.name}-{model}")
        per_task = sequences_per_task or _auto_per_task(len(pending), sum(client.nthreads().values()))
        groups = [pending[i:i + per_task] for i in range(0, len(pending), per_task)]
        futures = client.map(solve_and_write, groups, out_dir=str(out_dir.resolve()), model=model, method=method,
                             fps=fps, keypoints=keypoints, pure=False,
                             key=[f"armpose-corpus-{i}-{g[0].sequence_id}" for i, g in enumerate(groups)])
        bar = _bar(len(pending), progress)
        for future, results in as_completed(futures, with_results=True):
            for sequence_id, rows, error in results:
                if error is not None:
                    report.failed.append((sequence_id, error))
                else:
                    report.solved.append(sequence_id)
                    report.frames += rows
            future.release()
            bar.set_postfix(frames=report.frames, refresh=False)
            bar.update(len(results))
        bar.close()
    report.solved.sort()
    report.failed.sort()
    return report


def _auto_per_task(pending: int, threads: int) -> int:
    """Sequences per task: about 8 tasks per worker thread (load balance), <= 32 each."""
    return max(1, min(32, pending // (8 * max(threads, 1))))


class _client:
    """Context manager: a Client on the given scheduler, or on a LocalCluster started here."""

    def __init__(self, scheduler, workers: int | None, processes: bool):
        self.scheduler, self.workers, self.processes = scheduler, workers, processes
        self.cluster = self.client = None

    def __enter__(self) -> Client:
        if isinstance(self.scheduler, Client):
            return self.scheduler
        if self.scheduler:
            self.client = Client(self.scheduler)
        else:
            self.cluster = LocalCluster(n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                                        processes=self.processes, dashboard_address=None)
            self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _bar(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="seq", desc="armpose corpus", disable=not enabled, dynamic_ncols=True)

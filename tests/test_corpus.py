"""armpose corpus: Dask answers identical to the single-process ones, resumable, bad sources reported."""

from __future__ import annotations

import json
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from armpose.cli import main
from armpose.corpus import discover, run_corpus, solve_source
from armpose.corpus.run import output_file
from armpose.corpus.synthetic import write_synthetic_corpus
from armpose.errors import InvalidInputError


@pytest.fixture(scope="module")
def corpus(tmp_path_factory, spec):
    src = tmp_path_factory.mktemp("corpus_in")
    write_synthetic_corpus(src, spec, 20, frames=(8, 30), seed=3)
    return src


@pytest.fixture(scope="module")
def serial(corpus):
    """Single-process answers: solve_source called in this process, in order."""
    out = {}
    for source in discover([corpus]):
        sequence_id, table, error = solve_source(source)
        assert error is None, error
        out[sequence_id] = table
    return out


def test_dask_answers_equal_single_process_and_resume(corpus, serial, tmp_path):
    out = tmp_path / "results.parquet"
    report = run_corpus([corpus], out, workers=1, processes=False, progress=False)
    assert sorted(report.solved) == sorted(serial) and not report.skipped and not report.failed
    assert report.frames == sum(t.num_rows for t in serial.values())
    for sequence_id, table in serial.items():
        assert pq.read_table(output_file(out, sequence_id)).equals(table), sequence_id
    dataset = pq.read_table(out)
    assert dataset.num_rows == report.frames
    assert set(dataset.column("sequence_id").to_pylist()) == set(serial)
    # the chosen slot is one of the frame's candidates; chosen_rank points at it
    for row in dataset.slice(0, 200).to_pylist():
        if row["chosen_slot"] >= 0:
            assert row["candidates"][row["chosen_rank"]]["slot"] == row["chosen_slot"]

    # Resume: remove three results and leave a stale temporary file; only those three are solved.
    gone = sorted(serial)[5:8]
    for sequence_id in gone:
        output_file(out, sequence_id).unlink()
    (out / ".seq00005.parquet.123.tmp").write_bytes(b"half a file")
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("*.parquet")}
    again = run_corpus([corpus], out, workers=1, processes=False, progress=False)
    assert sorted(again.solved) == gone
    assert len(again.skipped) == len(serial) - 3
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.parquet") if p.name in before} == before
    for sequence_id in gone:
        assert pq.read_table(output_file(out, sequence_id)).equals(serial[sequence_id])
    assert run_corpus([corpus], out, workers=1, processes=False, progress=False).solved == []


def test_bad_source_is_reported_and_others_written(corpus, tmp_path, capsys):
    src = tmp_path / "in"
    src.mkdir()
    good = sorted(corpus.glob("*.json"))[:2]
    for p in good:
        (src / p.name).write_text(p.read_text())
    doc = json.loads(good[0].read_text())
    doc["frames"][3]["elbow_confidence"] = 0.0
    (src / "low_confidence.json").write_text(json.dumps(doc))
    doc["frames"][3]["elbow_px"] = [1.0]
    (src / "bad_elbow.json").write_text(json.dumps(doc))
    (src / "broken.json").write_text("{not json")
    code = main(["corpus", str(src), "--out", str(tmp_path / "out"), "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert "3 solved" in err[0] and "2 failed" in err[0], err
    assert len(err) == 3, err
    assert err[1].startswith("armpose: error: bad_elbow:") and "frames[3].elbow_px" in err[1], err
    assert err[2].startswith("armpose: error: broken:") and "JSON" in err[2], err
    # a frame the solver cannot answer is a row with its status and nulls, not a failed sequence
    table = pq.read_table(output_file(tmp_path / "out", "low_confidence"))
    row = table.slice(3, 1).to_pylist()[0]
    assert row["status"] == "LOW_CONFIDENCE" and row["chosen_slot"] == -1 and row["joint_angles_rad"] is None
    assert row["candidates"] == []
    assert sorted(p.stem for p in (tmp_path / "out").glob("*.parquet")) == sorted([*(p.stem for p in good),
                                                                                    "low_confidence"])


@pytest.mark.parametrize(("argv", "needle"), [
    (["corpus", "/nonexistent/dir", "--out", "OUT"], "sources"),
    (["corpus", "SRC", "--out", "OUT", "--fps", "0"], "fps"),
    (["corpus", "SRC", "--out", "OUT", "--workers", "0"], "--workers"),
])
def test_bad_arguments_one_line_exit_2(argv, needle, corpus, tmp_path):
    argv = [a.replace("SRC", str(corpus)).replace("OUT", str(tmp_path / "o")) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "armpose.cli", *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_discover_rejects_duplicate_ids(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "x.json").write_text("{}")
    (tmp_path / "b" / "x.json").write_text("{}")
    with pytest.raises(InvalidInputError, match="given twice"):
        discover([tmp_path / "a" / "x.json", tmp_path / "b" / "x.json"])
    assert [s.sequence_id for s in discover([tmp_path])] == ["a/x", "b/x"]


def test_scheduler_address_of_a_running_cluster(corpus, serial, tmp_path):
    """--scheduler tcp://…: the run connects to an existing cluster, whose workers keep the
    warm-up plugin afterwards; answers equal the single-process ones."""
    from distributed import Client, LocalCluster

    subset = tmp_path / "in"
    subset.mkdir()
    for p in sorted(corpus.glob("*.json"))[:4]:
        (subset / p.name).write_text(p.read_text())
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        report = run_corpus([subset], tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
        with Client(cluster) as client:
            plugins = client.run(lambda dask_worker: sorted(dask_worker.plugins))
    assert len(report.solved) == 4
    assert all("armpose-warm-up-None" in names for names in plugins.values()), plugins
    for sequence_id in report.solved:
        assert pq.read_table(output_file(tmp_path / "out", sequence_id)).equals(serial[sequence_id])

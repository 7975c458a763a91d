"""The evaluation package: robustness study, comparison runner, metrics, CLI files."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.solver.batch import solve_batch
from armpose.cli import main
from armpose.evaluation import compare, robustness
from armpose.evaluation.metrics import fit_line, nearest_slot, take_slot
from armpose.model.spec import load_model
from armpose.synthetic import random_postures


@pytest.fixture(scope="module")
def spec():
    return load_model()


@pytest.fixture(scope="module")
def small_study(spec):
    return robustness.run_robustness(spec, n_postures=60, n_trials=10, amplitudes_px=(1, 4, 16, 64),
                                     seed=1, progress=False)


def test_paper_scene_has_the_papers_proportions(spec):
    scene = robustness.paper_scene(spec)
    f, z = scene.camera.fx_px, scene.shoulder_in_camera_m[2]
    assert abs(scene.upper_arm_m * f / z - 100) < 1, "upper arm ~100 px"
    assert abs(0.09 * f / z - 30) < 1, "a 9 cm arm is ~30 px thick"


def test_noise_free_reference_is_the_truth(spec):
    scene = robustness.paper_scene(spec)
    q = random_postures(np.random.default_rng(0), spec, 20, margin_rad=0.05)
    elbow, wrist = scene.points_in_camera(spec, q)
    sol = solve_batch(spec, scene.batch_input(scene.camera.project(elbow), scene.camera.project(wrist)))
    slot = nearest_slot(sol, elbow, wrist)
    assert np.all(slot >= 0)
    assert np.abs(take_slot(sol.elbow_in_camera_m, slot) - elbow).max() < 1e-9


def test_robustness_curve_is_monotone_in_the_noise(small_study):
    means = small_study.mean_abs_mm()                     # (A, 2, 3)
    assert means.shape == (4, 2, 3)
    assert np.all(np.diff(means, axis=0) > 0), means
    assert np.all(np.diff(means.mean(axis=(1, 2))) > 0)


def test_xy_errors_are_linear_and_z_depends_on_incidence(small_study):
    for joint in ("elbow", "wrist"):
        for axis in ("X", "Y"):
            assert small_study.fits[(joint, axis)].r2 > 0.98, (joint, axis, small_study.fits[(joint, axis)])
    counts, _, median = small_study.incidence_table()
    assert counts.sum() > 0
    # The elbow's depth error per pixel is larger for near-tangent rays than for head-on ones.
    assert np.nanmax(median[:3, 0, 2]) > 2 * median[-1, 0, 2], median[:, 0, 2]


def test_fit_line_exact():
    fit = fit_line(np.arange(5.0), 2 * np.arange(5.0) + 1)
    assert abs(fit.slope - 2) < 1e-12 and abs(fit.intercept - 1) < 1e-12 and abs(fit.r2 - 1) < 1e-12


def test_compare_runs_every_method(spec):
    result = compare.run_compare(spec, n_sequences=1, n_frames=12, sigmas_px=(0.0, 2.0), seed=3,
                                 progress=False)
    rows = result.rows()
    methods = {r["method"] for r in rows}
    assert {"ArmPose single-frame", "iterative LM"} <= methods
    ref = [r for r in rows if r["method"] == "ArmPose single-frame" and r["sigma_px"] == 0.0][0]
    assert ref["speed_vs_armpose"] == 1.0
    assert ref["frames"] == 12
    for r in rows:
        assert 0.0 <= r["top1"] <= 1.0 and r["frames_per_s"] > 0


def test_slots_from_decoded_reads_arrays_and_objects():
    class Path:
        slots = [0, 1, 3]

    assert compare.slots_from_decoded(np.array([2, 1, 0]), 3).tolist() == [2, 1, 0]
    assert compare.slots_from_decoded(Path(), 3).tolist() == [0, 1, 3]


def test_cli_writes_the_files(tmp_path):
    out, page = tmp_path / "results", tmp_path / "RESULTS.md"
    code = main(["eval", "all", "--out", str(out), "--page", str(page), "--postures", "30", "--trials", "3",
                 "--sequences", "1", "--frames", "8", "--sigmas", "0,2", "--no-progress"])
    assert code == 0
    for name in ("robustness.csv", "robustness.md", "robustness.png", "robustness_incidence.png",
                 "compare.csv", "compare.md", "compare.png"):
        assert (out / name).stat().st_size > 0, name
    text = page.read_text(encoding="utf-8")
    assert "cores" in text and "Generated" in text and "results/robustness.png" in text
    assert (out / "robustness.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

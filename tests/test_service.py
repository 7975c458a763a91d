"""The gRPC service end to end on a real server: every call, health, reflection, streams,
and results equal to the in-process library's for the same input."""

from __future__ import annotations

import threading

import grpc
import numpy as np
import pytest

from armpose import ArmPose, Frame, Shoulder, SolveOptions, SolveRequest
from armpose.solver.solution import SLOTS
from helpers import assert_close
from test_service_support import client, client_camera, scene_data, server_port  # noqa: F401 - fixtures

EXACT = 1e-12


def _ranked(solution, k=SLOTS):
    """In-process solution gathered like the wire's CandidateArrays (N, k), best first."""
    slots = solution.order[:, :k].astype(int)
    idx = np.maximum(slots, 0)
    rows = np.arange(solution.n)[:, None]
    cost = np.concatenate([solution.cost, solution.total_cost[..., None]], axis=-1)
    pad = (slots < 0)
    z = lambda a: np.where(pad.reshape(pad.shape + (1,) * (a[rows, idx].ndim - 2)), 0, a[rows, idx])  # noqa: E731
    return dict(slot=slots, joint_angles_rad=z(solution.joint_angles_rad), cost=z(cost),
                elbow_in_camera_m=z(solution.elbow_in_camera_m), wrist_in_torso_m=z(solution.wrist_in_torso_m),
                flags=z(solution.flags.astype(int)), plausible=z(solution.plausible))


def test_health_and_reflection(client, server_port):
    from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

    assert client.health() == "SERVING"
    assert client.health("armpose.v1.ArmPose") == "SERVING"
    with grpc.insecure_channel(f"127.0.0.1:{server_port}") as channel:
        stub = reflection_pb2_grpc.ServerReflectionStub(channel)
        answers = stub.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(list_services="")]))
        names = {s.name for a in answers for s in a.list_services_response.service}
        assert {"armpose.v1.ArmPose", "grpc.health.v1.Health"} <= names, names
        answers = stub.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(
            file_containing_symbol="armpose.v1.ArmPose")]))
        files = [a.file_descriptor_response.file_descriptor_proto for a in answers]
        assert files and files[0], "reflection serves the service's file descriptor"


def test_get_model_matches_spec(client, spec, armpose_solver):
    model = client.get_model()
    assert model.name == spec.name and model.modeled_side == "ARM_SIDE_RIGHT"
    assert_close(model.lower_rad, spec.lower_rad, EXACT, "lower limits")
    assert_close(model.upper_rad, spec.upper_rad, EXACT, "upper limits")
    assert_close(model.rotation_torso_base, spec.R_torso_base, EXACT, "torso→base")
    assert_close([r.velocity_limit_rad_s for r in model.rows[:4]], spec.velocity_limit_rad_s, EXACT, "vel limits")
    assert len(model.rows) == 5 and not model.rows[4].revolute
    assert model.urdf == armpose_solver.kinematics.urdf


def test_forward_kinematics_and_jacobian_match_pinocchio(client, armpose_solver):
    rng = np.random.default_rng(0)
    for q in rng.uniform(0.5, 2.5, size=(3, 4)):
        arm = armpose_solver.kinematics.arm(0.31, 0.26)
        elbow, wrist = client.forward_kinematics(q, upper_arm_m=0.31, forearm_m=0.26)
        e_ref, w_ref = arm.elbow_wrist_in_torso(q)
        assert_close(elbow, e_ref, EXACT, "elbow")
        assert_close(wrist, w_ref, EXACT, "wrist")
        assert_close(client.jacobian(q, 0.31, 0.26), arm.point_jacobian(q), EXACT, "jacobian")


def test_solve_frame_equals_library(client, scene_data, armpose_solver):
    scene = scene_data["scene"]
    cam = client_camera(scene.camera)
    for i in (0, 17, 60):
        got = client.solve_frame(cam, scene_data["elbow_px"][i], scene_data["wrist_px"][i],
                                 shoulder_in_camera_m=scene.shoulder_in_camera_m, upper_arm_m=scene.upper_arm_m,
                                 forearm_m=scene.forearm_m, rotation_camera_body=scene.R_camera_body)
        req = SolveRequest(scene.camera, [Frame(scene_data["elbow_px"][i], scene_data["wrist_px"][i],
                                                Shoulder("position", position_in_camera_m=scene.shoulder_in_camera_m))],
                           upper_arm_m=scene.upper_arm_m, forearm_m=scene.forearm_m,
                           R_camera_body=scene.R_camera_body)
        ref = armpose_solver.solve(req)[0]
        assert int(got.status) == int(ref.status) + 1
        assert [c.slot for c in got.candidates] == [c.slot for c in ref.candidates]
        for g, r in zip(got.candidates, ref.candidates):
            assert_close(g.joint_angles_rad, r.joint_angles_rad, EXACT, f"frame {i} angles")
            assert_close(g.elbow_in_camera_m, r.elbow_in_camera_m, EXACT, f"frame {i} elbow")
            assert_close(g.wrist_in_torso_m, r.wrist_in_torso_m, EXACT, f"frame {i} wrist torso")
            assert_close([g.cost[k] for k in r.cost], list(r.cost.values()), EXACT, f"frame {i} costs")
            assert (g.flags, g.plausible, g.ik_branch, g.elbow_root) == (r.flags, r.plausible, r.ik_branch, r.elbow_root)
        best = client.solve_frame(cam, scene_data["elbow_px"][i], scene_data["wrist_px"][i],
                                  shoulder_in_camera_m=scene.shoulder_in_camera_m, upper_arm_m=scene.upper_arm_m,
                                  forearm_m=scene.forearm_m, rotation_camera_body=scene.R_camera_body,
                                  best_only=True)
        assert len(best.candidates) == min(1, len(ref.candidates))


def test_solve_frame_shoulder_modes(client, armpose_solver):
    from armpose import Camera

    cam = Camera(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540)
    for kwargs, shoulder in (
        (dict(shoulder_px=[930, 560], shoulder_depth_m=2.5), Shoulder("depth", pixel_px=[930, 560], depth_m=2.5)),
        (dict(shoulder_px=[930, 560]), Shoulder("scale_free", pixel_px=[930, 560])),
    ):
        scale = 1.0 if "shoulder_depth_m" in kwargs else 1 / 2.5
        got = client.solve_frame(client_camera(cam), [900, 700], [880, 860], upper_arm_m=0.3 * scale,
                                 forearm_m=0.27 * scale, **kwargs)
        ref = armpose_solver.solve(SolveRequest(cam, [Frame([900, 700], [880, 860], shoulder)],
                                                upper_arm_m=0.3 * scale, forearm_m=0.27 * scale))[0]
        assert [c.slot for c in got.candidates] == [c.slot for c in ref.candidates]
        for g, r in zip(got.candidates, ref.candidates):
            assert_close(g.elbow_in_camera_m, r.elbow_in_camera_m, EXACT, "elbow")


@pytest.mark.parametrize("packed", [False, True])
def test_solve_batch_equals_library(client, scene_data, armpose_solver, packed):
    scene = scene_data["scene"]
    ref = armpose_solver.solve_arrays(scene.batch_input(scene_data["elbow_px"], scene_data["wrist_px"]),
                                      SolveOptions(pixel_sigma_px=1.5))
    got = client.solve_batch(client_camera(scene.camera), scene_data["elbow_px"], scene_data["wrist_px"],
                             shoulder_in_camera_m=scene.shoulder_in_camera_m, upper_arm_m=scene.upper_arm_m,
                             forearm_m=scene.forearm_m, rotation_camera_body=scene.R_camera_body,
                             options=__import__("armpose_client").SolveOptions(pixel_sigma_px=1.5), packed=packed)
    assert got.n == ref.n and not got.errors
    np.testing.assert_array_equal(got.status, ref.status + 1)
    np.testing.assert_array_equal(got.candidates.count, ref.count)
    want = _ranked(ref)
    c = got.candidates
    np.testing.assert_array_equal(c.slot, want["slot"])
    for name in ("joint_angles_rad", "cost", "elbow_in_camera_m", "wrist_in_torso_m"):
        assert_close(getattr(c, name), want[name], EXACT, name)
    np.testing.assert_array_equal(c.flags, want["flags"])
    np.testing.assert_array_equal(c.plausible, want["plausible"])


def test_solve_batch_best_only_is_first_of_all(client, scene_data):
    scene = scene_data["scene"]
    kw = dict(shoulder_in_camera_m=scene.shoulder_in_camera_m, rotation_camera_body=scene.R_camera_body)
    cam = client_camera(scene.camera)
    every = client.solve_batch(cam, scene_data["elbow_px"], scene_data["wrist_px"], **kw)
    best = client.solve_batch(cam, scene_data["elbow_px"], scene_data["wrist_px"], best_only=True, **kw)
    assert best.candidates.joint_angles_rad.shape == (120, 1, 4)
    assert_close(best.candidates.joint_angles_rad[:, 0], every.candidates.joint_angles_rad[:, 0], EXACT, "best")
    np.testing.assert_array_equal(best.candidates.slot[:, 0], every.candidates.slot[:, 0])


def test_solve_batch_bad_frames_reported_by_index(client, scene_data):
    scene = scene_data["scene"]
    elbow, wrist = scene_data["elbow_px"][:10].copy(), scene_data["wrist_px"][:10].copy()
    wrist[3, 1] = np.nan
    depth = np.full(10, 2.4)
    depth[7] = -1.0
    conf = np.ones(10)
    conf[5] = 1.5
    got = client.solve_batch(client_camera(scene.camera), elbow, wrist, shoulder_px=[930, 500], shoulder_depth_m=depth,
                             wrist_confidence=conf)
    assert [(e.frame_index, e.field) for e in got.errors] == [
        (3, "wrist_px"), (5, "wrist_confidence"), (7, "shoulder_depth_m")], got.errors
    assert list(np.flatnonzero(got.status == 2)) == [3, 5, 7]
    good = np.setdiff1d(np.arange(10), [3, 5, 7])
    assert np.all(got.status[good] != 2)
    ok = client.solve_batch(client_camera(scene.camera), elbow[good], wrist[good], shoulder_px=[930, 500],
                            shoulder_depth_m=2.4)
    assert_close(got.candidates.joint_angles_rad[good], ok.candidates.joint_angles_rad, EXACT, "others unaffected")


def _chunks(data, size, lo=0, hi=None):
    hi = len(data["t"]) if hi is None else hi
    return [dict(elbow_px=data["elbow_px"][i:min(i + size, hi)], wrist_px=data["wrist_px"][i:min(i + size, hi)],
                 timestamps_s=data["t"][i:min(i + size, hi)], shoulder_in_camera_m=data["scene"].shoulder_in_camera_m)
            for i in range(lo, hi, size)]


def _track(client, data, size=16, lag=4, **kw):
    scene = data["scene"]
    return list(client.track(client_camera(scene.camera), _chunks(data, size), lag_frames=lag,
                             rotation_camera_body=scene.R_camera_body, upper_arm_m=scene.upper_arm_m,
                             forearm_m=scene.forearm_m, **kw))


def test_track_sequence_rows_in_order_and_final_once(client, scene_data, armpose_solver, spec):
    answers = _track(client, scene_data)
    n = len(scene_data["t"])
    assert answers[0].decoder in ("viterbi", "single")
    assert len(answers) == len(_chunks(scene_data, 16)) + 1  # one per chunk + the half-close answer
    rows = [(int(f), bool(fin), int(s)) for a in answers for f, fin, s in zip(a.frame_index, a.is_final, a.chosen_slot)]
    finals = [r for r in rows if r[1]]
    assert [r[0] for r in finals] == list(range(n)), "exactly one final row per frame, in order"
    seen_final = set()
    for f, fin, _ in rows:
        assert f not in seen_final, f"frame {f}: a row after its final row"
        if fin:
            seen_final.add(f)
    # The decisions equal the in-process decoder on the same chunks.
    scene = scene_data["scene"]
    slots = np.array([r[2] for r in finals])
    if answers[0].decoder == "viterbi":
        from armpose.sequence import OnlineDecoder

        dec, ref = OnlineDecoder(spec, "viterbi", 4), []
        for ch in _chunks(scene_data, 16):
            # The stream solves as the Viterbi decoder wants, as should anyone (docs/SEQUENCES.md).
            sol = armpose_solver.solve_arrays(scene.batch_input(ch["elbow_px"], ch["wrist_px"]),
                                              SolveOptions(covariance=True, keep_wrist_misses=True))
            ref += [d for d in dec.push(sol, ch["timestamps_s"]) if d.final]
        ref += dec.finish()
        np.testing.assert_array_equal(slots, [d.slot for d in sorted(ref, key=lambda d: d.frame)])
    # Candidates of each row equal the batch solve of the same frames.
    sol = armpose_solver.solve_arrays(scene.batch_input(scene_data["elbow_px"], scene_data["wrist_px"]),
                                      SolveOptions(keep_wrist_misses=answers[0].decoder == "viterbi"))
    want = _ranked(sol)
    for a in answers:
        assert_close(a.candidates.joint_angles_rad, want["joint_angles_rad"][a.frame_index], EXACT, "stream rows")


def test_track_best_only_sends_the_chosen_candidate(client, scene_data):
    answers = _track(client, scene_data, size=40, lag=0, best_only=True)
    for a in answers:
        assert a.is_final.all(), "lag 0: only final rows"
        np.testing.assert_array_equal(a.candidates.slot[:, 0], a.chosen_slot)


def test_concurrent_streams_are_isolated(client, scene_data):
    """Two sessions interleaved in time give the same answers as each alone."""
    half = dict(scene_data)
    other = dict(scene_data, elbow_px=scene_data["elbow_px"][::-1].copy(), wrist_px=scene_data["wrist_px"][::-1].copy())
    alone = [_track(client, d, size=8) for d in (half, other)]
    results: dict[int, list] = {}

    def run(k, data):
        results[k] = _track(client, data, size=8)

    threads = [threading.Thread(target=run, args=(k, d)) for k, d in enumerate((half, other))]
    for th in threads:
        th.start()
    for th in threads:
        th.join(30)
    for k in (0, 1):
        got = np.concatenate([a.chosen_slot[a.is_final] for a in results[k]])
        want = np.concatenate([a.chosen_slot[a.is_final] for a in alone[k]])
        np.testing.assert_array_equal(got, want)
        assert_close(np.concatenate([a.candidates.joint_angles_rad for a in results[k]]),
                     np.concatenate([a.candidates.joint_angles_rad for a in alone[k]]), EXACT, f"stream {k}")


def test_check_motion_equals_library(client, scene_data, spec):
    try:
        from armpose.motion import check_motion
    except ImportError:
        from armpose_client import ArmPoseRpcError

        with pytest.raises(ArmPoseRpcError) as info:
            client.check_motion(scene_data["t"], scene_data["q"])
        assert info.value.code == grpc.StatusCode.UNIMPLEMENTED
        return
    t, q = scene_data["t"], scene_data["q"] + 0.0
    q[60:70, 3] += 1.5  # a jump: too fast
    got = client.check_motion(t, q)
    ref = check_motion(spec, t, q=q)
    assert got.velocity_violation.any() and got.violations
    assert_close(got.velocity_rad_s, ref.velocity_rad_s, EXACT, "velocity")
    assert_close(got.acceleration_rad_s2, ref.acceleration_rad_s2, EXACT, "acceleration")
    np.testing.assert_array_equal(got.velocity_violation, ref.velocity_violation)
    np.testing.assert_array_equal(got.singular, ref.singular)
    assert len(got.violations) == len(ref.violations)
    points = client.check_motion(t, elbow_in_torso_m=scene_data["scene"].R_torso_camera().dot(
        (scene_data["elbow"] - scene_data["scene"].shoulder_in_camera_m).T).T,
        wrist_in_torso_m=scene_data["scene"].R_torso_camera().dot(
        (scene_data["wrist"] - scene_data["scene"].shoulder_in_camera_m).T).T,
        upper_arm_m=scene_data["scene"].upper_arm_m, forearm_m=scene_data["scene"].forearm_m)
    assert points.velocity_rad_s.shape == (len(t), 4)


def test_client_cli_and_demo(server_port, capsys):
    from armpose.cli import main
    from armpose.cli.demo import run_demo

    assert main(["client", "--target", f"127.0.0.1:{server_port}", "health"]) == 0
    assert '"SERVING"' in capsys.readouterr().out
    lines: list[str] = []
    results = run_demo(frames=60, sigma_px=1.0, seed=1, single_frames=10, chunk=20, out=lines.append)
    assert [r.frames for r in results] == [10, 60, 60]
    assert all(0.0 <= r.top1 <= 1.0 and r.frames_per_s > 0 for r in results)
    assert lines[-1] == "armpose demo: server stopped"

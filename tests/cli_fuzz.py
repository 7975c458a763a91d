"""In-process runner and input generators for fuzzing the ``armpose`` command line
(tests/test_cli_fuzz.py; ``python tests/cli_fuzz.py N`` for a longer run that counts).

A case is ``(argv, stdin bytes)``. :func:`run_cli` calls ``armpose.cli.main(argv)`` with
stdin/stdout/stderr redirected and returns what a process would show: the exit code and
stderr, or the traceback of an exception that escaped (a crash). :func:`verdict` applies
the CLI contract: exit 0/1/2, nothing escapes, and exit 2 is exactly one stderr line of the
form ``armpose[ CMD]: error: FIELD: reason``.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import sys
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

ERROR_LINE = re.compile(r"^armpose(?: [\w-]+)*: error: (?P<field>[^\s:][^:]*?): .+$")


@dataclass
class Outcome:
    code: object          # exit code, or "crash"
    stdout: str
    stderr: str
    crash: str | None     # traceback text of an escaped exception


class _Stop(BaseException):
    """Raised instead of starting a server / a long study: the arguments were accepted."""


def run_cli(argv: list[str], stdin: bytes = b"") -> Outcome:
    """``armpose.cli.main(argv)`` in-process; long-running work replaced by :class:`_Stop`
    (counted as exit 0: the arguments passed every check)."""
    from armpose.cli import main

    out, err = io.StringIO(), io.StringIO()
    fake_in = io.TextIOWrapper(io.BytesIO(stdin), encoding="utf-8")  # strict, like a real stdin
    crash = None
    with _patched_long_work(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            _stdin(fake_in), warnings.catch_warnings(), _native_stderr() as native:
        warnings.simplefilter("default")  # a warning printed to stderr is a second line: let it show
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else f"SystemExit({exc.code!r})"
        except _Stop:
            code = 0
        except BaseException:  # noqa: BLE001 - a crash is what we are looking for
            crash = traceback.format_exc()
            code = "crash"
    # what C code (gRPC, OpenCV) wrote to file descriptor 2 is stderr too
    return Outcome(code, out.getvalue(), err.getvalue() + native.read(), crash)


@contextlib.contextmanager
def _native_stderr():
    """Capture file descriptor 2 (C libraries' logs) into a temporary file."""
    import os
    import tempfile

    with tempfile.TemporaryFile() as tmp:
        saved = os.dup(2)
        os.dup2(tmp.fileno(), 2)
        result = io.StringIO()
        try:
            yield result
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            result.write(tmp.read().decode("utf-8", "replace"))
            result.seek(0)


@contextlib.contextmanager
def _stdin(stream):
    old = sys.stdin
    sys.stdin = stream
    try:
        yield
    finally:
        sys.stdin = old


@contextlib.contextmanager
def _patched_long_work():
    """Server start, the evaluation studies and the demo raise :class:`_Stop`."""
    import armpose.cli.demo
    import armpose.evaluation.compare
    import armpose.evaluation.robustness
    import armpose.service

    def stop(*a, **k):
        raise _Stop

    targets = [(armpose.service, "create_server"), (armpose.cli.demo, "run_demo"),
               (armpose.evaluation.robustness, "run_robustness"), (armpose.evaluation.compare, "run_compare")]
    saved = [(m, n, getattr(m, n)) for m, n in targets]
    for m, n in targets:
        setattr(m, n, stop)
    try:
        yield
    finally:
        for m, n, f in saved:
            setattr(m, n, f)


def _no_constant(name: str):
    raise ValueError(f"{name} in the answer")


def verdict(outcome: Outcome) -> str | None:
    """None when the outcome keeps the CLI contract, else what is wrong."""
    if outcome.crash is not None:
        return "crash: " + outcome.crash.strip().splitlines()[-1]
    if outcome.code not in (0, 1, 2):
        return f"exit code {outcome.code!r}"
    if "Traceback" in outcome.stderr:
        return "traceback on stderr"
    if ": error: internal:" in outcome.stderr:  # the last-resort boundary: a bug, not a message
        return "internal error: " + outcome.stderr.strip()[:200]
    if outcome.code in (0, 1) and outcome.stdout.lstrip().startswith(("{", "[")):
        try:  # an answer never holds NaN or inf (json.dump would write them as bare tokens)
            json.loads(outcome.stdout, parse_constant=_no_constant)
        except ValueError as exc:
            return f"answer is not strict JSON: {exc}"
    if outcome.code == 2:
        lines = outcome.stderr.splitlines()
        if len(lines) != 1 or not outcome.stderr.endswith("\n"):
            return f"exit 2 with {len(lines)} stderr lines: {outcome.stderr[:300]!r}"
        if not ERROR_LINE.match(lines[0]):
            return f"exit 2 without 'armpose: error: FIELD: reason': {lines[0][:300]!r}"
    return None


# --- seeds: one valid input per command (mutated by the fuzzer) -----------------------

SOLVE_SEED = {
    "camera": {"fx_px": 1400, "fy_px": 1400, "cx_px": 960, "cy_px": 540, "skew_px": 0,
               "distortion": [-0.1, 0.02, 0.0, 0.0, 0.0], "width_px": 1920, "height_px": 1080},
    "side": "right", "upper_arm_m": 0.30, "forearm_m": 0.27,
    "R_camera_body": [[-1, 0, 0], [0, -1, 0], [0, 0, 1]],
    "options": {"pixel_sigma_px": 2.0},
    "frames": [
        {"elbow_px": [900, 700], "wrist_px": [880, 860], "elbow_confidence": 0.9, "wrist_confidence": 0.8,
         "shoulder": {"position_in_camera_m": [-0.1, 0.05, 2.5]}, "timestamp_s": 0.0},
        {"elbow_px": [905, 702], "wrist_px": [884, 858], "shoulder": {"pixel_px": [930, 560], "depth_m": 2.5}},
        {"elbow_px": [905, 702], "wrist_px": [884, 858], "shoulder": {"pixel_px": [930, 560], "scale_free": True}},
    ],
}
MOTION_SEED = {"timestamps_s": [0.0, 0.04, 0.08, 0.12, 0.16],
               "q_rad": [[3.6, 1.3, 1.57, 1.2], [3.61, 1.3, 1.57, 1.21], [3.62, 1.31, 1.57, 1.22],
                         [3.63, 1.31, 1.58, 1.23], [3.64, 1.32, 1.58, 1.24]],
               "smoothing_window": 0, "singular_threshold": 1e-3}
MOTION_POINTS_SEED = {"timestamps_s": [0.0, 0.04, 0.08],
                      "elbow_in_torso_m": [[0.0, -0.3, 0.0], [0.01, -0.3, 0.0], [0.02, -0.3, 0.0]],
                      "wrist_in_torso_m": [[0.0, -0.3, 0.27], [0.01, -0.3, 0.27], [0.02, -0.3, 0.27]],
                      "upper_arm_m": 0.3, "forearm_m": 0.27}
CLIENT_SOLVE_SEED = {"camera": {"fx_px": 1400, "fy_px": 1400, "cx_px": 960, "cy_px": 540},
                     "elbow_px": [900, 700], "wrist_px": [880, 860], "shoulder_in_camera_m": [-0.1, 0.05, 2.5],
                     "side": "right", "best_only": True}


def _coco_person(k=17):
    return {"keypoints": [[900.0 + i, 600.0 + 10 * i] for i in range(k)], "keypoint_scores": [0.9] * k}


KEYPOINT_SEEDS = {
    "openpose": {"version": 1.3, "people": [{"pose_keypoints_2d": [v for i in range(25)
                                                                   for v in (900.0 + i, 600.0 + 10 * i, 0.9)]}]},
    "coco17": [_coco_person(), _coco_person()],
    "mediapipe": {"landmarks": [{"x": 0.4 + 0.01 * i, "y": 0.3 + 0.01 * i, "visibility": 0.9} for i in range(33)]},
}


def write_inputs(folder: Path) -> dict[str, Path]:
    """Fixed files every case may name: valid seeds, missing, a directory, empty,
    non-UTF-8, not JSON, deeply nested, huge numbers, an unwritable place."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {"solve": json.dumps(SOLVE_SEED), "motion": json.dumps(MOTION_SEED),
             "empty": "", "spaces": "  \n ", "garbage": "{not json", "nested": "[" * 100_000 + "]" * 100_000,
             "huge_int": json.dumps(SOLVE_SEED).replace("1400", "1" + "0" * 400, 1),
             "giant_int": json.dumps(MOTION_SEED).replace("0.04", "1" + "0" * 5000, 1),
             "inf": json.dumps(SOLVE_SEED).replace("960", "1e400", 1),
             "model_bad": "[model\nname = 3\n", "camera_bad": "%YAML:1.0\ncamera_matrix: 3\n"}
    for fmt, doc in KEYPOINT_SEEDS.items():
        files[f"kp_{fmt}"] = json.dumps(doc)
    paths = {name: folder / f"{name}.json" for name in files}
    for name, text in files.items():
        paths[name].write_text(text, encoding="utf-8")
    paths["latin1"] = folder / "latin1.json"
    paths["latin1"].write_bytes(b'{"camera": "\xe9\xff"}')
    paths["missing"] = folder / "no_such_file.json"
    paths["dir"] = folder / "a_folder"
    paths["dir"].mkdir(exist_ok=True)
    paths["empty_dir"] = folder / "empty_folder"
    paths["empty_dir"].mkdir(exist_ok=True)
    paths["work"] = folder / "work"  # where cases write their own files
    paths["work"].mkdir(exist_ok=True)
    paths["unwritable"] = Path("/proc/armpose-fuzz/plot.png")
    paths["no_parent"] = folder / "missing_dir" / "plot.png"
    return paths


if __name__ == "__main__":  # a longer run: python tests/cli_fuzz.py [cases] [seed]
    import random
    import tempfile
    import time

    sys.path.insert(0, str(Path(__file__).parent))
    from cli_fuzz_cases import random_case

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_inputs(Path(tmp))
        seen, bad, crashes, internal, refused, t0 = set(), {}, 0, 0, 0, time.monotonic()
        for i in range(n):
            argv, stdin = random_case(rng, paths)
            key = (tuple(argv), stdin)
            if key in seen:
                continue
            seen.add(key)
            outcome = run_cli(argv, stdin)
            problem = verdict(outcome)
            crashes += outcome.crash is not None or "Traceback" in outcome.stderr
            internal += ": error: internal:" in outcome.stderr
            refused += outcome.code == 2
            if problem:
                files = [Path(a).read_bytes()[:300] for a in argv if a.startswith(str(paths["work"])) and Path(a).is_file()]
                bad.setdefault(problem[:160], (argv, stdin[:300] or b"; ".join(files)))
        print(f"{len(seen)} distinct cases in {time.monotonic() - t0:.0f} s: {refused} refused (exit 2), "
              f"{crashes} stack traces, {internal} caught by the last-resort boundary; "
              f"{len(bad)} distinct problems", file=sys.__stdout__)
        for problem, (argv, stdin) in sorted(bad.items()):
            print(f"- {problem}\n    argv={argv} stdin={stdin!r}", file=sys.__stdout__)

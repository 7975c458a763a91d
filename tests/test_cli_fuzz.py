"""The command line never shows a stack trace: every bad input is one stderr line naming
the flag, file or JSON field, exit 2 (issue 13 item 8). A hypothesis fuzz over every
subcommand (tests/cli_fuzz_cases.py) plus the known bad inputs, each with its message."""

from __future__ import annotations

import json
import random
import re
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cli_fuzz import (CLIENT_SOLVE_SEED, ERROR_LINE, KEYPOINT_SEEDS, MOTION_POINTS_SEED, MOTION_SEED, SOLVE_SEED,
                      run_cli, verdict, write_inputs)
from cli_fuzz_cases import random_case

POSITIONALS = {"root", "input", "inputs", "format", "what", "COMMAND", "STUDY", "CALL", "arguments", "request"}


def _schema_names() -> set[str]:
    names: set[str] = set()
    stack = [SOLVE_SEED, MOTION_SEED, MOTION_POINTS_SEED, CLIENT_SOLVE_SEED, *KEYPOINT_SEEDS.values()]
    while stack:
        v = stack.pop()
        if isinstance(v, dict):
            names |= set(v)
            stack += v.values()
        elif isinstance(v, list):
            stack += v
    return names


def _flags() -> set[str]:
    """Every option string and dest of every subcommand (and nested one)."""
    import argparse

    from armpose.cli import build_parser

    out, stack = set(), [build_parser()]
    while stack:
        parser = stack.pop()
        for action in parser._actions:
            out |= {o.lstrip("-") for o in action.option_strings} | {action.dest}
            if isinstance(action, argparse._SubParsersAction):
                stack += list(action.choices.values())
    return out


KNOWN = None


def names_a_field(outcome, argv: list[str], stdin: bytes) -> bool:
    """Exit-2 line's FIELD is a flag, a positional, a name of the input schema, a file
    of the command line, or text of the input."""
    global KNOWN
    if KNOWN is None:
        KNOWN = _schema_names() | _flags() | POSITIONALS | {"ARMPOSE_INSECURE", "fx_px", "fy_px", "cx_px", "cy_px",
                                                            "q_rad", "joint_angles_rad", "q"}
    field = ERROR_LINE.match(outcome.stderr.strip()).group("field")
    if field in argv or any(field.startswith(a) or a.startswith(field) for a in argv if len(a) > 1):
        return True
    if field.split(" ")[0].lstrip("-") in KNOWN:  # a flag ("--camera FX" too)
        return True
    tokens = re.findall(r"[A-Za-z_][\w-]*", field)
    text = stdin.decode("utf-8", "replace")
    return any(t in KNOWN or t in text for t in tokens)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return write_inputs(tmp_path_factory.mktemp("cli_fuzz"))


BUDGET_S = 30.0  # the fuzz stops drawing new cases after this (bounded well under a minute on a loaded machine)
_started: list[float] = []


@settings(max_examples=1000, deadline=None, database=None, derandomize=True,  # the same cases on every run
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.randoms(use_true_random=False))
def test_cli_fuzz_no_traceback_one_line_named_field(inputs, rng: random.Random):
    if not _started:
        _started.append(time.monotonic())
    # Draw the case before the time check: Hypothesis replays the same draws, and a case
    # that stops drawing early (budget spent on a slow machine) reads as flaky generation.
    argv, stdin = random_case(rng, inputs)
    if time.monotonic() - _started[0] > BUDGET_S:
        return
    outcome = run_cli(argv, stdin)
    problem = verdict(outcome)
    assert problem is None, (problem, argv, stdin[:300])
    if outcome.code == 2:
        assert names_a_field(outcome, argv, stdin), (outcome.stderr, argv)


# --- the known bad inputs of issue 13, each with the field it must name -----------------

def _doc_with(path, value, seed=SOLVE_SEED):
    doc = json.loads(json.dumps(seed))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return json.dumps(doc).encode()


KNOWN_BAD = [
    # (argv with {names} of the fixed files, stdin, regex the one line must match)
    (["solve"], b'{"camera": "\xe9"}', r"input: stdin is not UTF-8"),
    (["solve", "{latin1}"], b"", r"input: .*latin1.json is not UTF-8"),
    (["check-motion"], b"\xff\xfe", r"input: stdin is not UTF-8"),
    (["solve"], _doc_with(["camera", "fx_px"], 10**400), r"camera\.fx_px: number beyond the float range"),
    (["solve"], json.dumps(SOLVE_SEED).replace("1400", "1e400", 1).encode(), r"camera\.fx_px: number beyond the float"),
    (["solve", "{giant_int}"], b"", r"input|number beyond"),
    (["check-motion"], json.dumps(MOTION_SEED).replace("0.04", "1" + "0" * 5000).encode(),
     r"timestamps_s\[1\]: number beyond the float range"),
    (["solve"], _doc_with(["camera", "width_px"], "abc"), r"camera\.width_px: must be a number"),
    (["solve"], _doc_with(["camera"], {"fx": 1400, "fy": 1400, "cx": 960, "cy": 540, "width": "abc"}),
     r"camera\.width: must be a number"),  # the older key names are read too
    (["solve"], _doc_with(["camera", "width_px"], [1920]), r"camera\.width_px: must be a number"),
    (["solve"], _doc_with(["camera", "width_px"], 1920.5), r"camera\.width_px: must be a whole number"),
    (["solve"], b"[" * 100_000 + b"]" * 100_000, r"input: nested deeper than"),
    (["solve"], _doc_with(["options"], json.loads("[" * 70 + "]" * 70)), r"options: nested deeper than"),
    (["check-motion", "{motion}", "--plot", "{unwritable}"], b"", r"--plot: folder /proc/armpose-fuzz does not"),
    (["check-motion", "{motion}", "--plot", "{no_parent}"], b"", r"--plot: folder .*missing_dir does not exist"),
    (["check-motion", "{motion}", "--plot", "{dir}"], b"", r"--plot: .* is a folder"),
    (["check-motion", "{motion}", "--plot", "{solve}"], b"", r"--plot: .*solve.json: the name must end in one of"),
    (["keypoints", "coco17", "{ragged}", "--camera", "1400", "1400", "960", "540", "--shoulder-depth-m", "2.5"], b"",
     r"ragged\.json.*keypoints"),
    (["keypoints", "coco17", "{kp_coco17}", "--camera", "1400", "1400", "960", "540", "--scale-free",
      "--person", "-1"], b"", r"--person: must be >= 0"),
    (["keypoints", "coco17", "{kp_coco17}", "--camera", "-1", "1400", "960", "540", "--scale-free"], b"",
     r"--camera FX: must be > 0"),
    (["keypoints", "coco17", "{kp_coco17}", "--camera", "1400", "1400", "nan", "540", "--scale-free"], b"",
     r"--camera CX: must be a finite number"),
    (["keypoints", "coco17", "{kp_coco17}", "--camera", "1400", "1400", "960", "540", "--shoulder-depth-m", "inf"],
     b"", r"--shoulder-depth-m: must be a finite number"),
    (["keypoints", "coco17", "{missing}", "--camera", "1400", "1400", "960", "540", "--scale-free"], b"",
     r"inputs: .*no_such_file.json: no such file"),
    (["keypoints", "coco17", "{empty_dir}", "--camera", "1400", "1400", "960", "540", "--scale-free"], b"",
     r"inputs: no JSON file found"),
    (["keypoints", "coco17", "{kp_coco17}", "--camera-file", "{empty}", "--scale-free"], b"", r"empty\.json"),
    (["solve", "{missing}"], b"", r"input: cannot read .*no_such_file.json"),
    (["solve", "{dir}"], b"", r"input: .*a_folder is a folder, not a file"),
    (["check-motion", "{dir}"], b"", r"input: .*a_folder is a folder, not a file"),
    (["solve"], b"", r"input: stdin is empty"),
    (["solve", "{empty}"], b"", r"input: .*empty\.json is empty"),
    (["check-motion"], b" \n", r"input: stdin is empty"),
    (["solve", "--model", "{dir}"], json.dumps(SOLVE_SEED).encode(), r"--model: .*a_folder is a folder"),
    (["model", "show", "--model", "{latin1}"], b"", r"--model: .*latin1.json is not UTF-8"),
    (["model", "urdf", "--upper-arm-m", "-1"], b"", r"--upper-arm-m: must be > 0"),
    (["solve", "--indent", "abc"], b"", r"--indent: invalid int value"),
    (["solve", "--bogus"], b"", r"--bogus: unrecognized"),
    (["nonsense"], b"", r"COMMAND: invalid choice"),
    ([], b"", r"COMMAND: required"),
    (["keypoints", "coco17", "{kp_coco17}"], b"", r"--camera-file: one of --camera-file --camera is required"),
    (["check-motion"], json.dumps({**MOTION_SEED, "q_rad": [[1, 2, 3, 4], [1, 2]]}).encode(),
     r"q_rad: must be a regular nested list"),
    (["check-motion"], json.dumps({**MOTION_SEED, "q_rad": "abc"}).encode(), r"q_rad: must be a list of numbers"),
    (["check-motion"], json.dumps({**MOTION_SEED, "smoothing_window": 1.5}).encode(), r"smoothing_window: must be"),
    (["client", "--timeout-s", "-1", "health"], b"", r"--timeout-s: must be > 0"),
    (["client", "--target", "127.0.0.1:1", "--timeout-s", "2", "solve"], b'{"camera": 3}',
     r"camera: must be a JSON object"),
    (["client", "--target", "127.0.0.1:1", "--timeout-s", "2", "solve"],
     b'{"camera": {"fx_px": 1, "fy_px": 1, "cx_px": 1, "cy_px": 1}, "elbow_px": [1, 2], "wrist_px": [1, 2, 3]}',
     r"wrist_px: must hold 2 numbers"),
    (["client", "--target", "127.0.0.1:1", "--timeout-s", "2", "health"], b"", r"--target: UNAVAILABLE"),
    (["client", "--tls-cert", "{solve}", "health"], b"", r"--tls-key: a client certificate needs its key"),
    (["client", "--token-file", "{missing}", "health"], b"", r"--token-file: .*no such file"),
    (["eval", "compare", "--sigmas", "1,a"], b"", r"--sigmas: must be comma-separated numbers"),
    (["eval", "robustness", "--out", "{solve}"], b"", r"--out: .*solve.json is a file"),
    (["eval", "robustness", "--postures", "0"], b"", r"--postures: must be in 1\.\."),
    (["demo", "--frames", "-5"], b"", r"--frames: must be in 1\.\."),
    (["serve", "--port", "-1"], b"", r"--port: must be in 0\.\.65535"),
    (["serve", "--host", "0.0.0.0"], b"", r"--host: refusing plaintext on non-loopback address"),
]


@pytest.mark.parametrize("argv, stdin, expected", KNOWN_BAD, ids=[" ".join(c[0])[:60] or "(none)" for c in KNOWN_BAD])
def test_known_bad_input_one_line_naming_the_field(tmp_path, argv, stdin, expected):
    inputs = write_inputs(tmp_path)
    ragged = inputs["work"] / "ragged.json"
    ragged.write_text(json.dumps([{"keypoints": [[900.0, 600.0]] * 5 + [[900.0]] + [[1.0, 2.0]] * 11}]))
    names = {k: str(v) for k, v in inputs.items()} | {"ragged": str(ragged)}
    outcome = run_cli([a.format(**names) for a in argv], stdin)
    assert verdict(outcome) is None, (verdict(outcome), outcome.stderr)
    assert outcome.code == 2, (outcome.code, outcome.stderr)
    assert re.search(expected, outcome.stderr), outcome.stderr

"""Random ``armpose`` command lines and inputs for the CLI fuzz (tests/cli_fuzz.py):
mutated seed JSON (values swapped for wrong types, huge, non-finite, ragged or deep;
keys dropped or added; text truncated, non-UTF-8, numbers beyond float range) and
argument lists drawn from every subcommand's flags with good and bad values."""

from __future__ import annotations

import copy
import json
import random
import re
from pathlib import Path

from cli_fuzz import CLIENT_SOLVE_SEED, KEYPOINT_SEEDS, MOTION_POINTS_SEED, MOTION_SEED, SOLVE_SEED

BAD_VALUES = ["abc", "", None, True, False, -1, 0, 1, 2.5, -0.0, 1e308, -1e308, 5e-324, 10**400, -(10**400),
              2**63, -(2**63) - 1, float("nan"), float("inf"), float("-inf"), [], {}, [1], [1, 2, 3], [[1, 2], [3]],
              [[1, 2], [3, 4]], {"a": 1}, "1e400", "NaN", [None, None], ["a", "b"], "x" * 10_000, [True, False],
              [[[[[[[[[[[[1]]]]]]]]]]]], [1e400, 0], [0.5, "a"]]
NUMBERS = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
FLOATS = ["0", "-1", "1", "2.5", "nan", "inf", "-inf", "1e400", "abc", "", "1e-320", "30", "1e308", "0x10"]
INTS = ["0", "-1", "1", "2", "3", "100", "abc", "1.5", "", "99999999999999999999", "-99999", "1e3"]


def _paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def mutate_doc(rng: random.Random, seed) -> object:
    """A copy of ``seed`` with 1-3 structural mutations."""
    doc = copy.deepcopy(seed)
    for _ in range(rng.randint(1, 3)):
        paths = list(_paths(doc))
        path = rng.choice(paths)
        op = rng.random()
        if not path:
            if op < 0.3:
                doc = rng.choice(BAD_VALUES)
            continue
        parent, key = _get(doc, path[:-1]), path[-1]
        if op < 0.55:
            parent[key] = copy.deepcopy(rng.choice(BAD_VALUES))
        elif op < 0.7 and isinstance(parent, dict):
            del parent[key]
        elif op < 0.8 and isinstance(parent, dict):
            parent[rng.choice(["bogus", "frame", "q", "camera_file", "Camera", "timestamps"])] = rng.choice(BAD_VALUES)
        elif op < 0.9 and isinstance(parent, list):  # ragged / shorter / longer arrays
            if rng.random() < 0.5:
                del parent[key]
            else:
                parent.insert(key, copy.deepcopy(parent[key]))
        elif isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool) and abs(parent[key]) < 1e300:
            parent[key] = rng.choice([parent[key] * 1e300, -parent[key], parent[key] + 0.5, str(parent[key])])
    return doc


def mutate_text(rng: random.Random, text: str) -> bytes:
    """Text-level damage that ``json.dumps`` cannot produce."""
    op = rng.random()
    if op < 0.25:
        numbers = list(NUMBERS.finditer(text))
        if numbers:
            m = rng.choice(numbers)
            new = rng.choice(["1e400", "-1e400", "1" + "0" * 400, "1" + "0" * 5000, "NaN", "Infinity", "-0", "01"])
            text = text[:m.start()] + new + text[m.end():]
    elif op < 0.35:
        text = text[:rng.randrange(len(text) + 1)]
    elif op < 0.42:
        depth = rng.choice([50, 1000, 100_000])
        text = "[" * depth + text + "]" * depth
    elif op < 0.47:
        return text.encode()[: rng.randrange(len(text) + 1)] + rng.choice([b"\xff", b"\xc3", b"\xe9", b"\x80\x80"])
    elif op < 0.5:
        return rng.choice([b"", b" ", b"\n", b"null", b"[]", b"{}", b"\x00", bytes(rng.randrange(256) for _ in range(40))])
    return text.encode()


def json_input(rng: random.Random, seed) -> bytes:
    doc = mutate_doc(rng, seed) if rng.random() < 0.85 else copy.deepcopy(seed)
    return mutate_text(rng, json.dumps(doc))


def _file_or_stdin(rng, paths, seed, tmp: Path) -> tuple[list[str], bytes]:
    """An input argument: '-' with stdin bytes, a fixed bad path, or a mutated file."""
    r = rng.random()
    if r < 0.6:
        return (["-"] if rng.random() < 0.5 else []), json_input(rng, seed)
    if r < 0.85:
        return [str(paths[rng.choice(["missing", "dir", "empty", "spaces", "garbage", "nested", "huge_int",
                                      "giant_int", "inf", "latin1", "solve", "motion"])])], b""
    f = tmp / f"case_{rng.randrange(1 << 30)}.json"
    f.write_bytes(json_input(rng, seed))
    return [str(f)], b""


def _maybe(rng, p, items):
    return list(items) if rng.random() < p else []


def _model_flag(rng, paths):
    return ["--model", str(paths[rng.choice(["missing", "dir", "empty", "model_bad", "latin1"])])]


def solve_case(rng, paths, tmp):
    args, stdin = _file_or_stdin(rng, paths, SOLVE_SEED, tmp)
    argv = ["solve"] + args + _maybe(rng, 0.2, ["--best"]) + _maybe(rng, 0.2, ["--strict"])
    argv += _maybe(rng, 0.15, ["--indent", rng.choice(INTS)]) + (_model_flag(rng, paths) if rng.random() < 0.08 else [])
    return argv, stdin


def check_motion_case(rng, paths, tmp):
    args, stdin = _file_or_stdin(rng, paths, rng.choice([MOTION_SEED, MOTION_POINTS_SEED]), tmp)
    argv = ["check-motion"] + args + _maybe(rng, 0.15, ["--fail-on-violation"])
    argv += _maybe(rng, 0.15, ["--indent", rng.choice(INTS)]) + (_model_flag(rng, paths) if rng.random() < 0.08 else [])
    if rng.random() < 0.12:
        argv += ["--plot", str(paths[rng.choice(["unwritable", "no_parent", "dir"])])]
    return argv, stdin


def keypoints_case(rng, paths, tmp):
    fmt = rng.choice(list(KEYPOINT_SEEDS) + ["mmpose", "auto", "bogus"])
    seed = KEYPOINT_SEEDS.get(fmt) or KEYPOINT_SEEDS[rng.choice(list(KEYPOINT_SEEDS))]
    inputs = []
    for _ in range(rng.randint(1, 3)):
        if rng.random() < 0.75:
            f = tmp / f"kp_{rng.randrange(1 << 30)}.json"
            f.write_bytes(json_input(rng, seed) if rng.random() < 0.8 else json.dumps(seed).encode())
            inputs.append(str(f))
        else:
            inputs.append(str(paths[rng.choice(["missing", "dir", "empty_dir", "empty", "latin1", "nested",
                                                "huge_int", "garbage"])]))
    argv = ["keypoints", fmt] + inputs
    if rng.random() < 0.85:
        argv += ["--camera"] + [rng.choice(FLOATS + ["1400", "960", "540"] * 3) for _ in range(rng.choice([4, 4, 4, 3]))]
    else:
        argv += ["--camera-file", str(paths[rng.choice(["missing", "dir", "empty", "camera_bad", "latin1"])])]
    argv += (["--shoulder-depth-m", rng.choice(FLOATS + ["2.5"] * 4)] if rng.random() < 0.7 else ["--scale-free"])
    argv += _maybe(rng, 0.3, ["--person", rng.choice(INTS)]) + _maybe(rng, 0.2, ["--fps", rng.choice(FLOATS)])
    argv += _maybe(rng, 0.2, ["--side", rng.choice(["right", "left", "up"])])
    if fmt == "mediapipe" or rng.random() < 0.1:
        argv += ["--image-size", rng.choice(INTS + ["1920"] * 4), rng.choice(INTS + ["1080"] * 4)]
    for flag in ("--upper-arm-m", "--forearm-m", "--sigma-px"):
        argv += _maybe(rng, 0.1, [flag, rng.choice(FLOATS)])
    return argv, b""


def model_case(rng, paths, tmp):
    argv = ["model", rng.choice(["show", "urdf", "json", "bogus"])]
    if rng.random() < 0.4:
        argv += _model_flag(rng, paths)
    for flag in ("--upper-arm-m", "--forearm-m"):
        argv += _maybe(rng, 0.3, [flag, rng.choice(FLOATS)])
    argv += _maybe(rng, 0.2, ["--side", rng.choice(["right", "left", "middle"])])
    return argv, b""


def serve_case(rng, paths, tmp):
    argv = ["serve"]
    options = {"--host": ["127.0.0.1", "0.0.0.0", "::", "localhost", "", "10.0.0.1", "not a host"],
               "--port": INTS + ["70000", "65535"], "--workers": INTS, "--max-message-bytes": INTS + ["1023"],
               "--max-batch-frames": INTS, "--grace-s": FLOATS, "--log-level": ["INFO", "debug", "LOUD", ""],
               "--model": [str(paths[k]) for k in ("missing", "dir", "empty", "model_bad")],
               "--tls-cert": [str(paths[k]) for k in ("missing", "dir", "empty", "solve")],
               "--tls-key": [str(paths[k]) for k in ("missing", "dir", "empty", "solve")],
               "--tls-client-ca": [str(paths[k]) for k in ("missing", "dir", "empty")],
               "--token-file": [str(paths[k]) for k in ("missing", "dir", "empty", "latin1", "solve")]}
    for flag, values in options.items():
        if rng.random() < 0.25:
            argv += [flag, rng.choice(values)]
    argv += _maybe(rng, 0.1, ["--insecure"])
    return argv, b""


def client_case(rng, paths, tmp):
    call = rng.choice(["health", "model", "solve", "batch", "check-motion", "bogus"])
    argv = ["client", "--target", rng.choice(["127.0.0.1:1", "127.0.0.1:1", "[::1]:1", "bad target"]),
            "--timeout-s", rng.choice(["0.5", "0.5", "0.5", "-1", "nan", "abc", "0"])]
    for flag in ("--tls-ca", "--tls-cert", "--tls-key", "--token-file"):
        if rng.random() < 0.1:
            argv += [flag, str(paths[rng.choice(["missing", "dir", "empty", "solve"])])]
    argv += [call]
    stdin = b""
    if call in ("solve", "batch", "check-motion"):
        seed = MOTION_SEED if call == "check-motion" else CLIENT_SOLVE_SEED
        args, stdin = _file_or_stdin(rng, paths, seed, tmp)
        argv += args
    return argv, stdin


def eval_demo_case(rng, paths, tmp):
    if rng.random() < 0.4:
        argv = ["demo"]
        for flag in ("--frames", "--single-frames", "--chunk", "--seed"):
            argv += _maybe(rng, 0.4, [flag, rng.choice(INTS)])
        return argv + _maybe(rng, 0.4, ["--sigma-px", rng.choice(FLOATS)]), b""
    study = rng.choice(["robustness", "compare", "all", "bogus"])
    argv = ["eval", study, "--no-progress"]
    for flag in ("--postures", "--trials", "--sequences", "--frames", "--seed"):
        if rng.random() < 0.3 and (study in ("all", "bogus") or (flag in ("--postures", "--trials")) == (study == "robustness")
                                   or flag == "--seed"):
            argv += [flag, rng.choice(INTS)]
    if study in ("compare", "all") and rng.random() < 0.5:
        argv += ["--sigmas", rng.choice(["0,1,2", "a,b", "", "1,,2", "nan", "-1,2", "1e400", "0"])]
    if rng.random() < 0.2:  # (a fresh folder: eval creates --out)
        argv += ["--out", rng.choice([str(paths["unwritable"]), str(paths["solve"]),
                                      str(tmp / f"out_{rng.randrange(1 << 30)}" / "new")])]
    if rng.random() < 0.2:
        argv += _model_flag(rng, paths)
    return argv, b""


def random_argv_case(rng, paths, tmp):
    """Argument soup: random tokens, flags of the wrong command, nothing at all."""
    tokens = ["solve", "keypoints", "model", "eval", "serve", "client", "demo", "check-motion", "-", "--help-me",
              "--model", "--best", "--camera", "1", "-1", "nan", "\x00", "é", "--", "--port", "coco17", "show"]
    return [rng.choice(tokens) for _ in range(rng.randint(0, 5))], b""


# Commands the generic generator leaves alone: long-running when their arguments are good
# (they have their own generators above, with the long work replaced by a stop).
LONG_RUNNING = {"serve", "demo", "eval", "corpus"}
_PARSERS: list = []


def _subcommands():
    """(name, parser) of every registered subcommand, nested ones as "client solve"."""
    import argparse

    from armpose.cli import build_parser

    if not _PARSERS:
        stack = [("", build_parser())]
        while stack:
            prefix, parser = stack.pop()
            subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
            if not subs:
                _PARSERS.append((prefix.strip(), parser))
            for action in subs:
                stack += [(f"{prefix} {name}", sub) for name, sub in action.choices.items()]
    return [(n, p) for n, p in _PARSERS if n.split(" ")[0] not in LONG_RUNNING]


def _value(rng, action, paths):
    if action.choices:
        return rng.choice(list(action.choices)) if rng.random() < 0.9 else "bogus"
    if action.type is int:
        return rng.choice(INTS)
    if action.type is float:
        return rng.choice(FLOATS)
    return str(paths[rng.choice(["solve", "motion", "kp_coco17", "kp_openpose", "kp_mediapipe", "missing", "dir",
                                 "empty_dir", "empty", "latin1", "nested", "huge_int", "garbage", "camera_bad",
                                 "model_bad", "no_parent", "unwritable"])])


def _values(rng, action, paths):
    n = action.nargs
    count = n if isinstance(n, int) else {None: 1, "?": rng.randint(0, 1), "+": rng.randint(1, 2),
                                         "*": rng.randint(0, 2)}.get(n, 1)
    return [_value(rng, action, paths) for _ in range(count)]


def generic_case(rng, paths, tmp):
    """Any registered subcommand (those of other modules too), its flags drawn from its
    parser: choices, ints, floats, files; each flag present with probability 0.3."""
    import argparse

    name, parser = rng.choice(_subcommands())
    argv = name.split(" ")
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if not action.option_strings:
            argv += _values(rng, action, paths)
        elif rng.random() < 0.3:
            flag = action.option_strings[-1]
            argv += [flag] if action.nargs == 0 else [flag, *_values(rng, action, paths)]
    return argv, b""


GENERATORS = [(solve_case, 5), (check_motion_case, 4), (keypoints_case, 5), (model_case, 1), (serve_case, 2),
              (client_case, 2), (eval_demo_case, 1), (random_argv_case, 1), (generic_case, 3)]


def random_case(rng: random.Random, paths: dict[str, Path]) -> tuple[list[str], bytes]:
    """One ``(argv, stdin)`` case (files it needs are written next to the fixed ones)."""
    gen = rng.choices([g for g, _ in GENERATORS], weights=[w for _, w in GENERATORS])[0]
    return gen(rng, paths, paths["work"])

"""Assertions that print both sides (Pinocchio's assertApprox habit)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def assert_close(actual, expected, tol: float, what: str = "") -> None:
    """Fail with both arrays and the worst difference when |actual − expected| > tol."""
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    diff = np.abs(a - e)
    worst = float(diff.max()) if diff.size else 0.0
    assert a.shape == e.shape and worst <= tol, (
        f"{what}: |difference| {worst:.3e} > {tol:.1e}\n actual:   {a.tolist()}\n expected: {e.tolist()}")


def run_cli(args, capsys, stdin_text: str | None = None) -> tuple[int, str, str]:
    """``armpose ARGS`` in this process (faster than a subprocess): (exit code, stdout, stderr)."""
    import io
    import sys

    from armpose.cli import main

    capsys.readouterr()
    old_stdin = sys.stdin
    if stdin_text is not None:
        sys.stdin = io.StringIO(stdin_text)
    try:
        code = main([str(a) for a in args])
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code or 0)
    finally:
        sys.stdin = old_stdin
    out = capsys.readouterr()
    return code, out.out, out.err


def load_tool(name: str):
    """The module ``tools/<name>.py`` (the vector generators are scripts, not a package)."""
    spec = importlib.util.spec_from_file_location(name, REPO / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module

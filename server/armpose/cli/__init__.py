"""The ``armpose`` command line. Each subcommand lives in its own module here and
exposes ``register(subparsers)``; add new ones to :data:`COMMANDS`.

Exit codes: 0 done; 1 done, but some results are flagged (``solve``: frames with invalid
input; ``check-motion --fail-on-violation``: limits exceeded) or an internal error; 2 bad
input or arguments, reported as one stderr line ``armpose[ CMD]: error: FIELD: reason``
naming the flag, file or JSON field.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from armpose.errors import ArmPoseError

# Module names under armpose.cli, in the order they appear in --help.
COMMANDS = ["solve", "keypoints", "calibrate", "track", "model", "eval", "serve", "client", "demo", "check_motion",
            "corpus"]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one line ``PROG: error: FIELD: reason``
    (exit 2) instead of the usage block; ``--help`` still prints the usage."""

    def error(self, message: str):  # noqa: D102 - argparse API
        field, reason = "arguments", message
        if m := re.match(r"argument ([^:]+): (.*)", message, re.S):
            field, reason = m.group(1).split("/")[0], m.group(2)
        elif m := re.match(r"the following arguments are required: (.*)", message):
            field, reason = m.group(1).split(",")[0].strip(), "required"
        elif m := re.match(r"unrecognized arguments: (.*)", message):
            field, reason = m.group(1).split(" ")[0] or repr(m.group(1)), f"unrecognized argument(s) {m.group(1)!r}"
        elif m := re.match(r"one of the arguments (\S+)(.*) is required", message):
            field, reason = m.group(1), f"one of {m.group(1)}{m.group(2)} is required"
        self.exit(2, f"{self.prog}: error: {_one_line(field) or repr(field)}: {_one_line(reason)}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = OneLineParser(prog="armpose", description="3D arm postures from a calibrated camera.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=OneLineParser)
    for name in COMMANDS:
        importlib.import_module(f"armpose.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point: run a subcommand; bad input prints one line and exits 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except ArmPoseError as exc:
        print(f"armpose: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - the last resort for bugs; known bad input never gets here
        print(f"armpose: error: internal: {type(exc).__name__}: {_one_line(exc)} (a bug: please report)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

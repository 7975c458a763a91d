"""The ``armpose`` command line. Each subcommand lives in its own module here and
exposes ``register(subparsers)``; add new ones to :data:`COMMANDS`."""

from __future__ import annotations

import argparse
import importlib
import sys

from armpose.errors import ArmPoseError

# Module names under armpose.cli, in the order they appear in --help.
COMMANDS = ["solve", "keypoints", "calibrate", "track", "model", "eval", "serve", "client", "demo", "check_motion",
            "corpus"]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(prog="armpose", description="3D arm postures from a calibrated camera.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"armpose.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point: run a subcommand; domain errors print one line and exit 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except ArmPoseError as exc:
        print(f"armpose: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

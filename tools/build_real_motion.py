"""Build the real-motion trials (``<trial>.npz``) from fetched copies of their sources.

The sources and their marker → joint-centre rules are in
``armpose.realmotion.sources``; the redistributable ones (Apache-2.0) are committed in
``benchmarks/data/real_motion/``. The others (no licence, GPL-3.0) must not be committed:
build them into a directory of your own and point ``$ARMPOSE_REAL_MOTION_DIR`` at it.

Usage::

    # a bare git directory per repository (e.g. from `git clone --bare`):
    python tools/build_real_motion.py --git-dir opensim-org/opensim-models=/path/opensim-models.git \\
        --out ~/armpose-real-motion hamner_running rajagopal_running
    # or a directory holding <owner>+<name>/repo bare copies:
    python tools/build_real_motion.py --mirror-root /work/.mirror --out DIR --all
    # or one file directly:
    python tools/build_real_motion.py --file hamner_running=subject02_running.trc --out DIR hamner_running

Reading C3D needs ezc3d (``pip install -e '.[realmotion]'``). Frames before the first
and after the last frame where some arm is complete are trimmed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from armpose.errors import InvalidInputError
from armpose.realmotion.readers import read_c3d, read_trc
from armpose.realmotion.sources import SOURCES, SIDES, trial_source
from armpose.realmotion.trial import COMMITTED_DIR, save_trial


def _extract(git_dir: Path, commit: str, path: str, into: Path) -> Path:
    out = into / Path(path).name
    try:
        data = subprocess.run(["git", f"--git-dir={git_dir}", "show", f"{commit}:{path}"], check=True,
                              capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        raise InvalidInputError("git-dir", f"{git_dir}: cannot read {commit[:7]}:{path}") from exc
    out.write_bytes(data)
    return out


def build(trial: str, file: Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict]:
    """Timestamps, arrays and metadata of ``trial`` from its marker ``file``."""
    source = trial_source(trial)
    markers = read_trc(file) if file.suffix.lower() == ".trc" else read_c3d(file)
    arrays = source.build(markers)
    stats = arrays.pop("stats")
    ok = np.isfinite(arrays["R_world_body"]).all(axis=(1, 2))
    complete = np.zeros_like(ok)
    for side in source.arms:
        arm = ok.copy()
        for joint in ("shoulder", "elbow", "wrist"):
            arm &= np.isfinite(arrays[f"{side}_{joint}_m"]).all(axis=1)
        complete |= arm
    if not complete.any():
        raise InvalidInputError("trial", f"{trial}: no frame with a complete arm")
    first, last = np.flatnonzero(complete)[[0, -1]]
    keep = slice(int(first), int(last) + 1)
    meta = {"source": source.name, "repo": source.repo, "commit": source.commit, "file": source.files[trial],
            "licence": source.licence, "attribution": source.attribution, "rate_hz": markers.rate_hz,
            "arms": [s for s in SIDES if s in source.arms], "lengths": stats, "first_frame": int(first),
            "world_up": list(source.world_up)}
    return markers.time_s[keep] - markers.time_s[first], {k: v[keep] for k, v in arrays.items()}, meta


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("trials", nargs="*", help="trial names (default with --all: every trial)")
    p.add_argument("--all", action="store_true", help="every trial of every source")
    p.add_argument("--git-dir", action="append", default=[], metavar="OWNER/NAME=PATH", help="bare git dir of a repo")
    p.add_argument("--mirror-root", type=Path, help="directory with <owner>+<name>/repo bare copies")
    p.add_argument("--file", action="append", default=[], metavar="TRIAL=PATH", help="a trial's marker file")
    p.add_argument("--out", type=Path, help=f"output directory (default {COMMITTED_DIR} for redistributable trials)")
    args = p.parse_args(argv)
    try:
        trials = args.trials or ([t for s in SOURCES.values() for t in s.files] if args.all else [])
        if not trials:
            raise InvalidInputError("trials", "name trials or pass --all")
        git_dirs = dict(item.split("=", 1) for item in args.git_dir)
        files = {k: Path(v) for k, v in (item.split("=", 1) for item in args.file)}
        with tempfile.TemporaryDirectory() as tmp:
            for trial in trials:
                source = trial_source(trial)
                out = args.out or (COMMITTED_DIR if source.redistributable else None)
                if out is None:
                    raise InvalidInputError("out", f"{trial} ({source.licence}) may not be committed: give --out")
                if trial not in files:
                    git = git_dirs.get(source.repo) or (args.mirror_root / source.repo.replace("/", "+") / "repo"
                                                        if args.mirror_root else None)
                    if git is None:
                        raise InvalidInputError("git-dir", f"{trial}: give --git-dir {source.repo}=PATH or --file")
                    files[trial] = _extract(Path(git), source.commit, source.files[trial], Path(tmp))
                t, arrays, meta = build(trial, files[trial])
                out.mkdir(parents=True, exist_ok=True)
                save_trial(out / f"{trial}.npz", trial, t, arrays, meta)
                print(f"{trial}: {len(t)} frames, arms {meta['arms']} -> {out / (trial + '.npz')}")
    except (InvalidInputError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

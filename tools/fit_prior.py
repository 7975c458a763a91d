"""Fit the shipped posture prior to every committed real-motion trial and write it as
package data (``server/armpose/prior/data/posture_prior.npz``, read by
``armpose.prior.default_prior``).

    python tools/fit_prior.py [--out PATH]

Only the committed trials (Apache-2.0, armpose/realmotion/data/SOURCES.md) are used, so
that the file may be redistributed; ``$ARMPOSE_REAL_MOTION_DIR`` is ignored.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from armpose.prior.density import PosturePrior
from armpose.realmotion.priors import posture_samples
from armpose.realmotion.trial import COMMITTED_DIR, list_trials, load_trial

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "server/armpose/prior/data/posture_prior.npz"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = p.parse_args()
    names = [n for n in list_trials() if (COMMITTED_DIR / f"{n}.npz").exists()]
    prior = PosturePrior.fit(posture_samples([load_trial(n) for n in names]))
    prior.save(args.out)
    print(f"{args.out}: {len(prior.upper)} kernels from {', '.join(prior.sources)} "
          f"(trials {', '.join(names)}), κ_u {prior.kappa_upper:g}, κ_f {prior.kappa_fore:g}")


if __name__ == "__main__":
    main()

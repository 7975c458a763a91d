"""Evaluation: the paper's robustness study (§4.3, fig. 7) and ArmPose against an
iterative-fitting baseline, with the results page ``docs/RESULTS.md``.

Modules: :mod:`.metrics` (errors, branches, line fits), :mod:`.robustness` (fig. 7),
:mod:`.compare` (side by side on seeded sequences), :mod:`.iterative` (the
Levenberg–Marquardt baseline), :mod:`.plotting` (matplotlib, Agg),
:mod:`.report` (the results page), :mod:`.machine` (what the numbers ran on).
"""

"""Load the iterative baseline, which lives outside the product in ``benchmarks/``.

The file is imported by path (``importlib.util.spec_from_file_location``) from the
repository checkout that the editable install points at, or from the path in the
``ARMPOSE_BASELINE`` environment variable. Nothing is added to ``sys.path``.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

MODULE_NAME = "armpose_benchmarks_iterative_baseline"


def baseline_path() -> Path:
    """Path of ``benchmarks/iterative_baseline.py`` (``ARMPOSE_BASELINE`` overrides)."""
    override = os.environ.get("ARMPOSE_BASELINE")
    if override:
        return Path(override)
    return Path(__file__).resolve().parents[3] / "benchmarks" / "iterative_baseline.py"


def load_iterative_baseline() -> ModuleType:
    """The baseline module (cached in ``sys.modules`` under :data:`MODULE_NAME`)."""
    if MODULE_NAME in sys.modules:
        return sys.modules[MODULE_NAME]
    path = baseline_path()
    if not path.is_file():
        raise FileNotFoundError(f"iterative baseline not found at {path}; run from a source checkout "
                                "or set ARMPOSE_BASELINE")
    spec = importlib.util.spec_from_file_location(MODULE_NAME, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[MODULE_NAME] = module  # dataclasses need the module registered
    spec.loader.exec_module(module)
    return module

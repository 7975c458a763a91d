"""A subject's dimensions, estimated once and reused: the subject profile file.

TOML (or JSON, by the file's suffix), every length in metres — or in the unit of the
reference depth in the scale-free mode (``scale = "relative"``):

.. code-block:: toml

    scale = "metric"              # or "relative" (paper §4.1 scale-free mode)
    source = "armpose track clip/*.json"
    height_m = 1.75               # optional
    shoulder_width_m = 0.36       # shoulder joint centres
    torso_height_m = 0.50         # shoulder midpoint to hip midpoint
    hip_width_m = 0.26

    [right]
    upper_arm_m = 0.300
    upper_arm_std_m = 0.003
    forearm_m = 0.262
    forearm_std_m = 0.005

    [left]
    # the same keys
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from armpose.errors import InvalidInputError
from armpose.scene.types import SIDES, ArmLengths

_BODY_KEYS = ("height_m", "shoulder_width_m", "torso_height_m", "hip_width_m")
_ARM_KEYS = ("upper_arm_m", "upper_arm_std_m", "forearm_m", "forearm_std_m")


@dataclass
class SubjectProfile:
    """The dimensions of one person [m] (None where unknown)."""

    arms: dict[str, ArmLengths] = field(default_factory=dict)
    height_m: float | None = None
    shoulder_width_m: float | None = None
    torso_height_m: float | None = None
    hip_width_m: float | None = None
    scale: str = "metric"
    source: str = ""

    def to_dict(self) -> dict:
        """Plain dict in the file layout (module docstring)."""
        out: dict = {"scale": self.scale, "source": self.source}
        out.update({k: round(getattr(self, k), 6) for k in _BODY_KEYS if getattr(self, k) is not None})
        for side, arm in self.arms.items():
            out[side] = {k: round(float(getattr(arm, k)), 6) for k in _ARM_KEYS if math.isfinite(getattr(arm, k))}
        return out

    def save(self, path: str | Path) -> None:
        """Write TOML (``.toml``) or JSON (any other suffix)."""
        p = Path(path)
        d = self.to_dict()
        if p.suffix.lower() == ".toml":
            lines = ["# ArmPose subject profile (docs/TRACK.md)"]
            lines += [f"{k} = {json.dumps(v)}" for k, v in d.items() if not isinstance(v, dict)]
            for side in SIDES:
                if side in d:
                    lines += ["", f"[{side}]"] + [f"{k} = {v}" for k, v in d[side].items()]
            p.write_text("\n".join(lines) + "\n", encoding="utf-8")
        else:
            p.write_text(json.dumps(d, indent=2) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> "SubjectProfile":
        """Read a profile file.

        Raises:
            InvalidInputError: ``<path>: <key>`` for a missing file, bad syntax, an unknown
                side or a length that is not a positive number.
        """
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise InvalidInputError(f"{p}", f"cannot read the profile: {exc.strerror}") from exc
        try:
            doc = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
        except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
            raise InvalidInputError(f"{p}", f"not valid {'TOML' if p.suffix.lower() == '.toml' else 'JSON'}: {exc}") from exc
        if not isinstance(doc, dict):
            raise InvalidInputError(f"{p}", "the profile must be a table of keys")
        known = set(_BODY_KEYS) | set(SIDES) | {"scale", "source"}
        unknown = sorted(set(doc) - known)
        if unknown:
            raise InvalidInputError(f"{p}: {unknown[0]}", f"unknown key; known: {sorted(known)}")
        scale = doc.get("scale", "metric")
        if scale not in ("metric", "relative"):
            raise InvalidInputError(f"{p}: scale", f"must be 'metric' or 'relative', got {scale!r}")
        body = {k: _length(doc, k, f"{p}: {k}") for k in _BODY_KEYS}
        arms = {}
        for side in SIDES:
            table = doc.get(side)
            if table is None:
                continue
            if not isinstance(table, dict):
                raise InvalidInputError(f"{p}: {side}", "must be a table")
            bad = sorted(set(table) - set(_ARM_KEYS))
            if bad:
                raise InvalidInputError(f"{p}: {side}.{bad[0]}", f"unknown key; known: {list(_ARM_KEYS)}")
            values = {k: _length(table, k, f"{p}: {side}.{k}") for k in _ARM_KEYS}
            for k in ("upper_arm_m", "forearm_m"):
                if values[k] is None:
                    raise InvalidInputError(f"{p}: {side}.{k}", "missing")
            arms[side] = ArmLengths(values["upper_arm_m"], values["forearm_m"], values["upper_arm_std_m"] or 0.0,
                                    values["forearm_std_m"] or 0.0, f"profile {p.name}")
        return cls(arms=arms, scale=scale, source=str(doc.get("source", "")), **body)


def _length(table: dict, key: str, where: str) -> float | None:
    value = table.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise InvalidInputError(where, f"must be a finite number >= 0, got {value!r}")
    if not key.endswith("std_m") and value == 0:
        raise InvalidInputError(where, "must be > 0")
    return float(value)

"""Marker files: C3D (through the optional ``ezc3d``) and OpenSim TRC (plain text).

Both return :class:`MarkerData`: marker trajectories in metres, the frame rate and the
file's own labels (any ``Subject:`` prefix removed).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armpose.errors import InvalidInputError

_UNIT_SCALE = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}


@dataclass
class MarkerData:
    """Marker trajectories of one trial.

    Attributes:
        labels: marker names, as in the file (subject prefix removed).
        points_m: (N, M, 3) positions in the laboratory frame [m], NaN where missing.
        rate_hz: frame rate [Hz].
        source: file name, for messages.
    """

    labels: list[str]
    points_m: np.ndarray
    rate_hz: float
    source: str

    def marker(self, name: str) -> np.ndarray:
        """(N, 3) trajectory of ``name``; raises naming the missing marker."""
        try:
            return self.points_m[:, self.labels.index(name)]
        except ValueError:
            raise InvalidInputError("marker", f"{self.source}: no marker {name!r}; has {self.labels}") from None

    @property
    def time_s(self) -> np.ndarray:
        """(N,) timestamps from 0 at the frame rate [s]."""
        return np.arange(self.points_m.shape[0]) / self.rate_hz


def _scale(units: str, source: str) -> float:
    try:
        return _UNIT_SCALE[units.strip().lower()]
    except KeyError:
        raise InvalidInputError("units", f"{source}: unknown length unit {units!r}") from None


def read_c3d(path: str | Path) -> MarkerData:
    """Read a C3D file's points with ezc3d (``pip install 'armpose[realmotion]'``).

    Residual < 0 (the C3D convention for a missing sample) and exact zeros become NaN.
    """
    try:
        import ezc3d
    except ImportError as exc:  # optional: only building the arrays needs it
        raise InvalidInputError("ezc3d", "reading C3D needs ezc3d: pip install 'armpose[realmotion]'") from exc
    c3d = ezc3d.c3d(str(path))
    point = c3d["parameters"]["POINT"]
    labels = [str(label).split(":")[-1] for label in point["LABELS"]["value"]]
    scale = _scale(point["UNITS"]["value"][0], str(path))
    data = c3d["data"]["points"][:3].transpose(2, 1, 0) * scale          # (N, M, 3)
    missing = np.all(data == 0.0, axis=-1)
    residuals = c3d["data"].get("meta_points", {}).get("residuals")
    if residuals is not None:
        missing |= residuals[0].T < 0
    data[missing] = np.nan
    return MarkerData(labels, data, float(point["RATE"]["value"][0]), Path(path).name)


def read_trc(path: str | Path) -> MarkerData:
    """Read an OpenSim TRC file (tab separated: 3 header lines, marker names on line 4,
    X/Y/Z labels on line 5, then ``Frame# Time x1 y1 z1 …``). Empty cells become NaN."""
    lines = Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
    name = Path(path).name
    if len(lines) < 6:
        raise InvalidInputError("trc", f"{name}: too short for a TRC file ({len(lines)} lines)")
    keys = lines[1].split("\t")
    values = lines[2].split("\t")
    header = dict(zip((k.strip() for k in keys), (v.strip() for v in values)))
    try:
        rate = float(header["DataRate"])
        units = header["Units"]
    except (KeyError, ValueError) as exc:
        raise InvalidInputError("trc", f"{name}: header lacks DataRate/Units ({exc})") from None
    labels = [c.strip() for c in lines[3].split("\t")[2:] if c.strip()]
    rows = []
    for number, line in enumerate(lines[5:], start=6):
        cells = line.split("\t")
        if not line.strip():
            continue
        coords = cells[2:2 + 3 * len(labels)]
        coords += [""] * (3 * len(labels) - len(coords))
        try:
            rows.append([float(c) if c.strip() else np.nan for c in coords])
        except ValueError:
            raise InvalidInputError("trc", f"{name}: line {number} has a non-number") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(labels), 3) * _scale(units, name)
    return MarkerData(labels, data, rate, name)

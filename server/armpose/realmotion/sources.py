"""Where the real-motion trials come from and how their markers become joint centres.

Each :class:`Source` names a public repository, a commit, the files, their licence and
whether a BSD-3 project may redistribute arrays derived from them. ``build_arrays`` turns
one file's markers (:mod:`armpose.realmotion.readers`) into the arrays that
:mod:`armpose.realmotion.trial` stores. The redistributable trials are committed under
``benchmarks/data/real_motion/``; ``tools/build_real_motion.py`` rebuilds any of them
from a fetched copy of the repository (the only way to get the others).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from armpose.realmotion import markers as mk
from armpose.realmotion.readers import MarkerData

SIDES = ("right", "left")
JOINTS = ("shoulder", "elbow", "wrist", "hip")


@dataclass(frozen=True)
class Source:
    """A public motion-capture source.

    Attributes:
        name: short id (prefix of its trials' names).
        repo, commit: GitHub repository and full commit hash.
        files: trial name → path inside the repository.
        licence: SPDX-like licence of the data at that commit.
        redistributable: arrays may be committed here (Apache-2.0 / CC-BY / CC0).
        attribution: who made the data (for SOURCES.md).
        arms: sides with arm markers.
        build: markers → arrays (see :func:`_arrays`).
        world_up: the laboratory's vertical axis (the virtual cameras stand upright on it).
    """

    name: str
    repo: str
    commit: str
    files: dict[str, str]
    licence: str
    redistributable: bool
    attribution: str
    arms: tuple[str, ...]
    build: Callable[[MarkerData], dict[str, np.ndarray]]
    world_up: tuple[float, float, float] = (0.0, 0.0, 1.0)


def _arrays(R_world_body: np.ndarray, joints: dict[str, dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The stored layout: ``R_world_body`` and ``{side}_{joint}_m`` (NaN for an absent arm),
    each arm made rigid (:func:`armpose.realmotion.markers.rigid_segments`); the length
    statistics go to ``stats`` (popped by the builder into the trial's metadata)."""
    n = R_world_body.shape[0]
    out: dict = {"R_world_body": R_world_body, "stats": {}}
    for side, arm in joints.items():
        if "elbow" in arm:
            arm["shoulder"], arm["wrist"], out["stats"][side] = mk.rigid_segments(arm["shoulder"], arm["elbow"],
                                                                                arm["wrist"])
    for side in SIDES:
        for joint in JOINTS:
            out[f"{side}_{joint}_m"] = joints.get(side, {}).get(joint, np.full((n, 3), np.nan))
    return out


def _biacromial(right: np.ndarray, left: np.ndarray) -> float:
    """Median acromion–acromion distance over the trial [m] (a constant: the scapulae move)."""
    return float(np.nanmedian(np.linalg.norm(right - left, axis=-1)))


def _tennis(m: MarkerData) -> dict[str, np.ndarray]:
    """Plug-in Gait: ISB thorax from C7, CLAV (jugular notch), T10 (for T8), STRN (for PX)."""
    rsho, lsho = m.marker("RSHO"), m.marker("LSHO")
    R = mk.thorax_frame(m.marker("C7"), m.marker("CLAV"), m.marker("T10"), m.marker("STRN"), rsho - lsho)
    width = _biacromial(rsho, lsho)
    hips = mk.hips_from_asis(m.marker("RASI"), m.marker("LASI"), R)
    joints = {}
    for i, (side, s) in enumerate((("right", "R"), ("left", "L"))):
        shoulder = mk.shoulder_centre(m.marker(s + "SHO"), R, width)
        wrist = mk.midpoint(m.marker(s + "WRA"), m.marker(s + "WRB"))
        # ELB is on the lateral epicondyle (no medial marker): moved to the centre.
        joints[side] = {"shoulder": shoulder, "wrist": wrist, "hip": hips[i],
                        "elbow": mk.elbow_centre_from_lateral(shoulder, m.marker(s + "ELB"), wrist, side)}
    return _arrays(R, joints)


def _racing(m: MarkerData) -> dict[str, np.ndarray]:
    """Wheelchair racing: no thorax marker through the trial (the sternum is mostly
    occluded), so up = scapula-cluster midpoint → head centroid, right = left → right
    scapula cluster (an approximation: the scapulae move with the arms)."""
    head = mk.cluster_centroid([m.marker(f"Head{i}") for i in (1, 2, 3)])
    scap_r = mk.cluster_centroid([m.marker(f"ScapulaR{i}") for i in (1, 2, 3)])
    scap_l = mk.cluster_centroid([m.marker(f"ScapulaL{i}") for i in (1, 2, 3)])
    R = mk.torso_frame(scap_r - scap_l, head - mk.midpoint(scap_r, scap_l))
    shoulder = mk.shoulder_centre(m.marker("AcromionR"), R, mk.TYPICAL_BIACROMIAL_M)
    right = {"shoulder": shoulder,
             "elbow": mk.midpoint(m.marker("LateralEpicondyleR"), m.marker("MedialEpicondyleR")),
             "wrist": mk.midpoint(m.marker("RadialStyloidR"), m.marker("UlnarStyloidR"))}
    hip_r, hip_l = mk.placeholder_hips(shoulder + mk.TYPICAL_BIACROMIAL_M / 2 * -R[:, :, 0], R)
    right["hip"] = hip_r
    return _arrays(R, {"right": right, "left": {"hip": hip_l}})


def _box_lift(m: MarkerData) -> dict[str, np.ndarray]:
    """pyomeca box lift: ISB thorax from T1 (for C7), STER, T10 (for T8), XIPH."""
    acro = m.marker("ACRO_tip")
    ster = m.marker("STER")
    R = mk.thorax_frame(m.marker("T1"), ster, m.marker("T10"), m.marker("XIPH"), acro - ster)
    hips = mk.hips_from_asis(m.marker("ASISr"), m.marker("ASISl"), R)
    right = {"shoulder": mk.shoulder_centre(acro, R, mk.TYPICAL_BIACROMIAL_M),
             "elbow": mk.midpoint(m.marker("EPICl"), m.marker("EPICm")),
             "wrist": mk.midpoint(m.marker("STYLr"), m.marker("STYLu")), "hip": hips[0]}
    return _arrays(R, {"right": right, "left": {"hip": hips[1]}})


def _hamner(m: MarkerData) -> dict[str, np.ndarray]:
    """Hamner running: no spine marker, so up = pelvis centre (ASIS midpoint and sacrum)
    → acromion midpoint and right = left → right acromion; ``*.Elbow`` is lateral."""
    racr, lacr = m.marker("R.Acromium"), m.marker("L.Acromium")
    rasi, lasi = m.marker("R.ASIS"), m.marker("L.ASIS")
    pelvis = mk.midpoint(mk.midpoint(rasi, lasi), m.marker("V.Sacral"))  # not the ASIS: ~10 cm anterior
    R = mk.torso_frame(racr - lacr, mk.midpoint(racr, lacr) - pelvis)
    width = _biacromial(racr, lacr)
    hips = mk.hips_from_asis(rasi, lasi, R)
    joints = {}
    for i, (side, s) in enumerate((("right", "R"), ("left", "L"))):
        shoulder = mk.shoulder_centre(m.marker(f"{s}.Acromium"), R, width)
        wrist = mk.midpoint(m.marker(f"{s}.Wrist.Med"), m.marker(f"{s}.Wrist.Lat"))
        joints[side] = {"shoulder": shoulder, "wrist": wrist, "hip": hips[i],  # Elbow: lateral epicondyle
                        "elbow": mk.elbow_centre_from_lateral(shoulder, m.marker(f"{s}.Elbow"), wrist, side)}
    return _arrays(R, joints)


def _rajagopal(m: MarkerData) -> dict[str, np.ndarray]:
    """Rajagopal running: up = pelvis centre (ASIS, PSIS) → mid(C7, CLAV), right = left →
    right acromion; epicondyles and distal forearm (radius, ulna) markers."""
    racr, lacr = m.marker("RACR"), m.marker("LACR")
    pelvis = 0.25 * (m.marker("RASI") + m.marker("LASI") + m.marker("RPSI") + m.marker("LPSI"))
    R = mk.torso_frame(racr - lacr, mk.midpoint(m.marker("C7"), m.marker("CLAV")) - pelvis)
    width = _biacromial(racr, lacr)
    hips = mk.hips_from_asis(m.marker("RASI"), m.marker("LASI"), R)
    joints = {}
    for i, (side, s) in enumerate((("right", "R"), ("left", "L"))):
        joints[side] = {"shoulder": mk.shoulder_centre(m.marker(f"{s}ACR"), R, width),
                        "elbow": mk.midpoint(m.marker(f"{s}LEL"), m.marker(f"{s}MEL")),
                        "wrist": mk.midpoint(m.marker(f"{s}FAradius"), m.marker(f"{s}FAulna")),
                        "hip": hips[i]}
    return _arrays(R, joints)


def _tfp(m: MarkerData) -> dict[str, np.ndarray]:
    """TechForParalysis (ISB upper-limb set, right arm): ISB thorax from C7, IJ, T8, PX;
    the authors' own glenohumeral estimate GH as the shoulder."""
    ij = m.marker("IJ")
    R = mk.thorax_frame(m.marker("C7"), ij, m.marker("T8"), m.marker("PX"), m.marker("AC") - ij)
    shoulder = m.marker("GH")
    right = {"shoulder": shoulder, "elbow": mk.midpoint(m.marker("LE"), m.marker("ME")),
             "wrist": mk.midpoint(m.marker("RS"), m.marker("US"))}
    hip_r, hip_l = mk.placeholder_hips(shoulder - mk.TYPICAL_BIACROMIAL_M / 2 * R[:, :, 0], R)
    right["hip"] = hip_r
    return _arrays(R, {"right": right, "left": {"hip": hip_l}})


_TFP_DIR = "Code/Model/Data/Volunteer01/New Session "
_TFP_TASKS = {103: "elbow_flexion", 104: "abduction", 105: "abduction_external_rotation",
              106: "abduction_internal_rotation", 107: "rotation", 108: "elbow_flexion_x3",
              109: "retraction_protraction"}

SOURCES: dict[str, Source] = {s.name: s for s in (
    Source("kst", "kineticstoolkit/kineticstoolkit", "169a99d7998cbb7c06548487da030ca64b99f90f",
           {"kst_tennis_serve": "data/kinematics_tennis_serve.c3d"}, "Apache-2.0", True,
           "Kinetics Toolkit, Félix Chénier et al. (tennis serve, Plug-in Gait markers)", ("right", "left"),
           _tennis),
    Source("kst_racing", "kineticstoolkit/kineticstoolkit", "169a99d7998cbb7c06548487da030ca64b99f90f",
           {"kst_wheelchair_racing": "data/kinematics_racing_full.c3d"}, "Apache-2.0", True,
           "Kinetics Toolkit, Félix Chénier et al. (wheelchair racing, probed landmarks)", ("right",), _racing, (0.0, 1.0, 0.0)),
    Source("pyomeca", "pyomeca/pyomeca", "3594512b142e4fa029902cc0ea3e74e4f1ef783e",
           {"pyomeca_box_lift": "tests/data/markers_analogs.c3d"}, "Apache-2.0", True,
           "pyomeca, Romain Martinez, Benjamin Michaud et al. (box lift, S2M laboratory)", ("right",), _box_lift),
    Source("hamner", "opensim-org/opensim-models", "20a888b9655e73fb84963d6e03eee3752cf6074b",
           {"hamner_running": "Pipelines/Hamner/subject02_running.trc"},
           "none stated at that commit (no LICENSE file)", False,
           "Hamner, Seth, Delp (2010), OpenSim models repository", ("right", "left"), _hamner, (0.0, 1.0, 0.0)),
    Source("rajagopal", "opensim-org/opensim-models", "20a888b9655e73fb84963d6e03eee3752cf6074b",
           {"rajagopal_running": "Pipelines/Rajagopal/ExpData/motion_capture_run.trc"},
           "none stated at that commit (no LICENSE file)", False,
           "Rajagopal et al. (2016), OpenSim models repository", ("right", "left"), _rajagopal,
           (0.0, 1.0, 0.0)),
    Source("tfp", "AbdnBiomechEng/TechForParalysis", "760cb105219f20d64455e7a8da1987d4b9830c01",
           {f"tfp_{n}_{task}": f"{_TFP_DIR}{n}.c3d" for n, task in _TFP_TASKS.items()}, "GPL-3.0", False,
           "University of Aberdeen, TechForParalysis (ORLAU, RJAH Oswestry, 2019)", ("right",), _tfp),
)}


def trial_source(trial: str) -> Source:
    """The :class:`Source` holding ``trial``; raises naming the known trials."""
    for source in SOURCES.values():
        if trial in source.files:
            return source
    from armpose.errors import InvalidInputError
    known = sorted(t for s in SOURCES.values() for t in s.files)
    raise InvalidInputError("trial", f"unknown trial {trial!r}; known: {known}")

"""The 17 anatomical sanity cases of SPEC §6: each lands inside or outside the limits.

Directions in the right arm's torso frame: x lateral, y up, z posterior.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from armpose.solver.posture import joint_angles

LAT, UP, POST = np.eye(3)
MED, DOWN, ANT = -LAT, -UP, -POST
L1, L2 = 0.30, 0.27


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def turn(a: np.ndarray, b: np.ndarray, deg: float) -> np.ndarray:
    """Unit vector a turned by ``deg`` towards b (in the plane of a and b)."""
    a = unit(a)
    b = unit(b - (b @ a) * a)
    return math.cos(math.radians(deg)) * a + math.sin(math.radians(deg)) * b


def hand_at(wrist, elbow_towards) -> tuple[np.ndarray, np.ndarray]:
    """Upper-arm and forearm directions that put the wrist at ``wrist`` (m, torso frame),
    the elbow as far towards ``elbow_towards`` as the two segment lengths allow."""
    w = np.asarray(wrist, dtype=float)
    d = np.linalg.norm(w)
    along = (L1**2 - L2**2 + d**2) / (2 * d)
    radius = math.sqrt(L1**2 - along**2)
    pref = unit(elbow_towards)
    pref = unit(pref - (pref @ w / d) * w / d)
    elbow = along * w / d + radius * pref
    return unit(elbow), unit(w - elbow)


overhead = turn(DOWN, ANT, 170)
INSIDE = {
    "arm hanging, elbow slightly bent": (DOWN, turn(DOWN, ANT, 15)),
    "arm abducted 90°": (LAT, turn(LAT, ANT, 10)),
    "arm flexed forward 90°": (ANT, turn(ANT, UP, 10)),
    "arm raised overhead (170° flexion)": (overhead, turn(overhead, ANT, 10)),
    "hand on the chest": hand_at([-0.12, -0.17, -0.14], unit(DOWN + 0.3 * ANT)),
    "hand on the opposite shoulder": hand_at([-0.34, -0.02, -0.10], unit(DOWN + 0.5 * ANT)),
    "hand at the mouth": hand_at([-0.17, 0.10, -0.14], unit(DOWN + 0.3 * ANT)),
    "hands on the hips": hand_at([0.02, -0.40, 0.03], unit(LAT + 0.4 * POST)),
    "elbow flexed 140°, forearm in front": (DOWN, turn(DOWN, ANT, 140)),
    "elbow 90°, forearm forwards (neutral rotation)": (DOWN, ANT),
    "elbow 90°, forearm across the belly (internal rotation 70°)": (DOWN, turn(ANT, MED, 70)),
    "elbow 90°, forearm out to the side (external rotation 60°)": (DOWN, turn(ANT, LAT, 60)),
}
OUTSIDE = {
    "upper arm straight backwards (90° extension)": (POST, turn(POST, DOWN, 10)),
    "elbow hyperextended by 30°": (DOWN, turn(DOWN, POST, 30)),
    "upper arm pointing medially through the torso": (MED, turn(MED, ANT, 10)),
    "elbow flexed 170°": (DOWN, turn(DOWN, ANT, 170)),
    "forearm backwards out of a hanging arm (rotation 180°)": (DOWN, POST),
}


def _angles(u, f, side="right"):
    elbow = L1 * u
    wrist = elbow + L2 * f
    mirror = np.array([1.0, 1.0, -1.0]) if side == "left" else np.ones(3)
    return joint_angles_for(elbow * mirror, wrist * mirror, side)


def joint_angles_for(elbow, wrist, side):
    from armpose.model.spec import load_model

    return joint_angles(load_model(), elbow, wrist, side=side)


def test_the_cases_are_what_they_say():
    u, f = INSIDE["elbow flexed 140°, forearm in front"]
    assert math.degrees(math.acos(u @ f)) == pytest.approx(140)
    u, f = INSIDE["hand at the mouth"]
    assert np.linalg.norm(L1 * u + L2 * f - [-0.17, 0.10, -0.14]) < 1e-12
    assert len(INSIDE) + len(OUTSIDE) == 17


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("name", list(INSIDE))
def test_inside_the_limits(name, side):
    result = _angles(*INSIDE[name], side=side)
    assert bool(result.within_limits), f"{name}: q = {np.degrees(result.q).round(1)}°, " \
                                       f"outside by {np.degrees(result.limit_distance_rad).round(1)}°"


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("name", list(OUTSIDE))
def test_outside_the_limits(name, side):
    result = _angles(*OUTSIDE[name], side=side)
    assert not bool(result.within_limits), f"{name}: q = {np.degrees(result.q).round(1)}° is inside"


def test_neutral_rotation_is_the_middle_of_the_humeral_range():
    q = _angles(DOWN, ANT).q
    assert math.degrees(q[2]) == pytest.approx(90.0, abs=1e-9)
    assert math.degrees(q[3]) == pytest.approx(90.0, abs=1e-9)
    internal = _angles(DOWN, turn(ANT, MED, 70)).q
    assert math.degrees(internal[2]) == pytest.approx(20.0, abs=1e-9), "internal rotation lowers q3"

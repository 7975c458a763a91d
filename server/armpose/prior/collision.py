"""The trunk and the head as obstacles: a hand or an elbow cannot be inside the body.

A monocular view leaves each joint's depth ambiguous (two elbow and four wrist candidates);
one of a mirrored pair often puts the elbow or the wrist through the chest or the head —
seen from the side, the depth mirror of an arm in front of the body is medial, inside the
trunk. Such a candidate costs ``cost_nats`` more in the prior part of
:func:`armpose.prior.rerank` (it is not flagged implausible: a keypoint's noise or a hand
on the chest can put the closest candidate a little inside, hence the margin).

Shapes, in the model's torso frame (SPEC §2; left arms mirrored): origin at the shoulder's
joint centre, x lateral (away from the midline), y up, z backwards [m]:

- trunk: an elliptic cylinder about the vertical axis through (x, z) = (−midline, depth
  offset), half-axes ``half_width_m`` (x) and ``half_depth_m`` (z), from ``top_m`` (armpit
  level) down to ``bottom_m`` (the pelvis);
- head: a ball of ``head_radius_m`` at (−midline, head_height_m, 0).

Defaults: an adult's joint-centre shoulder width of 0.36 m (midline 0.18 m medial of each
shoulder), chest breadth 0.30 m and depth 0.22 m, head breadth 0.20 m incl. hair and
skin compliance; from the anthropometric tables that armpose.scene.depth uses (Winter 2009),
rounded. They are not fitted to the benchmark.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BodyObstacles:
    """Trunk and head volumes and the cost of a candidate inside them (see the module doc).

    Attributes:
        midline_m: distance from the shoulder's joint centre to the body's midline [m].
        half_width_m, half_depth_m: the trunk's half-axes, lateral and front–back [m].
        depth_offset_m: the trunk's axis behind the shoulder's joint centre [m].
        top_m, bottom_m: the trunk's vertical extent relative to the shoulder [m].
        head_radius_m, head_height_m: the head ball and its centre above the shoulder [m].
        margin_m: depth inside that is still tolerated (keypoint noise, a hand on the chest) [m].
        cost_nats: the cost of a candidate whose elbow or wrist is deeper than the margin.
    """

    midline_m: float = 0.18
    half_width_m: float = 0.15
    half_depth_m: float = 0.11
    depth_offset_m: float = 0.02
    top_m: float = -0.06
    bottom_m: float = -0.55
    head_radius_m: float = 0.10
    head_height_m: float = 0.25
    margin_m: float = 0.02
    cost_nats: float = 5.0


def penetration_m(points: np.ndarray, body: BodyObstacles = BodyObstacles()) -> np.ndarray:
    """How deep each point (..., 3) of the model's torso frame is inside the trunk or the
    head [m]: positive inside (approximately the distance to the surface), negative outside;
    NaN points give NaN."""
    p = np.asarray(points, float)
    x, y, z = p[..., 0] + body.midline_m, p[..., 1], p[..., 2] - body.depth_offset_m
    radial = np.sqrt((x / body.half_width_m) ** 2 + (z / body.half_depth_m) ** 2)
    in_height = (y < body.top_m) & (y > body.bottom_m)
    trunk = np.where(in_height, (1.0 - radial) * min(body.half_width_m, body.half_depth_m), -1.0)
    trunk = np.where(np.isnan(radial), np.nan, trunk)
    head = body.head_radius_m - np.sqrt(x**2 + (y - body.head_height_m) ** 2 + (p[..., 2]) ** 2)
    return np.maximum(trunk, head)


def collision_cost(elbow_in_model_torso: np.ndarray, wrist_in_model_torso: np.ndarray,
                   body: BodyObstacles = BodyObstacles()) -> np.ndarray:
    """``cost_nats`` where the elbow or the wrist (..., 3) [m, model torso frame] is deeper
    than ``margin_m`` inside the trunk or the head, else 0 (...)."""
    depth = np.maximum(penetration_m(elbow_in_model_torso, body), penetration_m(wrist_in_model_torso, body))
    return np.where(depth > body.margin_m, body.cost_nats, 0.0)

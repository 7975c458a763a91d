"""The batch solver's compiled kernel: every frame's solve after the rays (SPEC §4–§7).

Why it exists: speed. The numpy pipeline it replaced (the same steps on (N, 2, 2)
arrays, per chunk) was bounded by numpy's per-call overhead and its temporaries: ≈ 0.5 M frames/s on 1 thread, ≈ 0.6–0.75 M on 2, ≈ 0.47 ms for one frame
(2-core VM). This kernel does the same work in scalar loops per frame, without
temporaries, and releases the GIL so that :func:`armpose.batch.solve_batch` runs its
chunks in parallel: ≈ 1.0 M frames/s on 1 thread, ≈ 1.7 M on 2 (≈ 2.1 M with
``armpose.runtime.tune_allocator``), ≈ 40 µs for one frame, of which the kernel call is
≈ 3 µs and the rest validation, allocation and rays (``benchmarks/solver.py``). First
call: ≈ 3 s to compile, ≈ 0.15 s to load from numba's cache (``__pycache__`` next to this
file, else ``NUMBA_CACHE_DIR`` or the user cache; without any, it compiles per process).

What each part mirrors (the numpy functions stay: :mod:`armpose.reference`,
:mod:`armpose.posture` and :mod:`armpose.motion` use them, and the tests that compare
the batch path with the reference path thus compare two implementations):

- :func:`_intersect` — :func:`armpose.ray_sphere.intersect` (both roots, double root,
  miss, incidence);
- :func:`_wrap`, :func:`_angle_difference`, :func:`_limit_distance` —
  :func:`armpose.inverse.wrap`, :func:`~armpose.inverse.angle_difference`,
  :func:`~armpose.inverse.limit_distance` (same floor-based formulas and operand order);
- the joint values in :func:`solve_frames` — :func:`armpose.inverse.joint_values`
  (singular θ1 at the middle of its range, θ3 = ``default_q3`` below θ4 = 1e-9);
- margins, branch choice, geometry — :func:`armpose.ranking.angular_margins`,
  :func:`~armpose.ranking.choose_branches` (with ``_argmin4``'s tie-breaking: lowest
  branch), :func:`~armpose.ranking.geometry_cost`;
- flags, totals, ``order`` (a stable sort of the totals, invalid slots as +inf, NaN
  last as numpy sorts it), ``count``, ``status`` — the former ``armpose.batch._solve_chunk``.

Every operation keeps the numpy code's operand order, so results agree with it to the
last bit except where numpy's SIMD ``arctan2`` differs from libm's by an ulp (largest
difference seen: 2e-14 in a total cost; with libm's atan2 in the numpy code, every array
matched bit for bit, signs of zero included).

Module constants are literals here (numba freezes globals into the cached machine code
and only notices changes of this file), checked at import against the modules they copy.
"""

from __future__ import annotations

import math

import numpy as np

from armpose import inverse, ranking
from armpose.flags import CandidateFlag, FrameStatus
from armpose.jit import jit

TWO_PI = 2.0 * math.pi
INV_TWO_PI = 1.0 / TWO_PI
PI = math.pi
INCIDENCE_WEIGHT = 0.05     # ranking.INCIDENCE_WEIGHT
MARGIN_FLOOR = 0.05         # ranking._MARGIN_FLOOR
OUTSIDE_PENALTY = 1e6       # ranking.choose_branches: key of a branch beyond its soft margins
LOW_INCIDENCE = 0.1         # incidence below which LOW_INCIDENCE is set
SINGULAR_SIN_POLAR = 1e-12  # |u_xy| below which θ1 is chosen (inverse.joint_values)
UNDEFINED_FLEXION = 1e-9    # θ4 below which θ3 is chosen (inverse.joint_values) [rad]
# BRANCH_PICK[b]: the joints that branch b takes flipped, as bits j (see armpose.inverse).
PICK_BITS = (0b0000, 0b1100, 0b0111, 0b1011)
# CandidateFlag bits.
ELBOW_DOUBLE_ROOT, WRIST_DOUBLE_ROOT, ELBOW_RAY_MISSED, WRIST_RAY_MISSED = 1, 2, 4, 8
STRAIGHT_ARM, SHOULDER_SINGULAR, OUTSIDE_LIMITS, GROSS_MISS, LOW_INCIDENCE_BIT = 16, 32, 64, 128, 256
WRIST_MISS_KEPT = 512
OK, NO_CANDIDATE = 0, 3  # FrameStatus


def _check_constants() -> None:
    """Raise if a copied constant no longer matches its source module."""
    pairs = [(TWO_PI, inverse.TWO_PI), (INV_TWO_PI, inverse.INV_TWO_PI),
             (INCIDENCE_WEIGHT, ranking.INCIDENCE_WEIGHT), (MARGIN_FLOOR, ranking._MARGIN_FLOOR),
             (PICK_BITS, tuple(sum(int(p) << j for j, p in enumerate(row)) for row in inverse.BRANCH_PICK)),
             ((OK, NO_CANDIDATE), (int(FrameStatus.OK), int(FrameStatus.NO_CANDIDATE)))]
    flags = (ELBOW_DOUBLE_ROOT, WRIST_DOUBLE_ROOT, ELBOW_RAY_MISSED, WRIST_RAY_MISSED, STRAIGHT_ARM,
             SHOULDER_SINGULAR, OUTSIDE_LIMITS, GROSS_MISS, LOW_INCIDENCE_BIT, WRIST_MISS_KEPT)
    names = ("ELBOW_DOUBLE_ROOT", "WRIST_DOUBLE_ROOT", "ELBOW_RAY_MISSED", "WRIST_RAY_MISSED", "STRAIGHT_ARM",
             "SHOULDER_SINGULAR", "OUTSIDE_LIMITS", "GROSS_MISS", "LOW_INCIDENCE", "WRIST_MISS_KEPT")
    pairs.append((flags, tuple(int(CandidateFlag[name]) for name in names)))
    for mine, theirs in pairs:
        if mine != theirs:
            raise RuntimeError(f"armpose.kernel constant {mine!r} != {theirs!r}: update kernel.py")


_check_constants()


_jit = jit()


@_jit
def _intersect(dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, radius: float,
               double_tol_m: float) -> tuple:
    """Ray ``λ d`` (camera frame) against the sphere (centre [m], radius [m]), as
    :func:`armpose.ray_sphere.intersect`: (near, far, near_valid, far_valid, double,
    missed, miss_m [m], incidence)."""
    a = dx * dx + dy * dy + dz * dz
    lam_mid = (dx * cx + dy * cy + dz * cz) / a
    ox, oy, oz = cx - lam_mid * dx, cy - lam_mid * dy, cz - lam_mid * dz
    p2 = ox * ox + oy * oy + oz * oz
    half_chord2 = radius * radius - p2
    outside = math.sqrt(p2) - radius
    missed = half_chord2 < 0.0 and outside > double_tol_m
    single = half_chord2 < double_tol_m * double_tol_m
    half_chord = math.sqrt(_maximum(half_chord2, 0.0)) * (0.0 if single else 1.0)
    step = half_chord / math.sqrt(a)
    near, far = lam_mid - step, lam_mid + step
    return (near, far, near > 0.0, far > 0.0 and not single, single and not missed, missed,
            outside * (1.0 if missed else 0.0), half_chord / radius)


@_jit
def _wrap(x: float, lower: float) -> float:
    """``x`` modulo 2π in ``[lower, lower + 2π)`` [rad], as :func:`armpose.inverse.wrap`."""
    return x - np.floor((x - lower) * INV_TWO_PI) * TWO_PI


@_jit
def _angle_difference(a: float, b: float) -> float:
    """``a − b`` wrapped into ``[−π, π)`` [rad], as :func:`armpose.inverse.angle_difference`."""
    d = a - b
    return d - np.floor((d + PI) * INV_TWO_PI) * TWO_PI


@_jit
def _limit_distance(value: float, lower: float, upper: float) -> float:
    """How far a wrapped angle is outside ``[lower, upper]`` [rad], as
    :func:`armpose.inverse.limit_distance` (np.minimum / np.maximum keep the first on ties)."""
    return _maximum(_minimum(value - upper, (lower + TWO_PI) - value), 0.0)


@_jit
def _joint_pair(theta: float, flipped: float, offset: float, lower: float, upper: float, comfort: float,
                inv_range: float) -> tuple:
    """One joint's two values q = θ − offset wrapped from ``lower`` (inverse._pair) [rad],
    their limit distances [rad] and squared comfort terms (ranking.choose_branches)."""
    v0 = _wrap(theta - offset, lower)
    v1 = _wrap(flipped - offset, lower)
    c0 = _angle_difference(v0, comfort) * inv_range
    c1 = _angle_difference(v1, comfort) * inv_range
    return v0, v1, _limit_distance(v0, lower, upper), _limit_distance(v1, lower, upper), c0 * c0, c1 * c1


@_jit
def _minimum(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN propagates, the first on ties)."""
    return a if a <= b or a != a else b


@_jit
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN propagates, the first on ties)."""
    return a if a >= b or a != a else b


@_jit
def _before(a: float, b: float) -> bool:
    """numpy's sort order of floats: ``a`` sorts before ``b`` (NaN last)."""
    return a < b or (b != b and a == a)


@_jit
def solve_frames(start: int, ray_e: np.ndarray, ray_w: np.ndarray, shoulder: np.ndarray,
                 upper_arm: np.ndarray, forearm: np.ndarray, torso_from_cam: np.ndarray,
                 base_from_cam: np.ndarray, default_q3: np.ndarray, pre_status: np.ndarray,
                 offset: np.ndarray, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                 metres_per_px_per_depth: float, pixel_sigma_px: float, limit_margin_sigmas: float,
                 miss_tolerance_sigmas: float, keep_wrist_misses: bool, double_root_tol_m: float,
                 straight_arm_tol_rad: float, weight_limit: float, weight_comfort: float, weight_geometry: float,
                 status: np.ndarray, valid: np.ndarray, elbow_in_camera_m: np.ndarray,
                 wrist_in_camera_m: np.ndarray, elbow_in_torso_m: np.ndarray, wrist_in_torso_m: np.ndarray,
                 joint_angles_rad: np.ndarray, ik_branch: np.ndarray, limit_distance_rad: np.ndarray,
                 flags: np.ndarray, elbow_miss_m: np.ndarray, wrist_miss_m: np.ndarray,
                 elbow_incidence: np.ndarray, wrist_incidence: np.ndarray, cost: np.ndarray,
                 total_cost: np.ndarray, plausible: np.ndarray, order: np.ndarray, count: np.ndarray) -> None:
    """Solve n frames into rows ``start:start+n`` of the :class:`~armpose.solution.BatchSolution`
    arrays (the last 19 arguments, in its field order; every entry of those rows is written).

    Args:
        start: first output row.
        ray_e, ray_w: (n, 3) rays through the elbow and wrist pixels, camera frame (z = 1).
        shoulder: (n, 3) shoulder centres, camera frame [m]; upper_arm, forearm: (n,) l1, l2 [m].
            Skipped frames carry harmless placeholders (see ``pre_status``).
        torso_from_cam, base_from_cam: (n, 3, 3), or (1, 3, 3) shared by every frame:
            camera axes to the arm's torso axes and to DH base axes.
        default_q3: (n,) humeral rotation where θ3 is undefined [rad], or (0,): the middle
            of its range.
        pre_status: (n,) int8, 0 = solve, else the frame's status (INVALID_INPUT,
            LOW_CONFIDENCE): no valid slot.
        offset, lower, upper, comfort_q: (4,) the model's θ offsets, joint limits and
            comfort posture [rad].
        metres_per_px_per_depth: 2 / (fx + fy): one pixel at depth 1 m [m/px/m].
        pixel_sigma_px ... weight_geometry: the :class:`~armpose.inputs.SolveOptions` scalars.
    """
    n = ray_e.shape[0]
    shared = torso_from_cam.shape[0] == 1
    has_q3 = default_q3.shape[0] > 0
    mid1 = 0.5 * (lower[0] + upper[0]) + offset[0]
    cos_mid1, sin_mid1 = math.cos(mid1), math.sin(mid1)
    mid3 = 0.5 * (lower[2] + upper[2])
    inv_range0 = 1.0 / (upper[0] - lower[0])
    inv_range1 = 1.0 / (upper[1] - lower[1])
    inv_range2 = 1.0 / (upper[2] - lower[2])
    inv_range3 = 1.0 / (upper[3] - lower[3])
    for i in range(n):
        row = start + i
        solve = pre_status[i] == 0
        r = 0 if shared else i
        t00, t01, t02 = torso_from_cam[r, 0, 0], torso_from_cam[r, 0, 1], torso_from_cam[r, 0, 2]
        t10, t11, t12 = torso_from_cam[r, 1, 0], torso_from_cam[r, 1, 1], torso_from_cam[r, 1, 2]
        t20, t21, t22 = torso_from_cam[r, 2, 0], torso_from_cam[r, 2, 1], torso_from_cam[r, 2, 2]
        b00, b01, b02 = base_from_cam[r, 0, 0], base_from_cam[r, 0, 1], base_from_cam[r, 0, 2]
        b10, b11, b12 = base_from_cam[r, 1, 0], base_from_cam[r, 1, 1], base_from_cam[r, 1, 2]
        b20, b21, b22 = base_from_cam[r, 2, 0], base_from_cam[r, 2, 1], base_from_cam[r, 2, 2]
        sx, sy, sz = shoulder[i, 0], shoulder[i, 1], shoulder[i, 2]
        l1, l2 = upper_arm[i], forearm[i]
        dex, dey, dez = ray_e[i, 0], ray_e[i, 1], ray_e[i, 2]
        dwx, dwy, dwz = ray_w[i, 0], ray_w[i, 1], ray_w[i, 2]
        # Noise scales at the shoulder's depth.
        metres_per_px = sz * metres_per_px_per_depth
        sigma_m = pixel_sigma_px * metres_per_px
        miss_tol = _maximum(miss_tolerance_sigmas * sigma_m, double_root_tol_m)
        m1 = limit_margin_sigmas * (sigma_m / l1)
        m2 = limit_margin_sigmas * (sigma_m / l2)
        both = m1 + m2
        q3_undefined = default_q3[i] if has_q3 else mid3

        e_near, e_far, e_near_ok, e_far_ok, e_double, e_missed, e_miss, e_inc = _intersect(
            dex, dey, dez, sx, sy, sz, l1, double_root_tol_m)
        n_valid = 0
        for e in range(2):
            lam_e = e_near if e == 0 else e_far
            e_ok = e_near_ok if e == 0 else e_far_ok
            ex, ey, ez = lam_e * dex, lam_e * dey, lam_e * dez
            w_near, w_far, w_near_ok, w_far_ok, w_double, w_missed, w_miss, w_inc = _intersect(
                dwx, dwy, dwz, ex, ey, ez, l2, double_root_tol_m)
            # Upper arm: torso axes, and the shoulder joints from its direction in base axes.
            ux0, uy0, uz0 = ex - sx, ey - sy, ez - sz
            etx = t00 * ux0 + t01 * uy0 + t02 * uz0
            ety = t10 * ux0 + t11 * uy0 + t12 * uz0
            etz = t20 * ux0 + t21 * uy0 + t22 * uz0
            ux = b00 * ux0 + b01 * uy0 + b02 * uz0
            uy = b10 * ux0 + b11 * uy0 + b12 * uz0
            uz = b20 * ux0 + b21 * uy0 + b22 * uz0
            norm = math.sqrt(ux * ux + uy * uy + uz * uz)
            inv_norm = 1.0 / _maximum(norm, 1e-300)
            ux, uy, uz = ux * inv_norm, uy * inv_norm, uz * inv_norm
            s2 = math.sqrt(ux * ux + uy * uy)
            theta2 = math.atan2(s2, uz)
            singular = s2 < SINGULAR_SIN_POLAR
            if singular:
                theta1, c1, s1 = mid1, cos_mid1, sin_mid1
            else:
                theta1 = math.atan2(-uy, -ux)
                inv_s2 = 1.0 / _maximum(s2, 1e-300)
                c1, s1 = -ux * inv_s2, -uy * inv_s2
            v00, v01, d00, d01, c00, c01 = _joint_pair(theta1, theta1 + PI, offset[0], lower[0], upper[0],
                                                       comfort_q[0], inv_range0)
            v10, v11, d10, d11, c10, c11 = _joint_pair(theta2, -theta2, offset[1], lower[1], upper[1],
                                                       comfort_q[1], inv_range1)
            margin0 = m1 / _maximum(s2, MARGIN_FLOOR)
            margin1 = m1

            for w in range(2):
                k = 2 * e + w
                lam_w = w_near if w == 0 else w_far
                w_ok = w_near_ok if w == 0 else w_far_ok
                beyond = w_missed and w_miss > miss_tol  # SPEC §4.3: the paper drops the slot
                ok = solve and e_ok and w_ok and (keep_wrist_misses or not beyond)
                keep = 1.0 if ok else 0.0
                wx, wy, wz = lam_w * dwx, lam_w * dwy, lam_w * dwz
                fx0, fy0, fz0 = wx - ex, wy - ey, wz - ez
                wtx = etx + (t00 * fx0 + t01 * fy0 + t02 * fz0)
                wty = ety + (t10 * fx0 + t11 * fy0 + t12 * fz0)
                wtz = etz + (t20 * fx0 + t21 * fy0 + t22 * fz0)
                fx = b00 * fx0 + b01 * fy0 + b02 * fz0
                fy = b10 * fx0 + b11 * fy0 + b12 * fz0
                fz = b20 * fx0 + b21 * fy0 + b22 * fz0
                norm = math.sqrt(fx * fx + fy * fy + fz * fz)
                inv_norm = 1.0 / _maximum(norm, 1e-300)
                fx, fy, fz = fx * inv_norm, fy * inv_norm, fz * inv_norm
                # Forearm in frame 3 at θ3 = 0: f3 = (Rz(θ1) Ry(−θ2))ᵀ f.
                a = c1 * fx + s1 * fy
                f3x = a * uz + s2 * fz
                f3y = c1 * fy - s1 * fx
                f3z = uz * fz - a * s2
                sin4 = math.sqrt(f3x * f3x + f3y * f3y)
                theta4 = math.atan2(sin4, f3z)
                if theta4 < UNDEFINED_FLEXION:
                    theta3 = q3_undefined + offset[2]
                else:
                    theta3 = math.atan2(-f3y, -f3x)
                v20, v21, d20, d21, c20, c21 = _joint_pair(theta3, theta3 + PI, offset[2], lower[2], upper[2],
                                                           comfort_q[2], inv_range2)
                v30, v31, d30, d31, c30, c31 = _joint_pair(theta4, -theta4, offset[3], lower[3], upper[3],
                                                           comfort_q[3], inv_range3)
                margin2 = both / _maximum(sin4, MARGIN_FLOOR)
                margin3 = both

                # Branch choice (ranking.choose_branches); branch b takes joint j flipped
                # where bit j of PICK_BITS[b] is set: 0b0000, 0b1100, 0b0111, 0b1011.
                in00, in01 = d00 <= margin0, d01 <= margin0
                in10, in11 = d10 <= margin1, d11 <= margin1
                in20, in21 = d20 <= margin2, d21 <= margin2
                in30, in31 = d30 <= margin3, d31 <= margin3
                limit0 = d00 + d10 + d20 + d30
                limit1 = d00 + d10 + d21 + d31
                limit2 = d01 + d11 + d21 + d30
                limit3 = d01 + d11 + d20 + d31
                comfort0 = math.sqrt(0.25 * (c00 + c10 + c20 + c30))
                comfort1 = math.sqrt(0.25 * (c00 + c10 + c21 + c31))
                comfort2 = math.sqrt(0.25 * (c01 + c11 + c21 + c30))
                comfort3 = math.sqrt(0.25 * (c01 + c11 + c20 + c31))
                within0 = in00 & in10 & in20 & in30
                within1 = in00 & in10 & in21 & in31
                within2 = in01 & in11 & in21 & in30
                within3 = in01 & in11 & in20 & in31
                key0 = weight_limit * limit0 + weight_comfort * comfort0 + OUTSIDE_PENALTY * (not within0)
                key1 = weight_limit * limit1 + weight_comfort * comfort1 + OUTSIDE_PENALTY * (not within1)
                key2 = weight_limit * limit2 + weight_comfort * comfort2 + OUTSIDE_PENALTY * (not within2)
                key3 = weight_limit * limit3 + weight_comfort * comfort3 + OUTSIDE_PENALTY * (not within3)
                # ranking._argmin4's tournament (ties to the lowest branch).
                first = 1 if key1 < key0 else 0
                second = 3 if key3 < key2 else 2
                best = second if _minimum(key2, key3) < _minimum(key0, key1) else first
                if best == 0:
                    limit, comfort, within = limit0, comfort0, within0
                elif best == 1:
                    limit, comfort, within = limit1, comfort1, within1
                elif best == 2:
                    limit, comfort, within = limit2, comfort2, within2
                else:
                    limit, comfort, within = limit3, comfort3, within3
                flip = PICK_BITS[best]
                q0, ld0 = (v01, d01) if flip & 1 else (v00, d00)
                q1, ld1 = (v11, d11) if flip & 2 else (v10, d10)
                q2, ld2 = (v21, d21) if flip & 4 else (v20, d20)
                q3, ld3 = (v31, d31) if flip & 8 else (v30, d30)

                geometry = ((e_miss + w_miss) / miss_tol
                            + INCIDENCE_WEIGHT * ((1.0 - e_inc) + (1.0 - w_inc)))
                gross = e_miss > miss_tol or w_miss > miss_tol
                total = weight_limit * limit + weight_comfort * comfort + weight_geometry * geometry
                bits_out = 0
                if ok:
                    n_valid += 1
                    if e_double:
                        bits_out |= ELBOW_DOUBLE_ROOT
                    if w_double:
                        bits_out |= WRIST_DOUBLE_ROOT
                    if e_missed:
                        bits_out |= ELBOW_RAY_MISSED
                    if w_missed:
                        bits_out |= WRIST_RAY_MISSED
                    if theta4 < straight_arm_tol_rad:
                        bits_out |= STRAIGHT_ARM
                    if singular:
                        bits_out |= SHOULDER_SINGULAR
                    if not within:
                        bits_out |= OUTSIDE_LIMITS
                    if gross:
                        bits_out |= GROSS_MISS
                    if e_inc < LOW_INCIDENCE or w_inc < LOW_INCIDENCE:
                        bits_out |= LOW_INCIDENCE_BIT
                    if beyond:
                        bits_out |= WRIST_MISS_KEPT

                # Outputs; invalid slots hold zeros (x · 0.0, as the numpy path wrote them).
                elbow_in_camera_m[row, k, 0] = ex * keep
                elbow_in_camera_m[row, k, 1] = ey * keep
                elbow_in_camera_m[row, k, 2] = ez * keep
                wrist_in_camera_m[row, k, 0] = wx * keep
                wrist_in_camera_m[row, k, 1] = wy * keep
                wrist_in_camera_m[row, k, 2] = wz * keep
                elbow_in_torso_m[row, k, 0] = etx * keep
                elbow_in_torso_m[row, k, 1] = ety * keep
                elbow_in_torso_m[row, k, 2] = etz * keep
                wrist_in_torso_m[row, k, 0] = wtx * keep
                wrist_in_torso_m[row, k, 1] = wty * keep
                wrist_in_torso_m[row, k, 2] = wtz * keep
                joint_angles_rad[row, k, 0] = q0 * keep
                joint_angles_rad[row, k, 1] = q1 * keep
                joint_angles_rad[row, k, 2] = q2 * keep
                joint_angles_rad[row, k, 3] = q3 * keep
                limit_distance_rad[row, k, 0] = ld0 * keep
                limit_distance_rad[row, k, 1] = ld1 * keep
                limit_distance_rad[row, k, 2] = ld2 * keep
                limit_distance_rad[row, k, 3] = ld3 * keep
                cost[row, k, 0] = limit * keep
                cost[row, k, 1] = comfort * keep
                cost[row, k, 2] = geometry * keep
                cost[row, k, 3] = 0.0
                elbow_miss_m[row, k] = e_miss * keep
                wrist_miss_m[row, k] = w_miss * keep
                elbow_incidence[row, k] = e_inc * keep
                wrist_incidence[row, k] = w_inc * keep
                total_cost[row, k] = total * keep
                ik_branch[row, k] = best if ok else 0
                flags[row, k] = bits_out
                valid[row, k] = ok
                plausible[row, k] = ok and within and not gross

        # Valid slots by total cost, stable (np.argsort(kind="stable") with invalid = +inf).
        for k in range(4):
            key = total_cost[row, k] if valid[row, k] else np.inf
            rank = 0
            for j in range(4):
                other = total_cost[row, j] if valid[row, j] else np.inf
                if _before(other, key) or (j < k and not _before(key, other)):
                    rank += 1
            order[row, rank] = k
        for p in range(n_valid, 4):
            order[row, p] = -1
        count[row] = n_valid
        status[row] = pre_status[i] if not solve else (OK if n_valid > 0 else NO_CANDIDATE)

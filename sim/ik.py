"""Analytic inverse kinematics of the 4-DOF Pincher: pan + planar three-link chain.

The pan joint fixes the arm's yaw (``atan2(y, x)``); shoulder, elbow and wrist pitch are
parallel and form a planar 3-link chain whose last link (wrist -> tool point) is set by a
chosen approach pitch. Angles are measured from the vertical, as the joints are at q = 0
(arm straight up): link i points along ``(sin theta_i, cos theta_i)`` in the (r, z) plane,
with ``theta_1 = q_s``, ``theta_2 = q_s + q_e``, ``theta_3 = q_s + q_e + q_w``.
"""

from __future__ import annotations

import numpy as np

#: shoulder axis height above the base origin (table top), m: 0.081 base + 0.019 + 0.04
SHOULDER_Z = 0.14
L1 = 0.105  # shoulder -> elbow
L2 = 0.105  # elbow -> wrist
L3 = 0.085  # wrist -> tool point (finger centre)

JOINT_NAMES = ("pan", "shoulder", "elbow", "wrist")
LOWER = np.array([-2.617, -2.2, -2.42, -1.72])
UPPER = np.array([2.617, 2.16, 2.38, 1.68])

#: tool pointing straight down (top-down grasp)
TOP_DOWN = np.pi


def forward(q: np.ndarray) -> np.ndarray:
    """Tool-point position (base frame) of joint angles ``q = (pan, shoulder, elbow, wrist)``."""
    q = np.asarray(q, dtype=float)
    t1 = q[..., 1]
    t2 = t1 + q[..., 2]
    t3 = t2 + q[..., 3]
    r = L1 * np.sin(t1) + L2 * np.sin(t2) + L3 * np.sin(t3)
    z = SHOULDER_Z + L1 * np.cos(t1) + L2 * np.cos(t2) + L3 * np.cos(t3)
    return np.stack([r * np.cos(q[..., 0]), r * np.sin(q[..., 0]), z], axis=-1)


def solve(target: np.ndarray, pitch: float = TOP_DOWN, elbow_up: bool = True) -> np.ndarray:
    """Joint angles that put the tool point at ``target`` with tool direction ``pitch``.

    ``pitch`` is the tool axis angle from the vertical in the arm's plane (pi = pointing
    down). Raises ValueError if the target is out of reach or the solution violates a
    joint limit.
    """
    x, y, z = (float(v) for v in np.asarray(target, dtype=float).reshape(3))
    if not np.all(np.isfinite([x, y, z, pitch])):
        raise ValueError(f"IK target must be finite, got {target!r}, pitch {pitch!r}")
    r = np.hypot(x, y)
    pan = float(np.arctan2(y, x)) if r > 1e-12 else 0.0
    # wrist centre in the (r, z) plane, relative to the shoulder axis
    wr = r - L3 * np.sin(pitch)
    wz = z - SHOULDER_Z - L3 * np.cos(pitch)
    d2 = wr * wr + wz * wz
    c = (d2 - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    if c > 1 + 1e-12 or c < -1 - 1e-12:
        raise ValueError(f"IK target {target!r} out of reach (wrist at distance {np.sqrt(d2):.4f})")
    c = min(1.0, max(-1.0, c))
    qe = np.arccos(c) * (1.0 if elbow_up else -1.0)
    qs = np.arctan2(wr, wz) - np.arctan2(L2 * np.sin(qe), L1 + L2 * np.cos(qe))
    qw = pitch - qs - qe
    q = np.array([pan, qs, qe, qw])
    q[1:] = (q[1:] + np.pi) % (2 * np.pi) - np.pi
    if np.any(q < LOWER - 1e-9) or np.any(q > UPPER + 1e-9):
        raise ValueError(
            f"IK solution {np.round(q, 4)} for target {target!r} violates joint limits")
    return q

"""Elasto-plastic clay balls: permanent dents from contact pressure, and the shape they leave.

Contact-pressure model (models/pincher/README.md, "Clay"): a rigid, locally flat surface (pad,
table, bin floor) pressing a plasticine sphere of radius ``R`` with normal force ``F`` flattens
it until the mean pressure on the flat equals the yield stress ``sigma_y`` (perfect
plasticity, no strain hardening). A flat of depth ``delta`` on a sphere has contact radius
``a`` with ``a**2 = 2 R delta - delta**2 ~= 2 R delta``, so ``F = sigma_y * pi * a**2`` gives

    delta = F / (2 pi R sigma_y).

Below that depth the pressure on the existing flat exceeds ``sigma_y`` and it deepens; at or
above it the contact is elastic (nothing changes). A dent therefore keeps the depth of the
largest force that ever pressed that spot, and dents at different spots add up to the ball's
shape. Dents are stored in the ball's body frame (direction from the centre, depth).

Shape for physics and rendering: the dents' flattening tensor ``D = sum_k (delta_k / 2) n_k
n_k^T`` (a pinch, two opposite dents of depth ``delta``, flattens the axis by ``delta`` on each
side); the ball becomes the ellipsoid with semi-axes ``R - eig(D)`` along ``D``'s eigenvectors.
"""

from __future__ import annotations

import numpy as np

#: dents stored per ball; a contact beyond this merges into the nearest dent
MAX_DENTS = 16


class Dents:
    """The permanent dents of one clay ball (body frame)."""

    def __init__(self, radius: float, yield_stress: float, min_depth: float = 0.0):
        if radius <= 0 or yield_stress <= 0 or min_depth < 0:
            raise ValueError(f"need radius > 0, yield_stress > 0, min_depth >= 0; got {radius}, "
                             f"{yield_stress}, {min_depth}")
        self.radius = float(radius)
        self.yield_stress = float(yield_stress)
        self.min_depth = float(min_depth)
        self.dirs = np.zeros((MAX_DENTS, 3))
        self.depth = np.zeros(MAX_DENTS)
        self.n = 0

    def reset(self) -> None:
        self.n = 0
        self.depth[:] = 0.0

    def depth_for(self, force) -> np.ndarray:
        """Permanent dent depth (m) that normal force ``force`` (N) leaves on a fresh spot."""
        return np.asarray(force, dtype=float) / (2 * np.pi * self.radius * self.yield_stress)

    @property
    def deepest(self) -> float:
        """The deepest dent (m), 0 when none."""
        return float(self.depth[:self.n].max()) if self.n else 0.0

    def press(self, dirs: np.ndarray, forces: np.ndarray) -> bool:
        """Apply contacts (unit directions from the centre in the body frame [k, 3], normal
        forces [k] N); returns whether any dent grew."""
        dirs = np.asarray(dirs, dtype=float).reshape(-1, 3)
        new = self.depth_for(forces).reshape(-1)
        grew = False
        r = self.radius
        for u, dep in zip(dirs, new, strict=True):
            if dep <= self.min_depth:
                continue
            if self.n:
                cos = self.dirs[:self.n] @ u
                k = int(np.argmax(cos))
                # the same flat if u falls within either flat's angular half-width
                half = np.arccos(1 - min(max(self.depth[k], dep), r) / r)
                if cos[k] >= np.cos(half) or self.n == MAX_DENTS:
                    if dep > self.depth[k]:
                        self.depth[k] = dep
                        grew = True
                    continue
            self.dirs[self.n] = u
            self.depth[self.n] = dep
            self.n += 1
            grew = True
        return grew

    def ellipsoid(self, min_axis: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
        """Semi-axes [3] (m, each at least ``min_axis * R``) and the body-frame rotation [3, 3]
        (columns = the axes) of the dented shape."""
        n = self.n
        if n == 0:
            return np.full(3, self.radius), np.eye(3)
        u = self.dirs[:n]
        tensor = (u * (0.5 * self.depth[:n])[:, None]).T @ u
        w, v = np.linalg.eigh(tensor)
        if np.linalg.det(v) < 0:
            v[:, 0] = -v[:, 0]
        return np.maximum(self.radius - w, min_axis * self.radius), v


def render_dent(path: str, width: int = 640, height: int = 480) -> str:
    """Render a clay ball pinched by the default (firm) grasp, then set down on the table with
    its two flats facing sideways, beside a fresh round one: a close-up PNG at ``path``
    (nominal ball, no variation; returns ``path``)."""
    import mujoco
    from matplotlib import image

    from irl.domains.sorting.vocabulary import Action, BallType
    from sim.pincher_sim import PincherSim, SimConfig, Variability
    from sim.scene import BALL_RADIUS, build_scene

    sim = PincherSim(SimConfig(variability=Variability.none()),
                     build_scene([BallType.SOFT_RED, BallType.SOFT_RED]))
    sim.reset_ball(BallType.SOFT_RED, np.random.default_rng(0))
    sim.execute(Action.GRAB_DEFAULT)
    m, d, g = sim.model, sim.data, int(sim.scene.ball_geom[0])
    # turn the ball so that its geom's shortest axis (the flattening) points along world x
    gm = np.zeros(9)
    mujoco.mju_quat2Mat(gm, m.geom_quat[g])
    k = int(np.argmin(m.geom_size[g]))
    perm = np.roll(np.eye(3), -k, axis=0)  # geom axis k -> world x, a proper rotation
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (perm @ gm.reshape(3, 3).T).reshape(9))
    spot = np.array([0.20, 0.0])
    for k, (dx, q) in enumerate(((0.0, quat), (0.03, np.array([1.0, 0, 0, 0])))):
        a = int(sim.scene.ball_qpos[k])
        d.qpos[a:a + 3] = (spot[0] + dx, spot[1], BALL_RADIUS)
        d.qpos[a + 3:a + 7] = q
    d.qpos[sim.scene.arm_qpos] = sim.q_home
    mujoco.mj_forward(m, d)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = (spot[0] + 0.015, spot[1], BALL_RADIUS)
    cam.distance, cam.azimuth, cam.elevation = 0.09, 90.0, -20.0
    with mujoco.Renderer(m, height, width) as r:
        r.update_scene(d, cam)
        image.imsave(path, r.render())
    return path


if __name__ == "__main__":
    import argparse

    p = argparse.ArgumentParser(description="render a dented clay ball (MUJOCO_GL=egl)")
    p.add_argument("--out", default="docs/clay_dent.png")
    print(render_dent(p.parse_args().out))

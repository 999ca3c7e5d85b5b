"""Offscreen MuJoCo rendering of a robot posture, with a translucent ghost of the target posture.

The camera looks straight at the plane of motion -- found from how the root body turns with
theta, so it does not depend on how the MJCF names or orients its joints -- from the side where
a positive theta turns counter-clockwise, follows the centre of mass, and keeps one distance per
clip, chosen so that every posture of the clip fits in the frame. A clip whose centre of mass
travels (a hop under gravity) gets a fixed camera instead, framing the whole path, and may show
that path (dots: travelled, solid; still to come, faint) and a ground line
(:meth:`RobotScene.show_path`).

Any failure to create an OpenGL context (no EGL, no display for GLFW, rendering switched off) is
reported as :class:`RenderUnavailable` with the reason, so that callers can skip a video without
losing the simulation.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Iterable
from typing import Any

import numpy as np

from .config import Config
from .gl_backend import gl_note, prepare_rendering

#: Ghost colour: a light cyan, translucent enough to read as "where the robot should end up".
GHOST_RGBA = (0.30, 0.80, 1.0, 0.35)
#: Free space around the robot's bounding box of the clip, as a factor on its size.
FRAME_MARGIN = 1.08
#: Colours of the centre-of-mass path (travelled, still to come) and of the ground line.
PATH_RGBA = (0.85, 0.20, 0.15, 1.0)
PATH_AHEAD_RGBA = (0.55, 0.45, 0.45, 0.45)
GROUND_RGBA = (0.25, 0.25, 0.28, 1.0)
#: Radius of a path dot and half thickness of the ground line, as fractions of the view height.
PATH_DOT = 0.01
GROUND_HALF_THICKNESS = 0.004
#: Brightest sum of headlight (ambient + diffuse) and scene-light diffuse intensities; above
#: this, lit faces saturate to white and the materials' colours are lost.
MAX_EXPOSURE = 1.0


class RenderUnavailable(RuntimeError):
    """No OpenGL backend could render; the message says why and what to do."""


def backend_in_use() -> str:
    """The MUJOCO_GL value MuJoCo read at import (or will read, if not imported yet)."""
    ctx = sys.modules.get("mujoco.rendering.classic.gl_context")
    used = getattr(ctx, "_MUJOCO_GL", None) if ctx is not None else None
    return used if used is not None else os.environ.get("MUJOCO_GL", "")


def _why_no_gl(exc: BaseException) -> str:
    backend = backend_in_use()
    text = " ".join(str(exc).split()).rstrip(".")
    if len(text) > 200:
        text = text[:197] + "..."
    if backend in ("", "glfw", "glx", "enable", "enabled", "on", "true", "1"):
        hint = "GLFW needs a display; set MUJOCO_GL=egl for headless rendering"
    elif backend == "egl":
        hint = "install Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) for software rendering"
    elif backend == "osmesa":
        hint = "install libosmesa6, or set MUJOCO_GL=egl"
    else:
        hint = "unset MUJOCO_GL to use EGL"
    return f"no OpenGL context (MUJOCO_GL={backend or 'unset'}): {text}; {hint}"


def _import_mujoco() -> Any:
    prepare_rendering()
    note = gl_note()
    if note:
        raise RenderUnavailable(note)
    import mujoco

    return mujoco


def _rotation_vector(R0: np.ndarray, R1: np.ndarray) -> np.ndarray:
    """Axis * angle of the small rotation R1 R0^T (world frame)."""
    dR = R1 @ R0.T
    return 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])


class RobotScene:
    """One robot (and the ghost of its target posture) in an offscreen renderer.

    Parameters
    ----------
    cfg
        scenario; the MuJoCo model is built from it by :func:`vcc_mj.multibody.model.build_model`.
    width, height
        image size [px].
    shadows
        MuJoCo's shadow maps; off by default: with software EGL they cost ~4x the render time,
        and a view straight onto the plane of motion gains nothing from them.

    Raises
    ------
    RenderUnavailable
        if no OpenGL context can be created.
    """

    def __init__(self, cfg: Config, width: int, height: int, *, shadows: bool = False) -> None:
        mujoco = _import_mujoco()
        from .multibody.model import RobotHandles, build_model

        self._mj = mujoco
        self.cfg = cfg
        self.model = model = build_model(cfg)  # a private copy: visual tweaks stay here
        vis = model.vis
        vis.global_.offwidth = max(int(vis.global_.offwidth), width)
        vis.global_.offheight = max(int(vis.global_.offheight), height)
        exposure = float(vis.headlight.ambient[0] + vis.headlight.diffuse[0])
        exposure += float(model.light_diffuse[:, 0].sum()) if model.nlight else 0.0
        if exposure > MAX_EXPOSURE:
            k = MAX_EXPOSURE / exposure
            vis.headlight.ambient[:] *= k
            vis.headlight.diffuse[:] *= k
            model.light_diffuse[:] *= k
        self.handles = RobotHandles.for_config(model, cfg)
        self.data = mujoco.MjData(model)
        self.ghost_data = mujoco.MjData(model)
        try:
            with warnings.catch_warnings():  # GLFW warns, then fails; the failure says it all
                warnings.filterwarnings("ignore", module="glfw")
                self.renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:  # EGL, GLFW and OSMesa each fail with their own type
            raise RenderUnavailable(_why_no_gl(exc)) from exc
        self.width, self.height = width, height
        self.option = mujoco.MjvOption()
        self.perturb = mujoco.MjvPerturb()
        self.shadows = shadows
        self.root = int(model.body_rootid[self.handles.base_body])  # its subtree: the robot
        self._slides = [
            j
            for j in range(model.njnt)
            if model.jnt_bodyid[j] == self.root and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
        ]
        self._robot_geoms = np.array(
            [g for g in range(model.ngeom) if model.body_rootid[model.geom_bodyid[g]] == self.root]
        )
        # limbs: robot geoms not on the root body. In a view onto the plane of motion they are
        # drawn over the body (lifted towards the camera), so that an arm or leg swinging across
        # the body -- in the same plane, physically -- stays visible.
        self._limb_geoms = {int(g) for g in self._robot_geoms if model.geom_bodyid[g] != self.root}
        self.limb_lift = 0.0
        self.normal = self._plane_normal()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        forward = -self.normal
        if abs(forward[2]) > 0.999:
            # looking straight down (up): MuJoCo takes "up" on screen from the azimuth; +y up
            self.camera.elevation = float(np.sign(forward[2]) * 90.0)
            self.camera.azimuth = 90.0 if forward[2] < 0 else -90.0
        else:
            self.camera.elevation = float(np.degrees(np.arcsin(forward[2])))
            self.camera.azimuth = float(np.degrees(np.arctan2(forward[1], forward[0])))
        self.camera.distance = 5.0
        self.ghost_offset = 0.0
        self._offset = np.zeros(3)
        self._backdrop_depth = -np.inf
        #: the camera's fixed look-at point [m] (:meth:`fit` with a path), or None: it follows
        #: the centre of mass
        self.fixed_lookat: np.ndarray | None = None
        self._front = 0.0  # depth of the robot's nearest faces over its CG, limbs lifted [m]
        self._view_height = 1.0  # height of the view at the look-at point [m]
        self._behind = 0.0  # depth behind the robot and its ghost, over the CG [m]
        self._right = self._up = None  # the screen's axes in the world (set by fit)
        self._path: np.ndarray | None = None
        self._ground: np.ndarray | None = None
        #: (kind, position) of the marks added to the last frame: "path", "path_ahead", "ground"
        self.marks: list[tuple[str, np.ndarray]] = []

    # ---------------------------------------------------------------------------------------
    def _plane_normal(self) -> np.ndarray:
        """Unit normal of the plane of motion, oriented so that theta turns positively about it."""
        q = np.asarray(self.cfg.q0(), float)
        R = []
        for dtheta in (0.0, 1e-3):
            turned = q.copy()
            turned[-1] += dtheta  # theta, the last coordinate
            self.pose(self.data, turned)
            R.append(self.data.xmat[self.root].reshape(3, 3).copy())
        w = _rotation_vector(R[0], R[1])
        n = float(np.linalg.norm(w))
        if n < 1e-6:
            raise RuntimeError("theta does not turn the robot's root body; cannot find its plane")
        return w / n

    def pose(self, data: Any, q: Iterable[float], com: Iterable[float] | None = None) -> None:
        """Set the joints to the reduced coordinates q; with ``com``, put the CG there.

        The base's slide joints carry the translation, so the centre of mass ends where the
        simulation logged it (it stays put: zero linear momentum) while the joints move.
        """
        mj, m = self._mj, self.model
        data.qpos[self.handles.qpos_index] = np.asarray(q, float)
        mj.mj_kinematics(m, data)
        mj.mj_comPos(m, data)
        if com is not None and self._slides:
            delta = np.asarray(com, float) - data.subtree_com[self.root]
            for j in self._slides:
                data.qpos[m.jnt_qposadr[j]] += float(delta @ data.xaxis[j])
            mj.mj_kinematics(m, data)
            mj.mj_comPos(m, data)

    def com(self, data: Any) -> np.ndarray:
        """Centre of mass of the robot [m] (the root body's subtree)."""
        return data.subtree_com[self.root].copy()

    def half_extent(self, data: Any, g: int, axis: np.ndarray) -> float:
        """Half the extent of geom g along the world unit vector ``axis`` [m]."""
        mjg = self._mj.mjtGeom
        R = data.geom_xmat[g].reshape(3, 3)
        size = self.model.geom_size[g]
        a = R.T @ axis  # axis in the geom's frame
        kind = self.model.geom_type[g]
        if kind == mjg.mjGEOM_SPHERE:
            return float(size[0])
        if kind == mjg.mjGEOM_CAPSULE:
            return float(abs(a[2]) * size[1] + size[0])
        if kind == mjg.mjGEOM_CYLINDER:
            return float(abs(a[2]) * size[1] + size[0] * np.sqrt(max(0.0, 1 - a[2] ** 2)))
        if kind == mjg.mjGEOM_BOX:
            return float(np.abs(a) @ size)
        if kind == mjg.mjGEOM_ELLIPSOID:
            return float(np.sqrt(np.sum((a * size) ** 2)))
        return float(self.model.geom_rbound[g])

    def bounds(self, data: Any, axes: Iterable[np.ndarray]) -> np.ndarray:
        """(min, max) of the robot's geoms along each axis, relative to the CG: shape (k, 2)."""
        c = self.com(data)
        out = []
        for axis in axes:
            lo, hi = np.inf, -np.inf
            for g in self._robot_geoms:
                x = float((data.geom_xpos[g] - c) @ axis)
                e = self.half_extent(data, g, axis)
                lo, hi = min(lo, x - e), max(hi, x + e)
            out.append((lo, hi))
        return np.array(out)

    def fit(
        self,
        qs: Iterable[Iterable[float]],
        region: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0),
        margin: float = FRAME_MARGIN,
        *,
        path: Iterable[Iterable[float]] | None = None,
    ) -> None:
        """Fix the camera so that every posture in ``qs`` fits in ``region`` of the image.

        ``region`` = (left, top, right, bottom) as fractions of the image width and height; the
        rest is left to the overlay. Without ``path`` the camera keeps following the centre of
        mass, with a fixed offset that centres the postures in the region. With ``path``
        (centre-of-mass positions [m], shape (n, 3)) the camera is fixed, framing every posture
        at every point of the path: the robot moves across the image.
        """
        self.pose(self.data, np.asarray(self.cfg.q0(), float))
        self.camera.lookat[:] = self.com(self.data)
        self.renderer.update_scene(self.data, self.camera, self.option)
        gl = self.renderer.scene.camera[0]
        up = np.array(gl.up, float)
        right = np.cross(np.array(gl.forward, float), up)
        b = np.array([[np.inf, -np.inf]] * 3)
        for q in qs:
            self.pose(self.data, q)
            bq = self.bounds(self.data, (right, up, self.normal))
            b[:, 0] = np.minimum(b[:, 0], bq[:, 0])
            b[:, 1] = np.maximum(b[:, 1], bq[:, 1])
        anchor = None
        if path is not None:  # the postures' box swept along the path (a Minkowski sum)
            pts = np.asarray(list(path), float).reshape(-1, 3)
            anchor = pts[0]
            rel = (pts - anchor) @ np.column_stack([right, up, self.normal])
            b[:, 0] += rel.min(axis=0)
            b[:, 1] += rel.max(axis=0)
        left, top, rgt, bottom = region
        ndc_x = (2 * left - 1, 2 * rgt - 1)
        ndc_y = (1 - 2 * bottom, 1 - 2 * top)
        tan_v = np.tan(np.radians(float(self.model.vis.global_.fovy)) / 2)
        tan_h = tan_v * self.width / self.height
        (x0, x1), (y0, y1), (z0, z1) = b
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        # perspective: the near faces (z1 towards the camera) look largest
        D = margin * max(
            (x1 - x0) / (tan_h * (ndc_x[1] - ndc_x[0])), (y1 - y0) / (tan_v * (ndc_y[1] - ndc_y[0]))
        )
        self.limb_lift = z1 - z0
        D += z1 + self.limb_lift
        self._offset = (cx - D * tan_h * 0.5 * sum(ndc_x)) * right + (
            cy - D * tan_v * 0.5 * sum(ndc_y)
        ) * up
        self.camera.distance = float(D)
        # the ghost sits just behind the robot: the robot stays crisp in front of it, and
        # coincident faces of the two cannot fight for depth
        self.ghost_offset = 1.05 * (z1 - z0)
        # a backdrop plane of the scene must stay behind the ghost whatever the robot's size
        self._backdrop_depth = z0 - self.ghost_offset - 0.5 * (z1 - z0)
        self.fixed_lookat = None if anchor is None else anchor + self._offset
        self._front = z1 + self.limb_lift
        self._behind = z0 - self.ghost_offset - 0.25 * (z1 - z0)
        self._view_height = 2.0 * float(D) * tan_v
        self._right, self._up = right, up

    def show_path(
        self, points: Iterable[Iterable[float]] | None, ground: Iterable[float] | None = None
    ) -> None:
        """Draw these centre-of-mass positions [m] (n, 3) as dots in every frame (the first
        ``path_done`` of :meth:`render` solid, the rest faint), and with ``ground`` [m] a
        horizontal line through that point across the view (behind the robot). None: off."""
        self._path = None if points is None else np.asarray(list(points), float).reshape(-1, 3)
        self._ground = None if ground is None else np.asarray(ground, float).reshape(3)

    def _add_geom(
        self, scene: Any, kind: Any, size: Any, pos: Any, mat: Any, rgba: Any, glow: float = 0.0
    ) -> bool:
        if scene.ngeom >= scene.maxgeom:
            return False
        g = scene.geoms[scene.ngeom]
        self._mj.mjv_initGeom(
            g,
            kind,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.asarray(mat, float).ravel(),
            np.asarray(rgba, np.float32),
        )
        g.category = int(self._mj.mjtCatBit.mjCAT_DECOR)
        g.castshadow = 0
        g.emission = glow  # lit from within: the path reads at any light
        if rgba[3] < 1:
            g.transparent = 1
        scene.ngeom += 1
        return True

    def _add_marks(self, scene: Any, path_done: int | None) -> None:
        """The path's dots in front of the robot, the ground line behind it."""
        mj = self._mj
        self.marks = []
        h = self._view_height
        if self._ground is not None and self._right is not None:
            # across the whole view: twice its width at the look-at point
            half = h * self.width / self.height
            pos = self._ground + self._behind * self.normal
            mat = np.column_stack([self._right, self._up, self.normal])
            size = (half, GROUND_HALF_THICKNESS * h, 1e-4 * h)
            if self._add_geom(scene, mj.mjtGeom.mjGEOM_BOX, size, pos, mat, GROUND_RGBA):
                self.marks.append(("ground", pos))
        if self._path is not None:
            done = len(self._path) if path_done is None else int(path_done)
            lift = (self._front + 2 * PATH_DOT * h) * self.normal
            r = PATH_DOT * h
            for i, p in enumerate(self._path):
                ahead = i >= done
                kind, rgba = ("path_ahead", PATH_AHEAD_RGBA) if ahead else ("path", PATH_RGBA)
                pos = p + lift
                sphere = mj.mjtGeom.mjGEOM_SPHERE
                glow = 0.0 if ahead else 0.8
                if self._add_geom(scene, sphere, (r, r, r), pos, np.eye(3), rgba, glow=glow):
                    self.marks.append((kind, pos))

    # ---------------------------------------------------------------------------------------
    def render(
        self,
        q: Iterable[float],
        q_ghost: Iterable[float] | None = None,
        *,
        com: Iterable[float] | None = None,
        path_done: int | None = None,
    ) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of posture q; the ghost of q_ghost at the same CG;
        the first ``path_done`` dots of :meth:`show_path` solid (None: all)."""
        mj = self._mj
        self.pose(self.data, q, com)
        c = self.com(self.data)
        self.camera.lookat[:] = c + self._offset if self.fixed_lookat is None else self.fixed_lookat
        self.renderer.update_scene(self.data, self.camera, self.option)
        scene = self.renderer.scene
        scene.flags[mj.mjtRndFlag.mjRND_SHADOW] = int(self.shadows)
        self._push_back_backdrop(scene, c)
        self._lift_limbs(scene)
        self._add_marks(scene, path_done)
        if q_ghost is not None:
            self.pose(self.ghost_data, q_ghost)
            shift = c - self.com(self.ghost_data)  # the ghost's CG on the robot's
            eye = np.array(scene.camera[0].pos, float)
            lift = self.limb_lift * self.normal
            n0 = scene.ngeom
            mj.mjv_addGeoms(
                self.model,
                self.ghost_data,
                self.option,
                self.perturb,
                int(mj.mjtCatBit.mjCAT_DYNAMIC),
                scene,
            )
            geom = mj.mjtObj.mjOBJ_GEOM
            for i in range(n0, scene.ngeom):
                g = scene.geoms[i]
                # where the robot's geom would be drawn in the target posture (limbs lifted as
                # the robot's are), then pushed back along the camera's ray through it by
                # ghost_offset and grown by as much: the ghost sits behind the robot (no depth
                # fight where they coincide) yet covers exactly the pixels the robot covers in
                # that posture (a depth offset alone shrinks it towards the image centre)
                p = np.asarray(g.pos, float) + shift
                if g.objtype == geom and g.objid in self._limb_geoms:
                    p = p + lift
                k = self.ghost_scale(p, eye)
                g.pos[:] = eye + k * (p - eye)
                g.size[:] = k * np.asarray(g.size, float)
                g.rgba[:] = GHOST_RGBA
                g.matid = -1
                g.transparent = 1
                g.castshadow = 0
                g.reflectance = 0.0
        return self.renderer.render().copy()

    def ghost_scale(self, p: np.ndarray, eye: np.ndarray) -> float:
        """The factor k that moves point p along the ray from the camera's ``eye`` to
        ghost_offset behind it (along the plane's normal): eye + k (p - eye) projects onto the
        pixel of p, and a geom scaled by k keeps its apparent size there."""
        depth = float((eye - p) @ self.normal)  # along the view axis, which is the normal
        return (depth + self.ghost_offset) / depth if depth > 0 else 1.0

    def _lift_limbs(self, scene: Any) -> None:
        geom = self._mj.mjtObj.mjOBJ_GEOM
        lift = self.limb_lift * self.normal
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            if g.objtype == geom and g.objid in self._limb_geoms:
                g.pos[:] = np.asarray(g.pos) + lift

    def _push_back_backdrop(self, scene: Any, com: np.ndarray) -> None:
        """Move static planes facing the camera behind the robot and its ghost if needed."""
        mj = self._mj
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            if g.type != mj.mjtGeom.mjGEOM_PLANE or g.category != mj.mjtCatBit.mjCAT_STATIC:
                continue
            if abs(float(np.asarray(g.mat).reshape(3, 3)[:, 2] @ self.normal)) < 0.99:
                continue
            depth = float((np.asarray(g.pos) - com) @ self.normal)
            if depth > self._backdrop_depth:
                g.pos[:] = np.asarray(g.pos) + (self._backdrop_depth - depth) * self.normal

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> RobotScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["GHOST_RGBA", "PATH_RGBA", "RenderUnavailable", "RobotScene", "backend_in_use"]

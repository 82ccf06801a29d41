"""MuJoCo geoms of catalog objects, added to a body of an MjSpec.

Collision geoms are the shape's convex pieces (:class:`~graspbench.world.shapes.CollisionPiece`):
MuJoCo primitives where exact, convex meshes otherwise. The visual geom is the full mesh.
"""

from __future__ import annotations

import mujoco
import numpy as np
import numpy.typing as npt

from graspbench.world.objects import ObjectModel

_GEOM_TYPES = {
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}


def _add_mesh(spec: mujoco.MjSpec, name: str, vertices: np.ndarray, faces: np.ndarray) -> None:
    m = spec.add_mesh()
    m.name = name
    m.uservert = np.asarray(vertices, dtype=float).ravel().tolist()
    m.userface = np.asarray(faces, dtype=int).ravel().tolist()


def add_object_geoms(
    spec: mujoco.MjSpec,
    body: mujoco.MjsBody,
    obj: ObjectModel,
    prefix: str,
    *,
    collision: bool = True,
    visual: bool = True,
    rgba: npt.ArrayLike | None = None,
    inertial: bool = True,
) -> list[str]:
    """Add the object's geoms to ``body`` of ``spec`` (geoms in the object frame = body frame).

    Collision geoms ``f"{prefix}_col{i}"`` (contype = conaffinity = 1, group 3) are convex:
    primitives where exact, otherwise convex meshes ``f"{prefix}_col{i}_mesh"``; open
    containers get a bottom disc plus a ring of wall pieces, so the opening stays open. The
    visual geom ``f"{prefix}_visual"`` (contype = conaffinity = 0, group 2) shows the full mesh.
    ``prefix`` must be unique in ``spec``.

    Args:
        spec: Model being built.
        body: Body of ``spec`` that carries the object.
        obj: Catalog object.
        prefix: Name prefix of the added geoms and meshes.
        collision: Add the collision geoms.
        visual: Add the visual geom.
        rgba: Colour override (default ``obj.rgba``).
        inertial: Set the body's explicit inertial to the object's (mass = ``obj.mass``, COM =
            ``obj.com``, inertia of the uniform solid). Turn off when ``body`` carries other mass.

    Returns:
        Names of the collision geoms, in order.
    """
    colour = list(obj.rgba if rgba is None else np.asarray(rgba, dtype=float).tolist())
    names: list[str] = []
    if collision:
        for i, piece in enumerate(obj.geometry.pieces):
            g = body.add_geom()
            g.name = f"{prefix}_col{i}"
            g.type = _GEOM_TYPES[piece.kind]
            if piece.kind == "mesh":
                assert piece.vertices is not None and piece.faces is not None
                _add_mesh(spec, f"{g.name}_mesh", piece.vertices, piece.faces)
                g.meshname = f"{g.name}_mesh"
            else:
                g.size = [*piece.size, *([0.0] * (3 - len(piece.size)))]
            g.pos = list(piece.pos)
            g.contype, g.conaffinity, g.group = 1, 1, 3
            g.rgba = colour
            names.append(g.name)
    if visual:
        mesh = obj.geometry.mesh
        _add_mesh(spec, f"{prefix}_visual_mesh", mesh.vertices, mesh.faces)
        g = body.add_geom()
        g.name = f"{prefix}_visual"
        g.type = mujoco.mjtGeom.mjGEOM_MESH
        g.meshname = f"{prefix}_visual_mesh"
        g.contype, g.conaffinity, g.group = 0, 0, 2
        g.rgba = colour
    if inertial:
        I = obj.inertia
        body.explicitinertial = True
        body.mass = obj.mass
        body.ipos = obj.com.tolist()
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    return names

"""Catalog of parametric objects with real sizes, and their meshes and MuJoCo geoms.

Each object is one YAML file in ``configs/object/`` (or in a user directory passed as
``extra_dirs``): a shape name, its size parameters [m], a mass [kg], a colour and the task
roles it plays. No code is needed to add an object.

Object frame (every module relies on it): the origin is at the centre of the object's bottom
(the face it rests on), +z points up along the main (symmetry) axis, and containers open
towards +z. An object standing upright on a table top at height ``h`` has ``T_world_object``
translation z = ``h``.

Shapes and their ``size`` keys (all lengths are full widths/diameters [m]; keys in brackets
are optional, with the default shown):

- ``cylinder``: diameter, height.
- ``box``: x, y, z.
- ``ellipsoid``: x, y, z.
- ``superquadric``: x, y, z, [e1 = 1.0] (meridian exponent), [e2 = 1.0] (section
  exponent); both in [0.1, 2] so the solid is convex.
- ``cone`` (tapered cylinder, solid frustum): bottom_diameter, top_diameter, height.
- ``cup`` (open, straight or tapered wall): diameter (top, outer), height,
  [bottom_diameter = diameter], [wall_thickness = 0.003], [bottom_thickness = 0.004].
- ``bowl`` (open, curved wall): diameter, height, [bottom_diameter = 0.5 diameter],
  [wall_thickness = 0.004], [bottom_thickness = 0.005].
- ``plate`` (open, shallow sloped rim): diameter, height, [bottom_diameter = 0.6 diameter],
  [wall_thickness = 0.004], [bottom_thickness = 0.004].
- ``bottle``: x, y, z (body widths, total height), [neck_diameter = 0.3 min(x, y)],
  [neck_height = 0.12 z], [shoulder_height = 0.12 z], [section_exponent = 0.6] (1 is an
  elliptic section, smaller values approach a rounded rectangle).

Wall thickness of open containers is measured normal to the wall.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
import trimesh
import yaml

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.paths import configs_dir

ROLES = ("pick_place", "poured", "receiver")
"""Task roles an object can play."""

OPEN_SHAPES = ("cup", "bowl", "plate")
"""Shapes that are open at the top (containers with a cavity)."""

_Default = Callable[[Mapping[str, float]], float]

# shape -> (required size keys, optional size keys with their default as a function of the others)
_SIZE_KEYS: dict[str, tuple[tuple[str, ...], dict[str, _Default]]] = {
    "cylinder": (("diameter", "height"), {}),
    "box": (("x", "y", "z"), {}),
    "ellipsoid": (("x", "y", "z"), {}),
    "superquadric": (("x", "y", "z"), {"e1": lambda s: 1.0, "e2": lambda s: 1.0}),
    "cone": (("bottom_diameter", "top_diameter", "height"), {}),
    "cup": (
        ("diameter", "height"),
        {
            "bottom_diameter": lambda s: s["diameter"],
            "wall_thickness": lambda s: 0.003,
            "bottom_thickness": lambda s: 0.004,
        },
    ),
    "bowl": (
        ("diameter", "height"),
        {
            "bottom_diameter": lambda s: 0.5 * s["diameter"],
            "wall_thickness": lambda s: 0.004,
            "bottom_thickness": lambda s: 0.005,
        },
    ),
    "plate": (
        ("diameter", "height"),
        {
            "bottom_diameter": lambda s: 0.6 * s["diameter"],
            "wall_thickness": lambda s: 0.004,
            "bottom_thickness": lambda s: 0.004,
        },
    ),
    "bottle": (
        ("x", "y", "z"),
        {
            "neck_diameter": lambda s: 0.3 * min(s["x"], s["y"]),
            "neck_height": lambda s: 0.12 * s["z"],
            "shoulder_height": lambda s: 0.12 * s["z"],
            "section_exponent": lambda s: 0.6,
        },
    ),
}
SHAPES = tuple(_SIZE_KEYS)
"""Valid values of an object's ``shape``."""

_EXPONENT_KEYS = ("e1", "e2", "section_exponent")
_EXPONENT_RANGE = (0.1, 2.0)
_YAML_KEYS = ("name", "shape", "size", "mass", "rgba", "roles", "source")
_REQUIRED_YAML_KEYS = ("shape", "size", "mass")
_DEFAULT_RGBA = (0.6, 0.6, 0.6, 1.0)

N_AROUND = 64
"""Vertices per ring of the visual meshes (a multiple of 4, so the bounding box is exact)."""
N_WALL_SEGMENTS = 16
"""Convex wall pieces around an open container's collision model."""
_N_PROFILE = 24  # rings along curved profiles (bowl, bottle shoulder, superquadric meridian)


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_size(shape: str, size: object) -> dict[str, float]:
    """Validated size parameters with defaults filled in (raises ConfigError)."""
    if not isinstance(size, Mapping):
        raise ConfigError(f"'size' must be a mapping of size keys to lengths [m], got {type(size).__name__}")
    required, optional = _SIZE_KEYS[shape]
    valid = ", ".join((*required, *optional))
    for key, value in size.items():
        if key not in required and key not in optional:
            raise ConfigError(f"size key {key!r} is unknown for shape {shape!r}; valid keys are: {valid}")
        if not _is_number(value) or not math.isfinite(value):
            raise ConfigError(f"size key {key!r} must be a number, got {value!r}")
        if value <= 0:
            raise ConfigError(f"size key {key!r} must be positive, got {value!r}")
    missing = [k for k in required if k not in size]
    if missing:
        raise ConfigError(
            f"size of shape {shape!r} misses key(s) {', '.join(missing)}; valid keys are: {valid}"
        )
    out = {k: float(size[k]) for k in required}
    for key, default in optional.items():
        out[key] = float(size[key]) if key in size else float(default(out))
    for key in _EXPONENT_KEYS:
        if key in out and not _EXPONENT_RANGE[0] <= out[key] <= _EXPONENT_RANGE[1]:
            lo, hi = _EXPONENT_RANGE
            raise ConfigError(f"size key {key!r} must be in [{lo}, {hi}] (convex shape), got {out[key]}")
    _check_consistency(shape, out)
    return out


def _check_consistency(shape: str, s: Mapping[str, float]) -> None:
    if shape == "bottle":
        if s["neck_diameter"] > min(s["x"], s["y"]):
            raise ConfigError(f"size key 'neck_diameter' ({s['neck_diameter']}) exceeds min(x, y)")
        if s["neck_height"] + s["shoulder_height"] >= s["z"]:
            raise ConfigError("size keys 'neck_height' + 'shoulder_height' must be less than 'z'")
    if shape in OPEN_SHAPES:
        if s["bottom_thickness"] >= s["height"]:
            raise ConfigError(f"size key 'bottom_thickness' ({s['bottom_thickness']}) must be below 'height'")
        prof = _container_profile(shape, s)
        z = np.linspace(s["bottom_thickness"], s["height"], 50)
        if np.any(prof.inner(z) <= 1e-3):
            raise ConfigError(
                f"size key 'wall_thickness' ({s['wall_thickness']}) leaves no cavity for {shape!r}"
            )


@dataclass(frozen=True)
class ObjectModel:
    """One catalog object: a parametric shape with real size and mass, in the object frame.

    Attributes:
        name: Object id (the YAML file stem).
        shape: One of :data:`SHAPES`.
        size: Size parameters [m] of the shape, defaults filled in (see the module docstring).
        mass: Mass [kg].
        rgba: Colour, 4 values in [0, 1].
        roles: Task roles, a subset of :data:`ROLES`.
        source: Provenance of the figures (e.g. "YCB table" or "estimate").
    """

    name: str
    shape: str
    size: Mapping[str, float] = field(hash=False)
    mass: float
    rgba: tuple[float, float, float, float] = _DEFAULT_RGBA
    roles: tuple[str, ...] = ("pick_place",)
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.shape, str) or self.shape not in _SIZE_KEYS:
            raise ConfigError(f"unknown shape {self.shape!r}; valid shapes are: {', '.join(SHAPES)}")
        size = _check_size(self.shape, self.size)
        if not _is_number(self.mass) or not math.isfinite(self.mass) or self.mass <= 0:
            raise ConfigError(f"'mass' must be a positive number [kg], got {self.mass!r}")
        rgba = tuple(self.rgba) if isinstance(self.rgba, Sequence) and not isinstance(self.rgba, str) else ()
        if len(rgba) != 4 or not all(_is_number(c) and 0.0 <= c <= 1.0 for c in rgba):
            raise ConfigError(f"'rgba' must be 4 numbers in [0, 1], got {self.rgba!r}")
        if isinstance(self.roles, str):
            roles: tuple[Any, ...] = (self.roles,)
        elif isinstance(self.roles, Sequence):
            roles = tuple(self.roles)
        else:
            raise ConfigError(f"'roles' must be a list of roles; valid roles are: {', '.join(ROLES)}")
        bad = [r for r in roles if not isinstance(r, str) or r not in ROLES]
        if bad or not roles:
            raise ConfigError(
                f"'roles' has invalid value(s) {bad or roles!r}; valid roles are: {', '.join(ROLES)}"
            )
        object.__setattr__(self, "size", MappingProxyType(size))
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "rgba", tuple(float(c) for c in rgba))
        object.__setattr__(self, "roles", roles)

    @property
    def _geometry(self) -> _Geometry:
        return _build_geometry(self.shape, tuple(sorted(self.size.items())))

    @property
    def height(self) -> float:
        """Height [m] of the object along its main axis (z extent)."""
        return self._geometry.height

    @property
    def half_extents(self) -> np.ndarray:
        """Half widths (x, y) and half height (z) [m] of the bounding box, centred at (0, 0, height/2)."""
        return self._geometry.half_extents.copy()

    @property
    def radius(self) -> float:
        """Footprint radius [m] about the main axis: the largest half width, max(half_extents[:2]).

        For round objects it is the largest radius of the profile (the rim of a cup, the base
        of a cone); for boxes and bottles it is half the larger footprint side.
        """
        return float(max(self._geometry.half_extents[:2]))

    @property
    def com(self) -> np.ndarray:
        """Centre of mass [m] in the object frame (uniform density over the solid)."""
        return self._geometry.com.copy()

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor (3, 3) [kg m^2] about the centre of mass, object-frame axes."""
        return self._geometry.unit_inertia * self.mass

    @property
    def main_axis(self) -> np.ndarray:
        """Unit main (symmetry) axis in the object frame: always +z."""
        return np.array([0.0, 0.0, 1.0])

    @property
    def opening(self) -> bool:
        """True if the object is open at the top (cup, bowl, plate)."""
        return self.shape in OPEN_SHAPES

    @property
    def opening_center(self) -> np.ndarray:
        """Centre [m] of the top face (the opening of a container, the spout of a poured object)."""
        return np.array([0.0, 0.0, self.height])

    @property
    def is_box(self) -> bool:
        """True if the object is a rectangular box (faces along the object axes)."""
        return self.shape == "box"

    def width_at(self, z: npt.ArrayLike) -> np.ndarray:
        """Outer half widths (x, y) [m] of the object's cross-section at height(s) ``z`` [m].

        Args:
            z: Height(s) in the object frame [m], any shape.

        Returns:
            Array ``(*z.shape, 2)`` of half widths along x and y; zeros outside [0, height].
        """
        z = np.asarray(z, dtype=float)
        g = self._geometry
        wx = np.interp(z, g.profile_z, g.profile_ax, left=0.0, right=0.0)
        wy = np.interp(z, g.profile_z, g.profile_ay, left=0.0, right=0.0)
        return np.stack([wx, wy], axis=-1)


# ----------------------------------------------------------------------------- loading


def _object_dirs(extra_dirs: Iterable[str | Path]) -> list[Path]:
    dirs = [configs_dir() / "object"]
    for d in extra_dirs:
        p = Path(d)
        if not p.is_dir():
            raise ConfigError(f"object directory {str(p)!r} does not exist")
        dirs.append(p)
    return dirs


def _object_files(extra_dirs: Iterable[str | Path]) -> dict[str, Path]:
    files: dict[str, Path] = {}
    for d in _object_dirs(extra_dirs):  # later directories override earlier ones
        for path in sorted(d.glob("*.yaml")):
            files[path.stem] = path
    return files


def list_objects(extra_dirs: Iterable[str | Path] = ()) -> list[str]:
    """Sorted names of the catalog objects (``configs/object/*.yaml``) and of those in ``extra_dirs``."""
    return sorted(_object_files(extra_dirs))


def load_object(name: str, extra_dirs: Iterable[str | Path] = ()) -> ObjectModel:
    """Load one object by name.

    Args:
        name: Object name (YAML file stem).
        extra_dirs: Further directories of ``*.yaml`` objects; a file there overrides a
            catalog file of the same name.

    Raises:
        UnknownNameError: No such object.
        ConfigError: The YAML file is malformed (one-line message naming the file and key).
    """
    files = _object_files(extra_dirs)
    if name not in files:
        raise UnknownNameError("object", name, files)
    return _load_file(files[name])


def _load_file(path: Path) -> ObjectModel:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"{path}: YAML syntax error{where}: {' '.join(str(problem).split())}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping with keys {', '.join(_YAML_KEYS)}")
    unknown = [k for k in data if k not in _YAML_KEYS]
    if unknown:
        raise ConfigError(f"{path}: unknown key {unknown[0]!r}; valid keys are: {', '.join(_YAML_KEYS)}")
    missing = [k for k in _REQUIRED_YAML_KEYS if k not in data]
    if missing:
        raise ConfigError(
            f"{path}: missing key(s) {', '.join(missing)}; valid keys are: {', '.join(_YAML_KEYS)}"
        )
    name = data.get("name", path.stem)
    if name != path.stem:
        raise ConfigError(f"{path}: 'name' is {name!r} but must equal the file name {path.stem!r}")
    kwargs: dict[str, Any] = {
        "name": name,
        "shape": data["shape"],
        "size": data["size"],
        "mass": data["mass"],
    }
    for key in ("rgba", "roles"):
        if key in data:
            kwargs[key] = data[key]
    kwargs["source"] = str(data.get("source", ""))
    try:
        return ObjectModel(**kwargs)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


# ----------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class _Profile:
    """Outer and inner wall radius [m] of an open container as functions of height [m]."""

    outer: Callable[[np.ndarray], np.ndarray]
    inner: Callable[[np.ndarray], np.ndarray]
    curved: bool


def _container_profile(shape: str, s: Mapping[str, float]) -> _Profile:
    rb, rt, h, t = s["bottom_diameter"] / 2, s["diameter"] / 2, s["height"], s["wall_thickness"]
    if shape == "bowl":  # sine profile: sloped at the base, vertical at the rim

        def outer(z: np.ndarray) -> np.ndarray:
            return rb + (rt - rb) * np.sin(0.5 * np.pi * np.asarray(z) / h)

        def slope(z: np.ndarray) -> np.ndarray:
            return (rt - rb) * 0.5 * np.pi / h * np.cos(0.5 * np.pi * np.asarray(z) / h)

    else:  # cup, plate: straight wall

        def outer(z: np.ndarray) -> np.ndarray:
            return rb + (rt - rb) * np.asarray(z) / h

        def slope(z: np.ndarray) -> np.ndarray:
            return np.full(np.shape(z), (rt - rb) / h)

    def inner(z: np.ndarray) -> np.ndarray:  # offset by t along the wall normal
        return outer(z) - t * np.sqrt(1.0 + slope(z) ** 2)

    return _Profile(outer, inner, curved=shape == "bowl")


@dataclass(frozen=True)
class _Piece:
    """One convex collision piece: a primitive (size as MuJoCo's) or a convex mesh."""

    kind: str  # "cylinder" | "box" | "ellipsoid" | "mesh"
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True)
class _Geometry:
    mesh: trimesh.Trimesh
    pieces: tuple[_Piece, ...]
    height: float
    half_extents: np.ndarray
    com: np.ndarray
    unit_inertia: np.ndarray  # inertia per unit mass about the COM
    profile_z: np.ndarray
    profile_ax: np.ndarray
    profile_ay: np.ndarray


def _sgnpow(x: np.ndarray, e: float) -> np.ndarray:
    return np.sign(x) * np.abs(x) ** e


def _ring_points(z: float, ax: float, ay: float, e: float, n: int = N_AROUND) -> np.ndarray:
    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([ax * _sgnpow(np.cos(th), e), ay * _sgnpow(np.sin(th), e), np.full(n, z)])


def _lathe(rings: np.ndarray, n: int = N_AROUND) -> trimesh.Trimesh:
    """Closed mesh swept through rings ``(K, 4)`` = (z, ax, ay, section exponent) [m].

    A ring with ax = ay = 0 is a pole (one vertex); the first and last rings must be poles.
    """
    verts: list[np.ndarray] = []
    ring_idx: list[np.ndarray] = []
    count = 0
    for z, ax, ay, e in rings:
        if ax == 0.0 and ay == 0.0:
            verts.append(np.array([[0.0, 0.0, z]]))
            ring_idx.append(np.full(n, count))
            count += 1
        else:
            verts.append(_ring_points(z, ax, ay, e, n))
            ring_idx.append(np.arange(count, count + n))
            count += n
    faces = []
    for a, b in itertools.pairwise(ring_idx):
        a1, b1 = np.roll(a, -1), np.roll(b, -1)
        faces.append(np.column_stack([a, a1, b1]))
        faces.append(np.column_stack([a, b1, b]))
    f = np.concatenate(faces)
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]  # drop fan degenerates
    mesh = trimesh.Trimesh(np.concatenate(verts), f, process=True)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def _hull_piece(points: np.ndarray) -> _Piece:
    hull = trimesh.Trimesh(points).convex_hull
    return _Piece("mesh", vertices=np.asarray(hull.vertices), faces=np.asarray(hull.faces))


def _pole(z: float) -> list[float]:
    return [z, 0.0, 0.0, 1.0]


def _round_rings(z: np.ndarray, r: np.ndarray) -> np.ndarray:
    return np.column_stack([z, r, r, np.ones_like(z)])


def _shape_geometry(shape: str, s: Mapping[str, float]) -> tuple[trimesh.Trimesh, list[_Piece], np.ndarray]:
    """Mesh, collision pieces and outer profile rings (z, ax, ay, e) of a non-box shape."""
    if shape == "box":
        x, y, z = s["x"], s["y"], s["z"]
        mesh = trimesh.creation.box(extents=(x, y, z))
        mesh.apply_translation((0.0, 0.0, z / 2))
        prof = np.array([[0.0, x / 2, y / 2, 1.0], [z, x / 2, y / 2, 1.0]])
        return mesh, [_Piece("box", (0.0, 0.0, z / 2), (x / 2, y / 2, z / 2))], prof
    if shape == "cylinder":
        r, h = s["diameter"] / 2, s["height"]
        prof = _round_rings(np.array([0.0, h]), np.array([r, r]))
        return (
            _lathe(np.vstack([_pole(0.0), prof, _pole(h)])),
            [_Piece("cylinder", (0, 0, h / 2), (r, h / 2))],
            prof,
        )
    if shape == "cone":
        h = s["height"]
        prof = _round_rings(np.array([0.0, h]), np.array([s["bottom_diameter"] / 2, s["top_diameter"] / 2]))
        mesh = _lathe(np.vstack([_pole(0.0), prof, _pole(h)]))
        return mesh, [_hull_piece(mesh.vertices)], prof
    if shape in ("ellipsoid", "superquadric"):
        a, b, c = s["x"] / 2, s["y"] / 2, s["z"] / 2
        e1, e2 = (s["e1"], s["e2"]) if shape == "superquadric" else (1.0, 1.0)
        eta = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 2 * _N_PROFILE + 1)[1:-1]  # includes eta = 0
        scale = np.abs(np.cos(eta)) ** e1
        zq = c * (1.0 + _sgnpow(np.sin(eta), e1))
        prof = np.column_stack([zq, a * scale, b * scale, np.full_like(zq, e2)])
        mesh = _lathe(np.vstack([_pole(0.0), prof, _pole(2 * c)]))
        prof = np.vstack([[0.0, 0.0, 0.0, e2], prof, [2 * c, 0.0, 0.0, e2]])
        if shape == "ellipsoid":
            return mesh, [_Piece("ellipsoid", (0.0, 0.0, c), (a, b, c))], prof
        return mesh, [_hull_piece(mesh.vertices)], prof
    if shape == "bottle":
        a, b, h, e = s["x"] / 2, s["y"] / 2, s["z"], s["section_exponent"]
        rn, hn, hs = s["neck_diameter"] / 2, s["neck_height"], s["shoulder_height"]
        z_body, z_neck = h - hn - hs, h - hn
        u = np.linspace(0.0, 1.0, _N_PROFILE // 2 + 1)  # shoulder: a quarter-ellipse blend
        w = np.sqrt(1.0 - u**2)
        shoulder = np.column_stack(
            [z_body + hs * u, rn + (a - rn) * w, rn + (b - rn) * w, 1.0 + (e - 1.0) * w]
        )
        prof = np.vstack([[0.0, a, b, e], shoulder, [h, rn, rn, 1.0]])
        mesh = _lathe(np.vstack([_pole(0.0), prof, _pole(h)]))
        body_pts = mesh.vertices[mesh.vertices[:, 2] <= z_neck + 1e-12]
        pieces = [_hull_piece(body_pts), _Piece("cylinder", (0.0, 0.0, z_neck + hn / 2), (rn, hn / 2))]
        return mesh, pieces, prof
    if shape in OPEN_SHAPES:
        return _container_geometry(shape, s)
    raise ConfigError(f"unknown shape {shape!r}; valid shapes are: {', '.join(SHAPES)}")


def _container_geometry(
    shape: str, s: Mapping[str, float]
) -> tuple[trimesh.Trimesh, list[_Piece], np.ndarray]:
    """Open container: a solid with a cavity; collision = bottom disc + ring of convex wall pieces."""
    p = _container_profile(shape, s)
    h, tb = s["height"], s["bottom_thickness"]
    n_z = _N_PROFILE if p.curved else 1
    z_out = np.linspace(0.0, h, n_z + 1)
    z_in = np.linspace(h, tb, n_z + 1)
    outer = _round_rings(z_out, p.outer(z_out))
    inner = _round_rings(z_in, p.inner(z_in))
    mesh = _lathe(np.vstack([_pole(0.0), outer, inner, _pole(tb)]))

    r0, r1 = p.outer(np.array([0.0, tb]))
    disc = np.vstack([_ring_points(0.0, r0, r0, 1.0, 32), _ring_points(tb, r1, r1, 1.0, 32)])
    pieces = [_hull_piece(disc)]
    layers = np.linspace(tb, h, (4 if p.curved else 1) + 1)  # the disc closes the wall's foot
    th = np.linspace(0.0, 2.0 * np.pi, N_WALL_SEGMENTS + 1)
    for z0, z1 in itertools.pairwise(layers):
        zz = np.array([z0, z1])
        ro, ri = p.outer(zz), np.maximum(p.inner(zz), 0.0)
        for t0, t1 in itertools.pairwise(th):
            ang_o = np.array([t0, 0.5 * (t0 + t1), t1])
            ang_i = np.array([t0, t1])
            pts = [
                np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(len(ang), z)])
                for z, r_o, r_i in zip(zz, ro, ri, strict=True)
                for r, ang in ((r_o, ang_o), (r_i, ang_i))
            ]
            pieces.append(_hull_piece(np.vstack(pts)))
    return mesh, pieces, outer


@functools.lru_cache(maxsize=128)
def _build_geometry(shape: str, size_items: tuple[tuple[str, float], ...]) -> _Geometry:
    s = dict(size_items)
    mesh, pieces, prof = _shape_geometry(shape, s)
    lo, hi = mesh.bounds
    half = 0.5 * (hi - lo)
    com = np.asarray(mesh.center_mass, dtype=float)
    return _Geometry(
        mesh=mesh,
        pieces=tuple(pieces),
        height=float(hi[2] - lo[2]),
        half_extents=half,
        com=np.where(np.abs(com) < 1e-12, 0.0, com),
        unit_inertia=np.asarray(mesh.moment_inertia, dtype=float) / mesh.volume,
        profile_z=prof[:, 0].copy(),
        profile_ax=prof[:, 1].copy(),
        profile_ay=prof[:, 2].copy(),
    )


def object_mesh(obj: ObjectModel) -> trimesh.Trimesh:
    """Watertight closed mesh [m] of the object's real shape, in the object frame.

    Round shapes are swept profiles, the superquadric its parametric surface, open
    containers a solid with an interior cavity (walls and bottom). Returns a fresh copy.
    """
    return obj._geometry.mesh.copy()


def collision_piece_count(obj: ObjectModel) -> int:
    """Number of collision geoms :func:`add_object_geoms` adds for ``obj``."""
    return len(obj._geometry.pieces)


# ----------------------------------------------------------------------------- MuJoCo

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
        for i, piece in enumerate(obj._geometry.pieces):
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
        mesh = obj._geometry.mesh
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

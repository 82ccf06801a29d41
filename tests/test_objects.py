"""Tests of the object catalog: sizes, masses, meshes, MuJoCo geoms and YAML loading."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.paths import configs_dir
from graspbench.world.objects import (
    ObjectModel,
    add_object_geoms,
    collision_piece_count,
    list_objects,
    load_object,
    object_mesh,
)

# Reference figures (reference/objects.md): full extents x, y, z [m] and mass [kg].
REFERENCE = {
    "master_chef_can": ((0.102, 0.102, 0.139), 0.414),
    "green_plushie": ((0.110, 0.110, 0.115), 0.080),
    "pringles": ((0.075, 0.075, 0.250), 0.205),
    "soft_scrub": ((0.098, 0.065, 0.250), 1.131),
    "sun_maid": ((0.092, 0.041, 0.139), 0.350),
    "yellow_cone": ((0.110, 0.110, 0.180), 0.150),
    "white_cup": ((0.080, 0.080, 0.090), 0.120),
    "mustard": ((0.050, 0.085, 0.175), 0.603),
    "red_cup": ((0.090, 0.090, 0.080), 0.050),
    "red_plate": ((0.258, 0.258, 0.024), 0.279),
    "red_bowl": ((0.159, 0.159, 0.053), 0.147),
    "cheezit": ((0.060, 0.158, 0.210), 0.411),
}
CONTAINERS = ("white_cup", "red_cup", "red_plate", "red_bowl")


def _yaml_extents(name: str) -> np.ndarray:
    """Nominal full extents [m] read straight from the YAML file."""
    data = yaml.safe_load((configs_dir() / "object" / f"{name}.yaml").read_text())
    s = data["size"]
    if "x" in s:
        return np.array([s["x"], s["y"], s["z"]])
    d = max(s.get("diameter", 0.0), s.get("bottom_diameter", 0.0), s.get("top_diameter", 0.0))
    return np.array([d, d, s["height"]])


def _object_scene(obj: ObjectModel, *, free: bool = True) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.0, 1.0, 0.1])
    body = spec.worldbody.add_body(name="obj", pos=[0.0, 0.0, 0.001 if free else 0.0])
    if free:
        body.add_freejoint()
    add_object_geoms(spec, body, obj, "obj")
    return spec


def test_catalog_lists_the_twelve_objects() -> None:
    assert list_objects() == sorted(REFERENCE)


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_sizes_and_mass_match_reference(name: str) -> None:
    obj = load_object(name)
    extents, mass = REFERENCE[name]
    assert obj.name == name
    assert obj.mass == pytest.approx(mass, abs=1e-12)
    np.testing.assert_allclose(_yaml_extents(name), extents, atol=1e-12)
    mesh = object_mesh(obj)
    assert mesh.is_watertight and mesh.volume > 0
    lo, hi = mesh.bounds
    np.testing.assert_allclose(hi - lo, extents, atol=1e-3)
    np.testing.assert_allclose(lo, [-extents[0] / 2, -extents[1] / 2, 0.0], atol=1e-3)  # bottom-centre frame
    np.testing.assert_allclose(2 * obj.half_extents, extents, atol=1e-3)
    assert obj.height == pytest.approx(extents[2], abs=1e-3)
    assert obj.radius == pytest.approx(max(extents[:2]) / 2, abs=1e-3)
    np.testing.assert_allclose(obj.main_axis, [0, 0, 1])
    np.testing.assert_allclose(obj.opening_center, [0, 0, obj.height])
    assert obj.opening == (name in CONTAINERS)
    assert obj.is_box == (name in ("sun_maid", "cheezit"))
    np.testing.assert_allclose(obj.com[:2], 0.0, atol=1e-9)
    assert 0.0 < obj.com[2] < obj.height


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_compiled_body_mass_equals_catalog(name: str) -> None:
    obj = load_object(name)
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="obj")
    cols = add_object_geoms(spec, body, obj, "o")
    model = spec.compile()
    bid = model.body("obj").id
    assert model.body_mass[bid] == pytest.approx(obj.mass, abs=1e-9)
    np.testing.assert_allclose(model.body_ipos[bid], obj.com, atol=1e-9)
    assert cols == [f"o_col{i}" for i in range(collision_piece_count(obj))]
    for geom_name in cols:
        g = model.geom(geom_name)
        assert (g.contype[0], g.conaffinity[0], g.group[0]) == (1, 1, 3)
        assert g.type[0] != mujoco.mjtGeom.mjGEOM_CAPSULE
    vis = model.geom("o_visual")
    assert (vis.contype[0], vis.conaffinity[0], vis.group[0]) == (0, 0, 2)


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_object_rests_upright_on_a_plane(name: str) -> None:
    obj = load_object(name)
    model = _object_scene(obj).compile()
    data = mujoco.MjData(model)
    for _ in range(round(0.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert all(int(w.number) == 0 for w in data.warning)
    bid = model.body("obj").id
    z_axis = data.xmat[bid].reshape(3, 3)[:, 2]
    assert z_axis[2] > np.cos(np.radians(5.0))
    assert abs(data.xpos[bid][2]) < 2e-3  # resting on the floor, not sunk or bouncing
    assert np.linalg.norm(data.xpos[bid][:2]) < 5e-3


def _sphere_contacts(obj: ObjectModel, centre: np.ndarray, radius: float) -> int:
    """Number of contacts between a free sphere at ``centre`` [m] and the static object."""
    spec = _object_scene(obj, free=False)
    ball = spec.worldbody.add_body(name="ball", pos=centre.tolist())
    ball.add_freejoint()
    ball.add_geom(name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], mass=0.01)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ball_id = model.geom("ball").id
    obj_body = model.body("obj").id
    return sum(
        1
        for c in data.contact[: data.ncon]
        if ball_id in (c.geom1, c.geom2) and obj_body in model.geom_bodyid[[c.geom1, c.geom2]]
    )


@pytest.mark.parametrize("name", CONTAINERS)
def test_container_opening_stays_open(name: str) -> None:
    obj = load_object(name)
    h, tb, t = obj.height, obj.size["bottom_thickness"], obj.size["wall_thickness"]
    r = min(0.008, 0.3 * (h - tb))
    # Inside the cavity, near the bottom and off-centre (a convex hull would swallow it).
    z = tb + r + 0.002
    slope = (obj.width_at(z + 1e-4)[0] - obj.width_at(z - 1e-4)[0]) / 2e-4
    stretch = np.hypot(1.0, slope)  # horizontal length per unit of normal distance to the wall
    r_inner = obj.width_at(z)[0] - t * stretch
    chord_sag = r_inner * (1.0 - np.cos(np.pi / 16))  # wall pieces' inner faces are chords
    x_in = r_inner - chord_sag - (r + 0.002) * stretch
    assert x_in > 2 * r
    for ang in np.linspace(0.0, 2 * np.pi, 7, endpoint=False):
        centre = np.array([x_in * np.cos(ang), x_in * np.sin(ang), z])
        assert _sphere_contacts(obj, centre, r) == 0
    assert _sphere_contacts(obj, np.array([0.0, 0.0, 0.5 * (tb + h) + 0.002]), r) == 0
    # Through the wall, at mid-height, at angles on and between the wall pieces' seams.
    zw = 0.5 * (tb + h)
    x_wall = obj.width_at(zw)[0] - 0.5 * t
    for ang in np.linspace(0.0, 2 * np.pi, 11, endpoint=False):
        centre = np.array([x_wall * np.cos(ang), x_wall * np.sin(ang), zw])
        assert _sphere_contacts(obj, centre, 0.002) > 0
    # Through the bottom.
    assert _sphere_contacts(obj, np.array([0.01, 0.0, 0.5 * tb]), 0.002) > 0


def test_width_at_follows_the_profile() -> None:
    cone = load_object("yellow_cone")
    np.testing.assert_allclose(cone.width_at([0.0, 0.09, 0.18]), [[0.055] * 2, [0.035] * 2, [0.015] * 2])
    np.testing.assert_allclose(cone.width_at([-0.01, 0.2]), 0.0)
    box = load_object("cheezit")
    np.testing.assert_allclose(box.width_at(0.1), [0.03, 0.079])
    assert box.width_at(np.zeros((3, 2))).shape == (3, 2, 2)
    bottle = load_object("mustard")
    np.testing.assert_allclose(bottle.width_at(0.05), [0.025, 0.0425])
    np.testing.assert_allclose(bottle.width_at(0.17), [0.0125, 0.0125])


def test_unknown_object_lists_valid_names() -> None:
    with pytest.raises(UnknownNameError) as e:
        load_object("teapot")
    msg = str(e.value)
    assert "teapot" in msg and "master_chef_can" in msg and "red_bowl" in msg and "\n" not in msg


def _write(directory: Path, name: str, text: str) -> Path:
    path = directory / f"{name}.yaml"
    path.write_text(text)
    return path


def test_user_yaml_in_extra_dir_loads(tmp_path: Path) -> None:
    _write(
        tmp_path,
        "toy_egg",
        "shape: ellipsoid\nsize: {x: 0.04, y: 0.05, z: 0.06}\nmass: 0.05\nroles: [pick_place]\n",
    )
    assert "toy_egg" in list_objects([tmp_path])
    assert "toy_egg" not in list_objects()
    egg = load_object("toy_egg", extra_dirs=[tmp_path])
    assert egg.shape == "ellipsoid" and egg.name == "toy_egg"
    np.testing.assert_allclose(egg.half_extents, [0.02, 0.025, 0.03], atol=1e-4)
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="egg")
    assert add_object_geoms(spec, body, egg, "egg", visual=False) == ["egg_col0"]
    assert spec.compile().body_mass[1] == pytest.approx(0.05, abs=1e-12)
    # Defaults of an open container are filled in.
    _write(tmp_path, "mug", "shape: cup\nsize: {diameter: 0.08, height: 0.09}\nmass: 0.3\nroles: [poured]\n")
    mug = load_object("mug", [tmp_path])
    assert mug.opening and mug.size["wall_thickness"] > 0 and mug.size["bottom_diameter"] == 0.08


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("shape: box\nsize: {x: 0.1, y: 0.1\nmass: 0.1\n", ["YAML syntax error", "line"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\nmass: 0.1\ncolour: red\n", ["'colour'", "rgba"]),
        (
            "shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1, w: 0.1}\nmass: 0.1\n",
            ["'w'", "valid keys are: x, y, z"],
        ),
        ("shape: box\nsize: {x: -0.1, y: 0.1, z: 0.1}\nmass: 0.1\n", ["'x'", "positive"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: big}\nmass: 0.1\n", ["'z'", "number"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1}\nmass: 0.1\n", ["misses", "z"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\n", ["missing", "mass"]),
        ("shape: blob\nsize: {x: 0.1}\nmass: 0.1\n", ["'blob'", "cylinder", "superquadric"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\nmass: 0\n", ["mass"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\nmass: 0.1\nroles: [eat]\n", ["roles", "receiver"]),
        ("shape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\nmass: 0.1\nrgba: [1, 0]\n", ["rgba"]),
        (
            "shape: cup\nsize: {diameter: 0.05, height: 0.05, wall_thickness: 0.03}\nmass: 0.1\n",
            ["wall_thickness"],
        ),
        ("name: other\nshape: box\nsize: {x: 0.1, y: 0.1, z: 0.1}\nmass: 0.1\n", ["'name'", "bad"]),
    ],
)
def test_malformed_yaml_raises_one_line_config_error(tmp_path: Path, text: str, fragments: list[str]) -> None:
    path = _write(tmp_path, "bad", text)
    with pytest.raises(ConfigError) as e:
        load_object("bad", extra_dirs=[tmp_path])
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg
    for fragment in fragments:
        assert fragment in msg


def test_missing_extra_dir_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        list_objects([tmp_path / "nope"])

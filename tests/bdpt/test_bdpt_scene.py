"""Scenes: the builder, the file format, mesh files, built-in scenes and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

import bdpt
from bdpt import Scene, SceneError, load_scene
from bdpt.geometry import Geometry


def _room(tmp_path, mesh_name="tri.obj"):
    """A scene with every shape type: a mesh file, inline triangles and a sphere."""
    mesh = trimesh.creation.box(extents=(0.5, 0.5, 0.5))
    mesh.apply_translation((0.0, 0.25, 0.0))
    mesh.export(tmp_path / mesh_name)
    return (Scene("room")
            .add_material("white", "diffuse", albedo=(0.7, 0.6, 0.5))
            .add_material("glass", "dielectric", ior=1.5)
            .add_material("chrome", "mirror", reflectance=0.9)
            .add_box((-2, 0, -2), (2, 2, 2), "white", inward=True)
            .add_mesh(tmp_path / mesh_name, "chrome")
            .add_sphere((0.8, 0.3, 0.0), 0.3, "glass")
            .add_quad((-0.3, 1.99, -0.3), (0.6, 0, 0), (0, 0, 0.6), "white", emission=4.0)
            .set_camera((0, 1, 1.9), (0, 0.5, 0), fov=50, width=8, height=6)
            .set_render(kmax=4, light_tracing=False))


def test_save_and_load_give_an_equal_scene(tmp_path):
    scene = _room(tmp_path)
    path = scene.save(tmp_path / "sub" / "room.json")
    doc = json.loads(path.read_text())
    assert doc["format"] == "bdpt-scene" and doc["version"] == 1
    assert doc["shapes"][1]["file"] == "../tri.obj"  # rewritten relative to the file
    loaded = load_scene(path)
    assert loaded == scene
    assert loaded.render_settings == {"kmax": 4, "light_tracing": False}
    # saved again elsewhere, the mesh path follows
    again = load_scene(loaded.save(tmp_path / "elsewhere.json"))
    assert again == scene
    a, b = Geometry(scene).arrays, Geometry(again).arrays
    np.testing.assert_array_equal(a.tri_p0, b.tri_p0)
    np.testing.assert_array_equal(a.light_le, b.light_le)


@pytest.mark.parametrize("ext", ["obj", "ply", "glb", "stl"])
def test_mesh_formats_read_by_trimesh(tmp_path, ext):
    scene = _room(tmp_path, f"tri.{ext}")
    geo = Geometry(scene)
    assert geo.n_triangles == 12 + 12 + 2 and geo.n_spheres == 1 and geo.n_lights == 2
    hit = geo.intersect([[0.0, 1.5, 0.0]], [[0.0, -1.0, 0.0]])
    np.testing.assert_allclose(hit["position"], [[0.0, 0.5, 0.0]], atol=1e-6)


def test_mesh_transform_and_flip(tmp_path):
    trimesh.creation.box(extents=(1, 1, 1)).export(tmp_path / "box.ply")
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    m[:3, 3] = (0.0, 3.0, 0.0)
    scene = (Scene("t").add_material("w", "diffuse")
             .add_mesh(tmp_path / "box.ply", "w", transform=m, emission=1.0)
             .set_camera((0, 3, 5), (0, 3, 0)))
    geo = Geometry(scene)
    hit = geo.intersect([[0.0, 3.0, 5.0], [5.0, 3.0, 0.0]], [[0.0, 0.0, -1.0], [-1.0, 0, 0]])
    np.testing.assert_allclose(hit["t"], [4.5, 4.0], atol=1e-6)
    np.testing.assert_allclose(hit["normal"], [[0, 0, 1], [1, 0, 0]], atol=1e-12)
    flipped = Geometry(Scene("f").add_material("w", "diffuse")
                       .add_mesh(tmp_path / "box.ply", "w", transform=m, emission=1.0,
                                 flip_normals=True).set_camera((0, 3, 5), (0, 3, 0)))
    np.testing.assert_allclose(flipped.intersect([[0.0, 3.0, 5.0]], [[0, 0, -1.0]])["normal"],
                               [[0, 0, -1]], atol=1e-12)
    mirrored = m.copy()
    mirrored[0, 0] = -2.0  # a reflection keeps the normals outward
    geo = Geometry(Scene("m").add_material("w", "diffuse")
                   .add_mesh(tmp_path / "box.ply", "w", transform=mirrored, emission=1.0)
                   .set_camera((0, 3, 5), (0, 3, 0)))
    np.testing.assert_allclose(geo.intersect([[5.0, 3.0, 0.0]], [[-1.0, 0, 0]])["normal"],
                               [[1, 0, 0]], atol=1e-12)


def test_mesh_arrays_are_kept_read_only_and_follow_new_shapes(tmp_path):
    scene = _room(tmp_path)
    v, f = scene.mesh_arrays(0)
    assert scene.mesh_arrays(0)[0] is v  # kept: a render does not convert them again
    assert not v.flags.writeable and not f.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        v[0, 0] = 1.0
    box = trimesh.creation.box(extents=(0.5, 0.5, 0.5))
    np.testing.assert_array_equal(scene.mesh_arrays(1)[0], box.vertices + (0.0, 0.25, 0.0))
    np.testing.assert_array_equal(v, np.asarray(scene.shapes[0]["vertices"]))
    # a shape added later has arrays of its own
    scene.add_triangles([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "white")
    np.testing.assert_array_equal(scene.mesh_arrays(4)[1], [[0, 1, 2]])
    assert scene.mesh_arrays(0)[0] is v


@pytest.mark.parametrize("name", bdpt.scenes.NAMES)
def test_builtin_scene_files_match_their_builders(name):
    assert bdpt.scenes.load(name) == bdpt.scenes.get(name)


def test_builtin_scenes_listed():
    assert {"furnace", "glass_sphere"} <= set(bdpt.scenes.NAMES)
    with pytest.raises(ValueError, match="'glass_sphere'"):
        bdpt.scenes.get("glas_sphere")


# ---- bad input: every error names the problem, the file and the field ---------------------

def _write(tmp_path, doc, name="bad.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def _doc():
    return bdpt.scenes.get("furnace").to_dict()


def test_scene_without_light(tmp_path):
    doc = _doc()
    del doc["shapes"][0]["emission"]
    p = _write(tmp_path, doc)
    with pytest.raises(SceneError, match=r"bad\.json: shapes: the scene has no light"):
        load_scene(p)
    with pytest.raises(SceneError, match="no light"):
        bdpt.render(Scene("dark").add_material("w", "diffuse").add_box((0, 0, 0), (1, 1, 1), "w")
                    .set_camera((0.5, 0.5, 0.5), (0.5, 0.5, 0)))


def test_missing_mesh_file(tmp_path):
    doc = _doc()
    doc["shapes"].append({"type": "mesh", "file": "nowhere.obj", "material": "wall"})
    with pytest.raises(SceneError, match=r"bad\.json: shapes\[1\]\.file: mesh file "
                                         r"'.*nowhere\.obj' does not exist"):
        load_scene(_write(tmp_path, doc))


@pytest.mark.parametrize("name, content", [
    ("garbage.obj", "this is not\na mesh\n"),
    ("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n"),
    ("garbage.glb", "\x00\x01 not glTF"),
])
def test_malformed_mesh_file(tmp_path, name, content):
    (tmp_path / name).write_text(content)
    doc = _doc()
    doc["shapes"].append({"type": "mesh", "file": name, "material": "wall"})
    with pytest.raises(SceneError, match=rf"bad\.json: shapes\[1\]\.file: .*{name}"):
        load_scene(_write(tmp_path, doc))
    with pytest.raises(SceneError, match=rf"shapes\[1\]\.file: .*{name}"):
        Scene("b").add_material("w", "diffuse").add_box((0, 0, 0), (1, 1, 1), "w").add_mesh(
            tmp_path / name, "w")


def test_unknown_material(tmp_path):
    doc = _doc()
    doc["shapes"][0]["material"] = "wal"
    with pytest.raises(SceneError, match=r"bad\.json: shapes\[0\]\.material: unknown material "
                                         r"'wal'; the materials are 'wall'"):
        load_scene(_write(tmp_path, doc))
    doc = _doc()
    doc["materials"]["wall"]["type"] = "plastic"
    with pytest.raises(SceneError, match=r"materials\.wall\.type: unknown material type "
                                         r"'plastic'"):
        load_scene(_write(tmp_path, doc))


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["camera"].update(fov=180), r"camera\.fov"),
    (lambda d: d["camera"].update(width=0), r"camera\.width"),
    (lambda d: d["camera"].update(look_at=d["camera"]["position"]), r"camera\.look_at"),
    (lambda d: d["camera"].update(up=[0, 0, -1]), r"camera\.up"),
    (lambda d: d["render"].update(kmax=0), r"render\.kmax: must be at least 1"),
    (lambda d: d["materials"]["wall"].update(albedo=1.5), r"materials\.wall\.albedo"),
    (lambda d: d["shapes"][0].update(emission=[-1, 0, 0]), r"shapes\[0\]\.emission"),
    (lambda d: d["shapes"][0].update(faces=[[0, 1, 99]]), r"shapes\[0\]\.faces"),
    (lambda d: d["shapes"][0].update(colour="red"), r"shapes\[0\]: unknown key\(s\) 'colour'"),
    (lambda d: d["shapes"].append({"type": "cone", "material": "wall"}), r"shapes\[1\]\.type"),
    (lambda d: d["shapes"].append({"type": "sphere", "center": [0, 0], "radius": 1,
                                   "material": "wall"}), r"shapes\[1\]\.center"),
    (lambda d: d.update(version=2), r"version"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_bad_fields(tmp_path, edit, field):
    doc = _doc()
    edit(doc)
    with pytest.raises(SceneError, match=rf"bad\.json: {field}"):
        load_scene(_write(tmp_path, doc))


def test_emission_only_on_diffuse_surfaces():
    with pytest.raises(SceneError, match=r"shapes\[0\]\.emission: only diffuse surfaces can emit"):
        Scene("e").add_material("m", "mirror").add_sphere((0, 0, 0), 1, "m", emission=1.0)


def test_malformed_json_and_missing_file(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{"camera": ')
    with pytest.raises(SceneError, match=r"broken\.json: not valid JSON"):
        load_scene(p)
    with pytest.raises(FileNotFoundError, match="nothere.json"):
        load_scene(tmp_path / "nothere.json")


def test_camera_pointing_nowhere():
    scene = (Scene("away").add_material("w", "diffuse")
             .add_quad((-1, 0, -1), (2, 0, 0), (0, 0, 2), "w", emission=1.0)
             .set_camera((0, 1, 0), (0, 2, 0), up=(0, 0, 1)))
    with pytest.raises(SceneError, match=r"camera: the camera .* points at nothing"):
        bdpt.render(scene, spp=1)


def test_camera_inside_geometry():
    scene = (Scene("inside").add_material("w", "diffuse")
             .add_box((-1, -1, -1), (1, 1, 1), "w", emission=1.0)   # outward normals: a solid
             .set_camera((0, 0, 0), (0, 0, -1)))
    with pytest.raises(SceneError, match=r"camera: .* is inside shapes\[0\], a closed shape"):
        bdpt.render(scene, spp=1)
    solid_ball = (Scene("ball").add_material("w", "diffuse")
                  .add_sphere((0, 0, 0), 1, "w", emission=1.0)
                  .set_camera((0, 0, 0), (0, 0, -1)))
    with pytest.raises(SceneError, match="is inside shapes"):
        bdpt.render(solid_ball, spp=1)
    # the same box as a room (inward normals) renders
    bdpt.render(Scene("room").add_material("w", "diffuse")
                .add_box((-1, -1, -1), (1, 1, 1), "w", emission=1.0, inward=True)
                .set_camera((0, 0, 0), (0, 0, -1), width=2, height=2), spp=1)


@pytest.mark.parametrize("kw, message", [
    ({"spp": 0}, "spp must be at least 1; got 0"),
    ({"kmax": 0}, "kmax must be at least 1; got 0"),
    ({"width": 0}, "width must be at least 1; got 0"),
    ({"sampler": "sobol2"}, "'sobol2' is not a valid sampler name"),
    ({"heuristic": "max"}, "'max' is not a valid heuristic"),
    ({"strategies": [(0, 1)]}, r"strategy \(s, t\) = \(0, 1\) does not exist"),
    ({"sampler": "rqmc-cp", "m": 3, "spp": 8}, "m must divide spp"),
])
def test_bad_render_arguments(kw, message):
    with pytest.raises(ValueError, match=message):
        bdpt.render("furnace", width=kw.pop("width", 4), height=4, **{"spp": 2, **kw})


def test_bad_argument_types():
    with pytest.raises(TypeError, match="spp must be an integer"):
        bdpt.render("furnace", spp=2.0)
    with pytest.raises(TypeError, match="scene must be a bdpt.Scene"):
        bdpt.render(42)
    with pytest.raises(ValueError, match="neither a scene file nor a built-in scene"):
        bdpt.render("no_such_scene")


@pytest.mark.parametrize("content", [b"ply\n", b"ply\nformat ascii 1.0\nelement vertex 3\n",
                                     bytes(range(256))])
def test_a_malformed_mesh_file_is_named_and_said_to_be_invalid(tmp_path, content):
    (tmp_path / "m.ply").write_bytes(content)
    scene = Scene("m").add_material("white", "diffuse")
    with pytest.raises(SceneError, match=r"m\.ply' is not a valid PLY file"):
        scene.add_mesh(tmp_path / "m.ply", "white")

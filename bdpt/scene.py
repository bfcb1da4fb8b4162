"""Scenes: a JSON file format and a Python builder that writes the same format.

The user guide's "Scene files" page has a complete example to copy (a room, a mesh from
an OBJ file, spheres, an area light, every material). A scene file is one JSON object::

    {
      "format": "bdpt-scene", "version": 1, "name": "glass_sphere",
      "camera": {"position": [0, 1, 3.4], "look_at": [0, 1, 0], "up": [0, 1, 0],
                 "fov": 40.0, "width": 128, "height": 128},
      "render": {"kmax": 6, "light_tracing": true},
      "materials": {
        "white": {"type": "diffuse", "albedo": [0.73, 0.73, 0.73]},
        "chrome": {"type": "mirror", "reflectance": [0.9, 0.9, 0.9]},
        "glass": {"type": "dielectric", "ior": 1.5}
      },
      "shapes": [
        {"type": "mesh", "file": "meshes/bunny.ply", "material": "white",
         "transform": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
         "flip_normals": false},
        {"type": "triangles", "vertices": [[0, 2, 0], [1, 2, 0], [1, 2, 1]],
         "faces": [[0, 1, 2]], "material": "white", "emission": [10, 10, 10]},
        {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "material": "glass",
         "inward": false}
      ]
    }

Fields
------
camera
    A pinhole: ``position``, ``look_at``, ``up`` (a hint, made orthogonal), ``fov`` (the
    vertical field of view in degrees, in (0, 180)), ``width`` and ``height`` (pixels).
render
    Defaults for :func:`bdpt.render`: ``kmax`` (the maximum path length in edges, >= 1;
    a path x0 x1 ... xk has length k) and ``light_tracing`` (use the t = 1 strategies).
materials
    Named materials: ``diffuse`` (``albedo``, rgb or grey, in [0, 1]), ``mirror``
    (``reflectance`` in [0, 1]) and ``dielectric`` (``ior`` > 0, the index of refraction
    of the side opposite the surface normal: give glass outward normals).
shapes
    ``mesh`` (a file read by trimesh: OBJ, PLY, GLB, STL, OFF...; a relative path is
    relative to the scene file; optional 4x4 ``transform`` applied to the vertices and
    ``flip_normals``), ``triangles`` (inline ``vertices`` and ``faces``; the normal is
    (v1 - v0) x (v2 - v0)), ``sphere`` (``center``, ``radius``; ``inward`` turns its
    normals, and so its emission, inside). Any shape may have ``emission`` (rgb or grey
    radiance >= 0, emitted on the side the normal points to) if its material is diffuse:
    that makes it a diffuse area light.

Errors name the file and the field: ``room.json: shapes[2].material: unknown material
'glas'; the materials are 'white', 'glass'``.
"""

from __future__ import annotations

import copy
import json
import math
import numbers
import os
from pathlib import Path

import numpy as np

from lowdisc.files import write_text

from .bsdf import MATERIAL_TYPES

__all__ = ["FORMAT", "VERSION", "Scene", "SceneError", "load_scene"]

FORMAT = "bdpt-scene"
VERSION = 1

_SHAPE_TYPES = ("mesh", "triangles", "sphere")
_MATERIAL_PARAMS = {"diffuse": ("albedo",), "mirror": ("reflectance",), "dielectric": ("ior",)}


class SceneError(ValueError):
    """An invalid scene; the message names the file (or builder) and the field."""


def _fail(source, field, problem):
    raise SceneError(f"{source}: {field}: {problem}")


def _is_real(x):
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _vec3(value, source, field):
    if _is_real(value) or not hasattr(value, "__len__") or len(value) != 3 \
            or not all(_is_real(v) for v in value):
        _fail(source, field, f"must be a list of 3 numbers; got {value!r}")
    out = [float(v) for v in value]
    if not all(math.isfinite(v) for v in out):
        _fail(source, field, f"must be finite; got {value!r}")
    return out


def _rgb(value, source, field, *, maximum=None):
    if _is_real(value):
        value = [value] * 3
    out = _vec3(value, source, field)
    if min(out) < 0 or (maximum is not None and max(out) > maximum):
        bound = f"[0, {maximum}]" if maximum is not None else ">= 0"
        _fail(source, field, f"must lie in {bound}; got {value!r}")
    return out


def _as_list(value):
    """An array argument as the plain lists of a scene document (validated later)."""
    return value.tolist() if isinstance(value, np.ndarray) else value


def _int(value, source, field, minimum):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        _fail(source, field, f"must be an integer; got {value!r}")
    if value < minimum:
        _fail(source, field, f"must be at least {minimum}; got {value}")
    return int(value)


def _number(value, source, field, *, lo=None, hi=None):
    if not _is_real(value) or not math.isfinite(float(value)):
        _fail(source, field, f"must be a finite number; got {value!r}")
    value = float(value)
    if (lo is not None and value <= lo) or (hi is not None and value >= hi):
        rng = f"in ({lo}, {hi})" if hi is not None else f"> {lo}"
        _fail(source, field, f"must be {rng}; got {value}")
    return value


def _bool(value, source, field):
    if not isinstance(value, (bool, np.bool_)):
        _fail(source, field, f"must be true or false; got {value!r}")
    return bool(value)


def _keys(entry, allowed, source, field):
    if not isinstance(entry, dict):
        _fail(source, field, f"must be an object; got {type(entry).__name__}")
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        _fail(source, field, f"unknown key(s) {', '.join(map(repr, unknown))}; allowed: "
                             f"{', '.join(map(repr, allowed))}")


def _read_mesh(path: Path, source, field):
    """Vertices (V, 3) and faces (F, 3) of a mesh file, or a SceneError naming it."""
    import trimesh

    if not path.is_file():
        _fail(source, field, f"mesh file '{path}' does not exist")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
    except OSError as exc:
        _fail(source, field, f"cannot read mesh file '{path}': {exc.strerror or exc}")
    except Exception as exc:  # trimesh raises many types for malformed files
        kind = path.suffix.lstrip(".").upper() or "mesh"
        _fail(source, field, f"mesh file '{path}' is not a valid {kind} file: trimesh could "
                             f"not parse it ({type(exc).__name__}: {exc})")
    if faces.ndim != 2 or faces.shape[0] == 0 or faces.shape[1] != 3:
        _fail(source, field, f"mesh file '{path}' holds no triangles (is it a mesh file?)")
    if faces.min() < 0 or faces.max() >= len(vertices):  # trimesh's PLY reader passes them
        _fail(source, field, f"mesh file '{path}' has face indices in [{faces.min()}, "
                             f"{faces.max()}], outside its {len(vertices)} vertices")
    if not np.all(np.isfinite(vertices)):
        _fail(source, field, f"mesh file '{path}' has non-finite vertex coordinates")
    return vertices, faces


class Scene:
    """A scene under construction, or loaded from a file (see the module docstring).

    The builder methods validate their arguments at once and return the scene, so calls
    chain. :meth:`save` writes the scene format; :func:`load_scene` reads it back into an
    equal scene.

    Examples
    --------
    >>> import bdpt
    >>> scene = (bdpt.Scene("demo")
    ...          .add_material("white", "diffuse", albedo=0.5)
    ...          .add_box((-1, -1, -1), (1, 1, 1), "white", emission=1.0, inward=True)
    ...          .set_camera((0, 0, 0), (0, 0, -1), fov=60, width=8, height=8)
    ...          .set_render(kmax=3))
    >>> scene.render_settings
    {'kmax': 3, 'light_tracing': True}
    >>> len(scene.shapes[0]["faces"])
    12
    """

    def __init__(self, name: str = "untitled", *, source: str | None = None,
                 base_dir: str | os.PathLike | None = None) -> None:
        if not isinstance(name, str) or not name:
            raise TypeError(f"name must be a non-empty string; got {name!r}")
        self._doc = {
            "format": FORMAT, "version": VERSION, "name": name,
            "camera": None,
            "render": {"kmax": 5, "light_tracing": True},
            "materials": {},
            "shapes": [],
        }
        self._source = source or f"<scene {name!r}>"
        self._base = Path(base_dir) if base_dir is not None else Path.cwd()
        self._mesh_cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        # shape index -> (its entry, mesh_arrays of it): entries are only ever appended,
        # and never change once added
        self._arrays_cache: dict[int, tuple[dict, np.ndarray, np.ndarray]] = {}

    # ---- views --------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._doc["name"]

    @property
    def source(self) -> str:
        """Where the scene came from (a file path or the builder), as errors name it."""
        return self._source

    @property
    def camera(self) -> dict | None:
        return copy.deepcopy(self._doc["camera"])

    @property
    def render_settings(self) -> dict:
        return dict(self._doc["render"])

    @property
    def materials(self) -> dict:
        return copy.deepcopy(self._doc["materials"])

    @property
    def shapes(self) -> list:
        return copy.deepcopy(self._doc["shapes"])

    def to_dict(self) -> dict:
        """The scene document (a deep copy), as :meth:`save` writes it."""
        return copy.deepcopy(self._doc)

    def __eq__(self, other) -> bool:
        return isinstance(other, Scene) and self._resolved_doc() == other._resolved_doc()

    def __repr__(self) -> str:
        return (f"Scene({self.name!r}, shapes={len(self._doc['shapes'])}, "
                f"materials={len(self._doc['materials'])})")

    # ---- builder ------------------------------------------------------------------------
    def set_camera(self, position, look_at, *, up=(0.0, 1.0, 0.0), fov: float = 40.0,
                   width: int = 64, height: int = 64) -> Scene:
        """Place the pinhole camera (``fov`` is the vertical field of view in degrees)."""
        cam = {"position": list(position) if hasattr(position, "__len__") else position,
               "look_at": list(look_at) if hasattr(look_at, "__len__") else look_at,
               "up": list(up) if hasattr(up, "__len__") else up,
               "fov": fov, "width": width, "height": height}
        self._doc["camera"] = self._check_camera(cam, "camera")
        return self

    def set_render(self, *, kmax: int | None = None, light_tracing: bool | None = None) -> Scene:
        """Set the scene's default maximum path length and use of light tracing."""
        r = dict(self._doc["render"])
        if kmax is not None:
            r["kmax"] = kmax
        if light_tracing is not None:
            r["light_tracing"] = light_tracing
        self._doc["render"] = self._check_render(r, "render")
        return self

    def add_material(self, name: str, type: str, **params) -> Scene:
        """Define material ``name``: ``"diffuse"`` (albedo), ``"mirror"`` (reflectance) or
        ``"dielectric"`` (ior)."""
        if not isinstance(name, str) or not name:
            _fail(self._source, "materials", f"a material name must be a non-empty string; "
                                             f"got {name!r}")
        entry = {"type": type, **params}
        self._doc["materials"][name] = self._check_material(entry, f"materials.{name}")
        return self

    def add_mesh(self, file, material: str, *, emission=None, transform=None,
                 flip_normals: bool = False) -> Scene:
        """Add the triangles of a mesh file (read now with trimesh, to fail early)."""
        entry = {"type": "mesh",
                 "file": os.fspath(file) if isinstance(file, (str, os.PathLike)) else file,
                 "material": material, "flip_normals": flip_normals}
        if transform is not None:
            entry["transform"] = _as_list(transform)
        return self._add_shape(entry, emission)

    def add_triangles(self, vertices, faces, material: str, *, emission=None) -> Scene:
        """Add inline triangles; each face's normal is (v1 - v0) x (v2 - v0)."""
        entry = {"type": "triangles", "vertices": _as_list(vertices),
                 "faces": _as_list(faces), "material": material}
        return self._add_shape(entry, emission)

    def add_quad(self, origin, edge1, edge2, material: str, *, emission=None) -> Scene:
        """Add the parallelogram origin + a edge1 + b edge2, a, b in [0, 1], as two
        triangles with normal along edge1 x edge2."""
        field = f"shapes[{len(self._doc['shapes'])}]"
        o, e1, e2 = (np.array(_vec3(v, self._source, f"{field}.{k}")) for v, k in
                     ((origin, "origin"), (edge1, "edge1"), (edge2, "edge2")))
        vertices = [o, o + e1, o + e1 + e2, o + e2]
        return self.add_triangles(vertices, [[0, 1, 2], [0, 2, 3]], material,
                                  emission=emission)

    def add_box(self, lo, hi, material: str, *, emission=None, inward: bool = False) -> Scene:
        """Add the axis-aligned box [lo, hi] (12 triangles); ``inward`` turns its normals
        inside, as for a room or a furnace."""
        field = f"shapes[{len(self._doc['shapes'])}]"
        lo = np.array(_vec3(lo, self._source, f"{field}.lo"))
        hi = np.array(_vec3(hi, self._source, f"{field}.hi"))
        _bool(inward, self._source, f"{field}.inward")
        corners = np.array([[lo[0] if i & 1 == 0 else hi[0], lo[1] if i & 2 == 0 else hi[1],
                             lo[2] if i & 4 == 0 else hi[2]] for i in range(8)])
        # outward-facing faces, two triangles each: -x, +x, -y, +y, -z, +z
        faces = [[0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5], [0, 1, 5], [0, 5, 4],
                 [2, 6, 7], [2, 7, 3], [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6]]
        if inward:
            faces = [[a, c, b] for a, b, c in faces]
        return self.add_triangles(corners, faces, material, emission=emission)

    def add_sphere(self, center, radius: float, material: str, *, emission=None,
                   inward: bool = False) -> Scene:
        """Add an analytic sphere (intersected exactly, not tessellated)."""
        entry = {"type": "sphere",
                 "center": list(center) if hasattr(center, "__len__") else center,
                 "radius": radius, "material": material, "inward": inward}
        return self._add_shape(entry, emission)

    def _add_shape(self, entry, emission):
        if emission is not None:
            entry["emission"] = (list(emission) if hasattr(emission, "__len__")
                                 else emission)
        field = f"shapes[{len(self._doc['shapes'])}]"
        entry = self._check_shape(entry, field)
        self._check_shape_material(entry, field)
        self._doc["shapes"].append(entry)
        return self

    # ---- validation ---------------------------------------------------------------------
    def _check_camera(self, cam, field):
        s = self._source
        _keys(cam, ("position", "look_at", "up", "fov", "width", "height"), s, field)
        for k in ("position", "look_at"):
            if k not in cam:
                _fail(s, field, f"missing {k!r}")
        out = {"position": _vec3(cam["position"], s, f"{field}.position"),
               "look_at": _vec3(cam["look_at"], s, f"{field}.look_at"),
               "up": _vec3(cam.get("up", [0.0, 1.0, 0.0]), s, f"{field}.up"),
               "fov": _number(cam.get("fov", 40.0), s, f"{field}.fov", lo=0.0, hi=180.0),
               "width": _int(cam.get("width", 64), s, f"{field}.width", 1),
               "height": _int(cam.get("height", 64), s, f"{field}.height", 1)}
        fwd = np.subtract(out["look_at"], out["position"])
        if np.linalg.norm(fwd) == 0.0:
            _fail(s, f"{field}.look_at", "equals the camera position, so the camera points "
                                         "nowhere")
        fwd = fwd / np.linalg.norm(fwd)
        up = np.asarray(out["up"])
        if np.linalg.norm(up) == 0.0 or np.linalg.norm(np.cross(fwd, up / np.linalg.norm(up))) \
                < 1e-9:
            _fail(s, f"{field}.up", f"must not be zero or parallel to the view direction; "
                                    f"got {out['up']}")
        return out

    def _check_render(self, r, field):
        s = self._source
        _keys(r, ("kmax", "light_tracing"), s, field)
        return {"kmax": _int(r.get("kmax", 5), s, f"{field}.kmax", 1),
                "light_tracing": _bool(r.get("light_tracing", True), s,
                                       f"{field}.light_tracing")}

    def _check_material(self, m, field):
        s = self._source
        if not isinstance(m, dict) or "type" not in m:
            _fail(s, field, "must be an object with a 'type'")
        kind = m["type"]
        if kind not in MATERIAL_TYPES:
            shown = ", ".join(repr(t) for t in MATERIAL_TYPES)
            _fail(s, f"{field}.type", f"unknown material type {kind!r}; it must be one of "
                                      f"{shown}")
        _keys(m, ("type",) + _MATERIAL_PARAMS[kind], s, field)
        if kind == "diffuse":
            return {"type": kind, "albedo": _rgb(m.get("albedo", 0.8), s, f"{field}.albedo",
                                                 maximum=1.0)}
        if kind == "mirror":
            return {"type": kind, "reflectance": _rgb(m.get("reflectance", 1.0), s,
                                                      f"{field}.reflectance", maximum=1.0)}
        return {"type": kind, "ior": _number(m.get("ior", 1.5), s, f"{field}.ior", lo=0.0)}

    def _check_shape(self, e, field):
        s = self._source
        if not isinstance(e, dict) or "type" not in e:
            _fail(s, field, "must be an object with a 'type'")
        kind = e["type"]
        if kind not in _SHAPE_TYPES:
            shown = ", ".join(repr(t) for t in _SHAPE_TYPES)
            _fail(s, f"{field}.type", f"unknown shape type {kind!r}; it must be one of {shown}")
        if "material" not in e or not isinstance(e["material"], str):
            _fail(s, f"{field}.material", f"must name a material; got {e.get('material')!r}")
        out = {"type": kind}
        if kind == "mesh":
            _keys(e, ("type", "file", "material", "emission", "transform", "flip_normals"), s,
                  field)
            if not isinstance(e.get("file"), str) or not e["file"]:
                _fail(s, f"{field}.file", f"must be a file name; got {e.get('file')!r}")
            out["file"] = e["file"]
            self._mesh(e["file"], f"{field}.file")  # read now: fail at load, not at render
            if "transform" in e:
                t = np.asarray(e["transform"], dtype=object)
                if t.shape != (4, 4) or not all(_is_real(v) for v in t.ravel()) \
                        or not np.all(np.isfinite(t.astype(np.float64))):
                    _fail(s, f"{field}.transform", "must be a 4x4 matrix of finite numbers")
                m = t.astype(np.float64)
                if abs(np.linalg.det(m[:3, :3])) < 1e-300:
                    _fail(s, f"{field}.transform", "is singular")
                out["transform"] = m.tolist()
            out["flip_normals"] = _bool(e.get("flip_normals", False), s,
                                        f"{field}.flip_normals")
        elif kind == "triangles":
            _keys(e, ("type", "vertices", "faces", "material", "emission"), s, field)
            try:
                v = np.asarray(e.get("vertices"), dtype=np.float64)
            except (TypeError, ValueError):
                _fail(s, f"{field}.vertices", "must be a list of [x, y, z] numbers")
            if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
                _fail(s, f"{field}.vertices", f"must be at least three finite [x, y, z]; got "
                                              f"shape {v.shape}")
            try:
                f = np.asarray(e.get("faces"))
            except (TypeError, ValueError):
                _fail(s, f"{field}.faces", "must be a list of [i, j, k] integer vertex indices")
            if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1 \
                    or not np.issubdtype(f.dtype, np.integer):
                _fail(s, f"{field}.faces", f"must be a list of [i, j, k] integer vertex indices; "
                                           f"got shape {f.shape}, dtype {f.dtype}")
            if f.min() < 0 or f.max() >= v.shape[0]:
                _fail(s, f"{field}.faces", f"indices must lie in [0, {v.shape[0] - 1}]; got "
                                           f"[{f.min()}, {f.max()}]")
            out["vertices"] = v.tolist()
            out["faces"] = f.astype(np.int64).tolist()
        else:
            _keys(e, ("type", "center", "radius", "material", "emission", "inward"), s, field)
            out["center"] = _vec3(e.get("center"), s, f"{field}.center")
            out["radius"] = _number(e.get("radius"), s, f"{field}.radius", lo=0.0)
            out["inward"] = _bool(e.get("inward", False), s, f"{field}.inward")
        out["material"] = e["material"]
        if "emission" in e and e["emission"] is not None:
            out["emission"] = _rgb(e["emission"], s, f"{field}.emission")
        return out

    def _check_shape_material(self, e, field):
        s = self._source
        mats = self._doc["materials"]
        if e["material"] not in mats:
            shown = ", ".join(repr(m) for m in mats) or "none defined yet"
            _fail(s, f"{field}.material", f"unknown material {e['material']!r}; the materials "
                                          f"are {shown}")
        if "emission" in e and max(e["emission"]) > 0 \
                and mats[e["material"]]["type"] != "diffuse":
            _fail(s, f"{field}.emission", f"only diffuse surfaces can emit; material "
                                          f"{e['material']!r} is "
                                          f"{mats[e['material']]['type']!r}")

    def validate(self) -> Scene:
        """Check the whole scene (every field, mesh files readable, at least one light).

        Raises
        ------
        SceneError
            Naming the file and the field at fault.
        """
        s = self._source
        if self._doc["camera"] is None:
            _fail(s, "camera", "the scene has no camera; call set_camera(...) or add a "
                               "'camera' object")
        if not self._doc["shapes"]:
            _fail(s, "shapes", "the scene has no shapes")
        for i, e in enumerate(self._doc["shapes"]):
            self._check_shape_material(e, f"shapes[{i}]")
        if not any("emission" in e and max(e["emission"]) > 0 for e in self._doc["shapes"]):
            _fail(s, "shapes", "the scene has no light: give at least one shape a positive "
                               "'emission'")
        return self

    # ---- files --------------------------------------------------------------------------
    def _resolve(self, file: str) -> Path:
        p = Path(file)
        return p if p.is_absolute() else (self._base / p)

    def _mesh(self, file: str, field: str):
        path = self._resolve(file).resolve()
        key = str(path)
        if key not in self._mesh_cache:
            self._mesh_cache[key] = _read_mesh(path, self._source, field)
        return self._mesh_cache[key]

    def mesh_arrays(self, index: int):
        """Vertices and faces of ``shapes[index]`` (a mesh or triangles), transformed and
        flipped as the scene says; float64 (V, 3) and int64 (F, 3), read-only (they are
        kept for the next call)."""
        e = self._doc["shapes"][index]
        cached = self._arrays_cache.get(index)
        if cached is not None and cached[0] is e:
            return cached[1], cached[2]
        if e["type"] == "triangles":
            v, f = np.asarray(e["vertices"], np.float64), np.asarray(e["faces"], np.int64)
        elif e["type"] != "mesh":
            raise ValueError(f"shapes[{index}] is a {e['type']}, not a mesh")
        else:
            v, f = self._mesh(e["file"], f"shapes[{index}].file")
            if "transform" in e:
                m = np.asarray(e["transform"])
                v = v @ m[:3, :3].T + m[:3, 3]
                if np.linalg.det(m[:3, :3]) < 0:  # a mirroring transform turns the winding
                    f = f[:, ::-1]
            if e["flip_normals"]:
                f = f[:, ::-1]
        v, f = np.ascontiguousarray(v, np.float64), np.ascontiguousarray(f, np.int64)
        v.flags.writeable = f.flags.writeable = False
        self._arrays_cache[index] = (e, v, f)
        return v, f

    def _shape_entries(self) -> list:
        """The shape entries themselves, not copies (as :attr:`shapes` gives): for the
        package's own readers, which must not change them."""
        return self._doc["shapes"]

    def _resolved_doc(self):
        doc = copy.deepcopy(self._doc)
        for e in doc["shapes"]:
            if e["type"] == "mesh":
                e["file"] = str(self._resolve(e["file"]).resolve())
        return doc

    def save(self, path) -> Path:
        """Write the scene file (mesh paths are rewritten relative to its directory).

        Returns
        -------
        pathlib.Path
            The file written.
        """
        self.validate()
        path = Path(path)
        doc = self._resolved_doc()
        for e in doc["shapes"]:
            if e["type"] == "mesh":
                e["file"] = Path(os.path.relpath(e["file"], path.parent.resolve())).as_posix()
        return write_text(path, json.dumps(doc, indent=1) + "\n")

    @classmethod
    def from_dict(cls, doc: dict, *, source: str = "<dict>", base_dir=None) -> Scene:
        """Build and validate a scene from a document (as :meth:`to_dict` returns)."""
        if not isinstance(doc, dict):
            raise SceneError(f"{source}: the scene must be a JSON object; got "
                             f"{type(doc).__name__}")
        _keys(doc, ("format", "version", "name", "camera", "render", "materials", "shapes"),
              source, "(top level)")
        if doc.get("format", FORMAT) != FORMAT:
            _fail(source, "format", f"must be {FORMAT!r}; got {doc.get('format')!r}")
        if doc.get("version", VERSION) != VERSION:
            _fail(source, "version", f"this reader understands version {VERSION}; got "
                                     f"{doc.get('version')!r}")
        name = doc.get("name", "untitled")
        if not isinstance(name, str) or not name:
            _fail(source, "name", f"must be a non-empty string; got {name!r}")
        scene = cls(name, source=source, base_dir=base_dir)
        if "camera" not in doc:
            _fail(source, "camera", "missing: the scene needs a camera")
        scene._doc["camera"] = scene._check_camera(doc["camera"], "camera")
        scene._doc["render"] = scene._check_render(doc.get("render", {}), "render")
        mats = doc.get("materials", {})
        if not isinstance(mats, dict):
            _fail(source, "materials", "must be an object mapping names to materials")
        for k, m in mats.items():
            scene._doc["materials"][k] = scene._check_material(m, f"materials.{k}")
        shapes = doc.get("shapes", [])
        if not isinstance(shapes, list):
            _fail(source, "shapes", "must be a list of shapes")
        for i, e in enumerate(shapes):
            scene._doc["shapes"].append(scene._check_shape(e, f"shapes[{i}]"))
        return scene.validate()


def load_scene(path) -> Scene:
    """Read a scene file (see :mod:`bdpt.scene` for the format).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    SceneError
        For malformed JSON or any invalid field, naming the file and the field.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"scene file '{path}' does not exist")
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise SceneError(f"{path}: not valid JSON: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"{path}: not a text file: {exc}") from None
    except RecursionError:
        raise SceneError(f"{path}: not a scene: its JSON is nested too deeply") from None
    return Scene.from_dict(doc, source=str(path), base_dir=path.parent)

"""Hardening of bdpt's public surface: ``render``, the ``Scene`` builder, scene documents
and files, ``save_image``/``load_image`` and the command line, called with arbitrary
arguments (wrong types, negative, zero, huge, NaN, bools for integers, unknown names).

Every call either succeeds with a correct result or raises a ValueError or TypeError
(SceneError for scenes, FileNotFoundError for a missing file) whose message names the
argument or the file and field at fault — never another exception, a hang, or an attempt
to allocate what does not fit. As in tests/test_hardening.py the library believes 1 GiB is
available and the address space is capped a few GiB above the process's, so a request
that escapes the size checks fails here as a MemoryError instead of exhausting the
machine. Almost every example fails in validation, before any render.
"""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest
import trimesh
from hardening_support import (
    assert_clean_exit,
    bounded_memory,  # noqa: F401  (an autouse fixture)
    guarded,
    run_command_line,
)
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import bdpt
import lowdisc
import lowdisc._validate as validate
from bdpt import Scene, SceneError, load_scene
from bdpt.cli import main


def call(fn, *args, errors=(ValueError, TypeError), **kwargs):
    """``(result, None)`` or ``(None, exception)`` for an exception of ``errors`` with a
    message; any other exception or a hang propagates."""
    try:
        with guarded():
            return fn(*args, **kwargs), None
    except errors as exc:
        assert str(exc).strip(), f"{type(exc).__name__} raised without a message"
        return None, exc


# --- arbitrary values -----------------------------------------------------------------------

class _Opaque:
    def __repr__(self):
        return "<an object>"


NAN, INF = float("nan"), float("inf")
_JUNK_SCALARS = [-1, 0, -2**63, 2**31, 2**31 - 1, 2**53 + 1, 2**62, 2**63, 2**64, 10**30,
                 -10**30, True, False, np.int64(-7), np.uint64(2**64 - 1), np.float64(3.0),
                 2.0, 2.5, -0.0, 1e308, -1e308, NAN, INF, -INF, 1j, "3", "", "furnace", b"x",
                 None, [], {}, (), _Opaque(), len, 1e-300]
_JUNK_ARRAYS = [lambda: np.zeros(0), lambda: np.zeros(3), lambda: np.full(3, NAN),
                lambda: np.ones((3, 2)), lambda: np.ones((4, 4)), lambda: np.array([1j, 0, 0]),
                lambda: [1, 2], lambda: [1, 2, 3, 4], lambda: [[0, 1], [2]],
                lambda: ["a", "b", "c"], lambda: [True, False, True], lambda: [None] * 3,
                lambda: np.array([None, 1, 2], dtype=object), lambda: [-1, -1, -1],
                lambda: [INF, 0, 0], lambda: [2**70, 0, 0]]

JUNK = st.one_of(st.sampled_from(_JUNK_SCALARS),
                 st.sampled_from(_JUNK_ARRAYS).map(lambda make: make()),
                 st.floats(), st.text(max_size=4))


def _not_between(lo, hi):
    """Junk without the integers in [lo, hi]: those are legal requests for a long
    computation (a render of 2**31 - 1 samples per pixel), not bad input."""
    def ok(v):
        return not (isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
                    and lo <= int(v) <= hi)
    return JUNK.filter(ok)


OMIT = object()


@st.composite
def argument(draw, valid, junk=JUNK):
    """``(value, is_junk)``: left out, a valid value, or (a quarter of the time) junk."""
    kind = draw(st.sampled_from(["omit", "valid", "valid", "junk"]))
    if kind == "omit":
        return OMIT, False
    if kind == "valid":
        return draw(valid), False
    return draw(junk), True


def _draw_kwargs(data, specs):
    kwargs, junk = {}, []
    for name, (valid, bad) in specs.items():
        v, is_junk = data.draw(argument(valid, bad), label=name)
        if v is not OMIT:
            kwargs[name] = v
            if is_junk:
                junk.append(name)
    return kwargs, junk


def _names_one_of(exc, names):
    msg = str(exc)
    assert any(n in msg for n in names), f"{msg!r} names none of {names}"


_FAST = dict(deadline=None, derandomize=True,
             suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                    HealthCheck.filter_too_much,
                                    HealthCheck.function_scoped_fixture])


# --- bdpt.render ----------------------------------------------------------------------------

FURNACE = bdpt.scenes.get("furnace")
_SCENE_SIZE = (FURNACE.camera["height"], FURNACE.camera["width"])
# strategies of length 1 exist for every kmax; (0, 2) never needs light tracing
_VALID_STRATEGIES = st.sampled_from([None, [(0, 2)], [(0, 2), (1, 1)], np.array([[0, 2]])])

RENDER_ARGS = {
    "sampler": (st.sampled_from(lowdisc.samplers.NAMES), JUNK),
    "spp": (st.integers(1, 2), _not_between(3, 2**31 - 1)),
    "seed": (st.one_of(st.none(), st.integers(0, 2**64 - 1)), JUNK),
    # a junk width or height may still be legal (1); a moderate one (5 .. 2**20) is a
    # legal, slow render, and larger ones must fail in the memory check
    "width": (st.integers(1, 4), _not_between(5, 2**20)),
    "height": (st.integers(1, 4), _not_between(5, 2**20)),
    "kmax": (st.integers(1, 3), _not_between(4, 2**12)),
    "light_tracing": (st.booleans(), JUNK),
    "heuristic": (st.sampled_from(["balance", "power", "none"]), JUNK),
    "strategies": (_VALID_STRATEGIES, JUNK),
    "threads": (st.integers(1, 2), _not_between(3, 2**20)),
    "batch_size": (st.integers(1, 64), JUNK),
    "progress": (st.just(False), JUNK),
}
# sampler parameters are only ever junk here: a name that takes none, a bad value, or an
# unknown key
_SAMPLER_PARAMS = st.one_of(st.just({}), st.builds(lambda k, v: {k: v},
                                                    st.sampled_from(["m", "basis", "depth"]),
                                                    JUNK))


def _check_render(result, kwargs):
    h = kwargs.get("height", _SCENE_SIZE[0])
    w = kwargs.get("width", _SCENE_SIZE[1])
    assert isinstance(result, bdpt.RenderResult)
    assert result.image.shape == (h, w, 3) and result.image.dtype == np.float64
    assert np.all(np.isfinite(result.image)) and np.all(result.image >= 0)
    assert result.spp_done == result.spp and not result.interrupted


@settings(max_examples=100, **_FAST)
@given(st.data())
def test_render_with_arbitrary_arguments(data):
    """Valid arguments render a finite, non-negative image; with junk among them the
    render succeeds (the junk happened to be legal) or the error names a junk argument."""
    kwargs, junk = _draw_kwargs(data, RENDER_ARGS)
    params = data.draw(_SAMPLER_PARAMS, label="sampler_params")
    kwargs.update(params)
    junk += list(params)
    result, exc = call(bdpt.render, FURNACE, **kwargs)
    if exc is not None:
        assert junk, f"valid arguments {kwargs} were refused: {exc}"
        _names_one_of(exc, junk)
    else:
        _check_render(result, kwargs)


# Regressions: each failed with another exception or an unclear message.
@pytest.mark.parametrize("kwargs, name, error", [
    # numpy MemoryError from allocating the film (89 GiB), not a clear size error
    (dict(width=10**9), "width", ValueError),
    (dict(width=10**5, height=10**5), "width", ValueError),
    # MemoryError from the (kmax + 2)**2 strategy table, before any size check
    (dict(kmax=10**6), "kmax", ValueError),
    # OverflowError from int(inf)
    (dict(strategies=[(INF, 1)]), "strategies", TypeError),
    # silently truncated to (0, 2)
    (dict(strategies=[(0.5, 2.7)]), "strategies", TypeError),
    # "'int' object is not iterable" / "zero-size array to reduction operation maximum"
    (dict(strategies=5), "strategies", TypeError),
    (dict(strategies=[]), "strategies", ValueError),
    (dict(strategies={}), "strategies", TypeError),
    (dict(strategies=[(1, 1)], light_tracing=False), "strategies", ValueError),
    # accepted silently
    (dict(progress="no"), "progress", TypeError),
    (dict(heuristic=np.array(["balance", "power"])), "heuristic", ValueError),
], ids=lambda x: "" if isinstance(x, dict) else str(x))
def test_render_refuses(kwargs, name, error):
    kwargs = {"width": 4, "height": 4, "spp": 1, **kwargs}
    _, exc = call(bdpt.render, FURNACE, **kwargs)
    assert isinstance(exc, error), exc
    assert name in str(exc)


def test_render_refuses_a_scene_too_large_for_memory():
    # the camera's own size comes from the scene document, not from the arguments
    scene = Scene.from_dict({**FURNACE.to_dict(),
                             "camera": {**FURNACE.camera, "width": 10**7, "height": 10**7}})
    _, exc = call(bdpt.render, scene, spp=1)
    assert isinstance(exc, validate.OutputTooLargeError) and "width" in str(exc)


def test_render_with_a_built_sampler_and_bad_arguments():
    smp = lowdisc.samplers.get("mc", spp=2, seed=0)
    for kwargs, name in [(dict(spp=3), "spp"), (dict(spp="2"), "spp"), (dict(m=2), "sampler")]:
        _, exc = call(bdpt.render, FURNACE, sampler=smp, width=2, height=2, **kwargs)
        assert exc is not None and name in str(exc)
    result, _ = call(bdpt.render, FURNACE, sampler=smp, width=2, height=2, kmax=1)
    _check_render(result, dict(width=2, height=2))


@pytest.mark.parametrize("scene", [42, None, b"furnace", "", "no_such_scene", ".", [FURNACE]],
                         ids=repr)
def test_render_of_a_bad_scene_argument(scene):
    _, exc = call(bdpt.render, scene, spp=1)
    assert exc is not None and "scene" in str(exc)


@settings(max_examples=16, **_FAST)
@given(width=st.integers(1, 4), height=st.integers(1, 4), spp=st.integers(1, 2),
       kmax=st.integers(1, 3), sampler=st.sampled_from(lowdisc.samplers.NAMES),
       seed=st.integers(0, 2**32), light_tracing=st.booleans(),
       heuristic=st.sampled_from(["balance", "power"]))
def test_tiny_renders_succeed(width, height, spp, kmax, sampler, seed, light_tracing,
                              heuristic):
    kwargs = dict(width=width, height=height, spp=spp, kmax=kmax, sampler=sampler, seed=seed,
                  light_tracing=light_tracing, heuristic=heuristic, threads=2)
    result, exc = call(bdpt.render, "furnace", **kwargs)
    assert exc is None, exc
    _check_render(result, kwargs)
    assert result.invalid == 0


# --- the Scene builder ------------------------------------------------------------------------

VEC3 = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3)
RGB = st.one_of(st.floats(0, 1), st.tuples(*[st.floats(0, 1)] * 3))
EMISSION = st.one_of(st.none(), st.floats(0, 10), st.tuples(*[st.floats(0, 10)] * 3))


def _base():
    """A valid scene (camera, a diffuse 'white', a glass, a light) to add one thing to."""
    return (Scene("fuzz").add_material("white", "diffuse", albedo=0.5)
            .add_material("glass", "dielectric", ior=1.5)
            .add_quad((-1, 1, -1), (2, 0, 0), (0, 0, 2), "white", emission=1.0)
            .set_camera((0, 0, 3), (0, 0, 0)))


@pytest.fixture(scope="module")
def mesh_files(tmp_path_factory):
    """A good mesh, a garbage one, an empty one, one with face indices out of range, a
    directory and a path that does not exist."""
    d = tmp_path_factory.mktemp("meshes")
    trimesh.creation.box(extents=(0.5, 0.5, 0.5)).export(d / "box.ply")
    (d / "garbage.obj").write_bytes(bytes(range(256)) * 3)
    (d / "garbage.stl").write_bytes(b"solid \x00\xff" * 40)
    (d / "empty.ply").write_bytes(b"")
    (d / "bad_index.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 -5\n")
    (d / "dir.obj").mkdir()
    return {k: str(d / k) for k in ("box.ply", "garbage.obj", "garbage.stl", "empty.ply",
                                     "bad_index.ply", "dir.obj", "missing.obj")}


def _builder_calls(files):
    """name -> (method, positional (name, field, valid, junk), keyword (name, field,
    valid, junk)); ``field`` is where the scene's error message points."""
    mat = ("material", "material", st.just("white"),
           st.one_of(JUNK, st.sampled_from(["glass", "nope"])))
    emission = ("emission", "emission", EMISSION, JUNK)
    bad_files = st.sampled_from([files[k] for k in files if k != "box.ply"])
    return {
        "set_camera": ("set_camera",
                       [("position", "camera", st.just((0.0, 0.0, 3.0)), JUNK),
                        ("look_at", "camera", VEC3.filter(lambda v: abs(v[0]) + abs(v[2]) > .1),
                         JUNK)],
                       [("up", "camera.up", st.just((0.0, 1.0, 0.0)), JUNK),
                        ("fov", "camera.fov", st.floats(1, 179), JUNK),
                        ("width", "camera.width", st.integers(1, 8), JUNK),
                        ("height", "camera.height", st.integers(1, 8), JUNK)]),
        "set_render": ("set_render", [],
                       [("kmax", "render.kmax", st.integers(1, 8), JUNK),
                        ("light_tracing", "render.light_tracing", st.booleans(), JUNK)]),
        "add_sphere": ("add_sphere",
                       [("center", "center", VEC3, JUNK),
                        ("radius", "radius", st.floats(1e-3, 10), JUNK), mat],
                       [emission, ("inward", "inward", st.booleans(), JUNK)]),
        "add_triangles": ("add_triangles",
                          [("vertices", "vertices", st.just([[0, 0, 0], [1, 0, 0], [0, 1, 0]]),
                            JUNK),
                           ("faces", "faces", st.just([[0, 1, 2]]),
                            st.one_of(JUNK, st.sampled_from([[[0, 1, 3]], [[0, 1, -1]],
                                                             [[0, 1, 2.5]], [[0, 1]]]))),
                           mat],
                          [emission]),
        "add_quad": ("add_quad",
                     [("origin", "origin", VEC3, JUNK), ("edge1", "edge1", VEC3, JUNK),
                      ("edge2", "edge2", VEC3, JUNK), mat],
                     [emission]),
        "add_box": ("add_box",
                    [("lo", "lo", st.just((-1, -1, -1)), JUNK),
                     ("hi", "hi", st.just((1, 1, 1)), JUNK), mat],
                    [emission, ("inward", "inward", st.booleans(), JUNK)]),
        "add_mesh": ("add_mesh",
                     [("file", "file", st.just(files["box.ply"]), st.one_of(JUNK, bad_files)),
                      mat],
                     [emission,
                      ("transform", "transform", st.sampled_from([None, np.eye(4),
                                                                  np.diag([2.0, 1, 1, 1])]),
                       st.one_of(JUNK, st.sampled_from([np.zeros((4, 4)), np.eye(3),
                                                        np.full((4, 4), NAN),
                                                        np.eye(4) * 1j]))),
                      ("flip_normals", "flip_normals", st.booleans(), JUNK)]),
        "add_material": ("add_material",
                         [("name", "materials", st.just("m"), JUNK),
                          ("type", "type", st.just("diffuse"),
                           st.one_of(JUNK, st.sampled_from(["glass", "Diffuse"])))],
                         []),
    }


_MATERIAL_PARAMS = st.one_of(
    st.just({}), st.builds(lambda v: {"albedo": v}, st.one_of(RGB, JUNK)),
    st.builds(lambda v: {"ior": v}, JUNK), st.builds(lambda v: {"colour": v}, JUNK))


@pytest.mark.parametrize("method", sorted(_builder_calls(dict.fromkeys(
    ["box.ply", "garbage.obj", "garbage.stl", "empty.ply", "bad_index.ply", "dir.obj",
     "missing.obj"], ""))))
def test_builder_with_arbitrary_arguments(method, mesh_files):
    """A builder call returns the scene, which then saves and reads back equal, or raises
    a SceneError naming the builder and the field (TypeError only for a Python-level
    misuse the message names)."""
    name, positional, keywords = _builder_calls(mesh_files)[method]

    @settings(max_examples=30, **_FAST)
    @given(st.data())
    def fuzz(data):
        scene = _base()
        args, junk_fields = [], []
        for arg, fld, valid, bad in positional:
            v, is_junk = data.draw(argument(valid, bad).filter(lambda a: a[0] is not OMIT),
                                   label=arg)
            args.append(v)
            if is_junk:
                junk_fields.append(fld)
        kwargs = {}
        for arg, fld, valid, bad in keywords:
            v, is_junk = data.draw(argument(valid, bad), label=arg)
            if v is not OMIT:
                kwargs[arg] = v
                if is_junk:
                    junk_fields.append(fld)
        if method == "add_material":
            params = data.draw(_MATERIAL_PARAMS, label="params")
            kwargs.update(params)
            junk_fields += ["materials"] if params else []
        result, exc = call(getattr(scene, name), *args, errors=(SceneError, TypeError),
                           **kwargs)
        if exc is None:
            assert result is scene
            again = Scene.from_dict(scene.to_dict(), source="again")
            assert again == scene
            return
        assert junk_fields, f"valid arguments {args} {kwargs} were refused: {exc}"
        if isinstance(exc, SceneError):
            assert str(exc).startswith("<scene 'fuzz'>: "), exc
        _names_one_of(exc, junk_fields)

    fuzz()


# Regressions: each raised an IndexError, or a numpy error that named no field.
@pytest.mark.parametrize("build, field", [
    (lambda s: s.add_box((0, 0), (1, 1, 1), "white"), r"shapes\[1\]\.lo"),
    (lambda s: s.add_box(None, (1, 1, 1), "white"), r"shapes\[1\]\.lo"),
    (lambda s: s.add_box([[0, 0, 0]], (1, 1, 1), "white"), r"shapes\[1\]\.lo"),
    (lambda s: s.add_box((0, 0, 0, 0), (1, 1, 1, 1), "white"), r"shapes\[1\]\.lo"),
    (lambda s: s.add_quad("abc", (1, 0, 0), (0, 1, 0), "white"), r"shapes\[1\]\.origin"),
    (lambda s: s.add_quad((0, 0, 0), (1, 0), (0, 1, 0), "white"), r"shapes\[1\]\.edge1"),
    (lambda s: s.add_triangles("abc", [[0, 1, 2]], "white"), r"shapes\[1\]\.vertices"),
    (lambda s: s.add_triangles([[1j, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "white"),
     r"shapes\[1\]\.vertices"),
    (lambda s: s.add_triangles([[0, 0, 0], [1, 0], [0, 1, 0]], [[0, 1, 2]], "white"),
     r"shapes\[1\]\.vertices"),
    (lambda s: s.add_triangles([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1]],
                               "white"), r"shapes\[1\]\.faces"),
    (lambda s: s.add_mesh(None, "white"), r"shapes\[1\]\.file"),
    (lambda s: s.add_mesh(5, "white"), r"shapes\[1\]\.file"),
])
def test_builder_regressions(build, field):
    with pytest.raises(SceneError, match=r"^<scene 'fuzz'>: " + field):
        build(_base())


def test_mesh_transform_of_complex_numbers_is_not_cast(mesh_files):
    # was cast to real with a ComplexWarning, then refused as "singular"
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        with pytest.raises(SceneError, match=r"shapes\[1\]\.transform: must be a 4x4 matrix"):
            _base().add_mesh(mesh_files["box.ply"], "white", transform=np.eye(4) * 1j)


def test_mesh_with_face_indices_outside_its_vertices(mesh_files):
    # trimesh's PLY reader passes index -5 through: it used to reach the geometry arrays
    with pytest.raises(SceneError, match=r"shapes\[1\]\.file: .*bad_index\.ply.* face "
                                         r"indices"):
        _base().add_mesh(mesh_files["bad_index.ply"], "white")


# --- scene documents and files -------------------------------------------------------------

def _locations(doc, prefix=()):
    """Every (path of keys and indices) inside a scene document."""
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) \
        if isinstance(doc, list) else ()
    for k, v in items:
        out.append(prefix + (k,))
        out += _locations(v, prefix + (k,))
    return out


_DOCS = {name: bdpt.scenes.get(name).to_dict() for name in ("furnace", "glass_sphere")}
_JSON_JUNK = st.one_of(
    st.sampled_from([None, True, False, 0, -1, -0.5, 1e308, -1e308, NAN, INF, "", "x",
                     "diffuse", "mesh", [], [1, 2], [1, 2, 3, 4], [NAN, 0, 0], [-1, -1, -1],
                     [[0, 1, 2]], {}, {"type": "cone"}, {"type": "mesh", "file": "nope.obj",
                                                         "material": "wall"}, 2**70]),
    st.integers(), st.floats(), st.text(max_size=4))
MUTATION = st.sampled_from(["drop", "replace", "replace", "add_key", "append"])


@st.composite
def mutated_document(draw):
    name = draw(st.sampled_from(sorted(_DOCS)))
    doc = json.loads(json.dumps(_DOCS[name]))  # a deep copy in plain JSON types
    where = draw(st.sampled_from(_locations(doc)))
    parent = doc
    for k in where[:-1]:
        parent = parent[k]
    key = where[-1]
    kind = draw(MUTATION)
    value = draw(_JSON_JUNK)
    if kind == "drop":
        del parent[key]
    elif kind == "replace":
        parent[key] = value
    elif kind == "add_key":
        target = parent[key] if isinstance(parent[key], dict) else doc
        target[draw(st.sampled_from(["colour", "Type", "", "radius"]))] = value
    else:
        target = parent[key] if isinstance(parent[key], list) else doc["shapes"]
        target.append(value)
    return doc, where, kind


def _check_scene_error(exc, source, where):
    """``source: field: problem``, the field within the mutated section (or a shape
    referring to it, or the top level)."""
    msg = str(exc)
    assert msg.startswith(f"{source}: "), msg
    field = msg[len(source) + 2:].split(": ")[0]
    section = field.split(".")[0].split("[")[0]
    allowed = {str(where[0]), "shapes", "materials", "(top level)", "camera", "render"}
    assert section in allowed and field, msg


@settings(max_examples=120, **_FAST)
@given(mutated_document())
def test_mutated_scene_documents(mutant):
    doc, where, kind = mutant
    scene, exc = call(Scene.from_dict, doc, source="mutant.json", errors=(SceneError,))
    if exc is not None:
        _check_scene_error(exc, "mutant.json", where)
    else:
        assert Scene.from_dict(scene.to_dict()) == scene


@settings(max_examples=40, **_FAST)
@given(mutant=mutated_document())
def test_mutated_scene_files(tmp_path_factory, mutant):
    doc, where, kind = mutant
    path = tmp_path_factory.mktemp("scenes") / "mutant.json"
    path.write_text(json.dumps(doc))  # NaN and Infinity as Python's json writes them
    scene, exc = call(load_scene, path, errors=(SceneError,))
    if exc is not None:
        _check_scene_error(exc, str(path), where)
    else:
        assert load_scene(scene.save(path)) == scene


@settings(max_examples=40, **_FAST)
@given(content=st.one_of(st.binary(max_size=64), st.text(max_size=64).map(str.encode),
                         st.sampled_from([b"[" * 100_000, b"{" * 50_000, b"5", b"null",
                                          b'{"camera": ', b"\xef\xbb\xbf{}", b"[]",
                                          json.dumps(_DOCS["furnace"])[:-1].encode()])))
@example(content=b"[" * 100_000)  # was a RecursionError out of json.loads
def test_malformed_scene_files(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("scenes") / "broken.json"
    path.write_bytes(content)
    _, exc = call(load_scene, path, errors=(SceneError,))
    assert exc is not None and str(exc).startswith(f"{path}: ")


@pytest.mark.parametrize("which", ["garbage.obj", "garbage.stl", "empty.ply", "bad_index.ply",
                                   "dir.obj", "missing.obj"])
def test_scene_file_with_a_bad_mesh(tmp_path, mesh_files, which):
    doc = _DOCS["furnace"] | {"shapes": _DOCS["furnace"]["shapes"] + [
        {"type": "mesh", "file": mesh_files[which], "material": "wall"}]}
    path = tmp_path / "room.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=rf"room\.json: shapes\[1\]\.file: .*{which}"):
        load_scene(path)


def test_missing_scene_file_and_directory(tmp_path):
    for p in (tmp_path / "nothere.json", tmp_path):
        with pytest.raises(FileNotFoundError, match=str(p.name)):
            load_scene(p)


# --- images ------------------------------------------------------------------------------------

_IMAGES = st.one_of(
    st.sampled_from(_JUNK_SCALARS), st.sampled_from(_JUNK_ARRAYS).map(lambda make: make()),
    st.sampled_from([np.zeros((0, 0, 3)), np.zeros((2, 2)), np.zeros((2, 2, 4)),
                     np.zeros((1, 2, 2, 3)), np.full((2, 2, 3), NAN), np.full((2, 2, 3), INF),
                     np.ones((2, 2, 3), complex), np.full((2, 2, 3), "a"),
                     np.ones((2, 2, 3), bool), np.ones((2, 3, 3), np.float32),
                     np.arange(12).reshape(2, 2, 3), np.full((2, 2, 3), -1.0),
                     [[[1, 2, 3]], [[4, 5]]]]))
_EXTS = st.sampled_from([".npy", ".exr", ".png", ".tiff", "", ".EXR", ".npy.gz"])


@settings(max_examples=80, **_FAST)
@given(image=_IMAGES, ext=_EXTS,
       stderr=st.one_of(st.none(), st.none(), _IMAGES),
       exposure=st.one_of(st.just(0.0), st.floats(), st.sampled_from(["x", None, 1e308, True])),
       metadata=st.one_of(st.none(), st.sampled_from([5, "x", {"": 1}, {"type": 1},
                                                      {"a": 2**70}, {3: 1}, {"a": [1]},
                                                      {"bdpt_spp": 4}])))
@example(image=np.zeros((0, 0, 3)), ext=".exr", stderr=None, exposure=0.0, metadata=None)
@example(image=np.ones((2, 2, 3)), ext=".png", stderr=None, exposure=1e308, metadata=None)
@example(image=np.ones((2, 2, 3)), ext=".exr", stderr=None, exposure=0.0, metadata={"a": 2**70})
@example(image=np.ones((2, 2, 3)), ext=".exr", stderr=None, exposure=0.0, metadata=5)
@example(image=np.ones((2, 2, 3), complex), ext=".npy", stderr=None, exposure=0.0,
         metadata=None)
def test_save_image_with_arbitrary_arguments(tmp_path_factory, image, ext, stderr, exposure,
                                             metadata):
    """save_image writes a file that reads back as the image, or raises a clear error;
    the examples were a RuntimeError (empty EXR), an OverflowError (exposure), a
    SystemError and an AttributeError (metadata) and a silent complex-to-real cast."""
    path = tmp_path_factory.mktemp("img") / f"x{ext}"
    out, exc = call(bdpt.save_image, path, image, stderr=stderr, exposure=exposure,
                    metadata=metadata)
    if exc is not None:
        _names_one_of(exc, ["image", "stderr", "exposure", "metadata", "format"])
        return
    assert out == path and path.is_file()
    if ext in (".npy", ".exr", ".EXR"):
        img, se = bdpt.load_image(path)
        want = np.asarray(image, np.float64)
        if ext == ".npy":
            np.testing.assert_array_equal(img, want)
        else:  # float32 in the file
            np.testing.assert_array_equal(img, want.astype(np.float32))
            assert (se is None) == (stderr is None)


@pytest.mark.parametrize("path", [None, 5, b"x.npy", ["x.npy"]], ids=repr)
def test_image_paths_of_the_wrong_type(path):
    for fn, args in ((bdpt.save_image, (path, np.ones((1, 1, 3)))), (bdpt.load_image, (path,))):
        _, exc = call(fn, *args)
        assert isinstance(exc, TypeError) and "path" in str(exc)


def test_load_image_of_bad_files(tmp_path):
    np.save(tmp_path / "flat.npy", np.ones((3, 3)))
    np.save(tmp_path / "objects.npy", np.array([None, 1], dtype=object), allow_pickle=True)
    (tmp_path / "garbage.npy").write_bytes(os.urandom(64))
    (tmp_path / "garbage.exr").write_bytes(bytes(range(256)))
    (tmp_path / "empty.exr").write_bytes(b"")
    import OpenEXR

    with OpenEXR.File({"type": OpenEXR.scanlineimage},
                      {"Y": np.ones((2, 2), np.float32)}) as f:
        f.write(str(tmp_path / "grey.exr"))
    for name in ("flat.npy", "objects.npy", "garbage.npy", "garbage.exr", "empty.exr",
                 "grey.exr", "x.png"):
        (tmp_path / "x.png").touch()
        _, exc = call(bdpt.load_image, tmp_path / name)
        assert isinstance(exc, ValueError) and name in str(exc), (name, exc)
    for name in ("missing.npy", "missing.exr"):  # the EXR one was a RuntimeError
        with pytest.raises(FileNotFoundError, match=name):
            bdpt.load_image(tmp_path / name)


def test_unwritable_image_path_is_an_os_error(tmp_path):
    (tmp_path / "file.npy").touch()
    with pytest.raises(OSError):
        bdpt.save_image(tmp_path / "file.npy" / "x.npy", np.ones((1, 1, 3)))
    (tmp_path / "dir.exr").mkdir()
    with pytest.raises(OSError):  # was OpenEXR's RuntimeError
        bdpt.save_image(tmp_path / "dir.exr", np.ones((1, 1, 3)))


# --- the command line ---------------------------------------------------------------------------

_CLI_WORDS = ["render", "scenes", "furnace", "nowhere", "--sampler", "mc", "owen", "sobol",
              "--spp", "--width", "--height", "--kmax", "--seed", "--param", "-P", "m=2",
              "m=x", "m", "=1", "--light-tracing", "--no-light-tracing", "--heuristic",
              "balance", "none", "--threads", "--exposure", "--out", "-o", "x.npy", "x.tif",
              "sub/x.png", "x.npy/y.npy", "--stderr", "s.exr", "-q", "--quiet", "0", "1", "2",
              "-1", "nan", "inf", "1e9", str(2**31), str(2**40), "", "--", "-x", "ünï"]


@settings(max_examples=120, **_FAST)
@given(st.lists(st.one_of(st.sampled_from(_CLI_WORDS), st.text(max_size=5)), max_size=10))
@example(["render", "furnace", "-o", "x.npy", "--width", str(10**9), "-q"])  # MemoryError
@example(["render", "furnace", "-o", "x.npy/y.npy", "--spp", "1", "--width", "1",
          "--height", "1", "-q"])  # FileExistsError traceback after the render
@example(["render", "furnace", "-o", "x.png", "--exposure", "nan", "--spp", "1", "--width",
          "1", "--height", "1", "-q"])  # ValueError traceback after the render
def test_command_line_never_crashes(tmp_path_factory, argv):
    """Exit status 0, or 2 with a message and no traceback (argparse's usage errors are
    SystemExit(2), the render's are a returned 2)."""
    where = tmp_path_factory.mktemp("cli")
    (where / "x.npy").touch()
    # a valid render must stay tiny: small settings go first, where any given later win
    if "render" in argv:
        i = argv.index("render") + 1
        argv = argv[:i] + ["--spp", "1", "--width", "2", "--height", "2", "--kmax", "1",
                           "-q"] + argv[i:]

    def invoke():
        try:
            return call(main, argv, errors=())[0]
        except SystemExit as e:
            return e.code

    assert_clean_exit(*run_command_line(where, invoke))

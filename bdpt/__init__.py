"""bdpt: a compact bidirectional path tracer on Embree, fed by lowdisc samplers.

It renders scenes (:class:`Scene`, :func:`load_scene`, :mod:`bdpt.scenes`) by
bidirectional path tracing with every connection strategy and multiple importance
sampling (:func:`render`), drawing every random decision from a
:mod:`lowdisc.samplers` sampler through one dimension layout
(:mod:`bdpt.dimensions`), so a sampler's effect on a real light-transport integral can be
measured. The image is unbiased for every sampler whose points are uniform; with
replications the renderer also returns the per-pixel RQMC standard error.

Modules in the order data flows: :mod:`~bdpt.scene`, :mod:`~bdpt.camera`,
:mod:`~bdpt.bsdf`, :mod:`~bdpt.lights`, :mod:`~bdpt.film`, :mod:`~bdpt.dimensions`,
:mod:`~bdpt.geometry`, :mod:`~bdpt.subpaths`, :mod:`~bdpt.connect`, :mod:`~bdpt.render`,
:mod:`~bdpt.scenes`, :mod:`~bdpt.cli`.
"""


from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import TYPE_CHECKING

__version__ = "0.1.0"


def _missing(names) -> list[str]:
    """The modules of ``names`` an import would not find (``sys.modules[name] = None`` is
    how Python marks one as blocked)."""
    return [m for m in names
            if (m in sys.modules and sys.modules[m] is None) or (
                m not in sys.modules and importlib.util.find_spec(m) is None)]


# The renderer's dependencies are the ``render`` extra of the lowdisc distribution: say so
# at once, rather than with the first missing module's import error deep in a render.
if _absent := _missing(("embreex", "trimesh", "OpenEXR", "matplotlib", "tqdm")):
    raise ImportError(f"bdpt needs the renderer's dependencies ({', '.join(_absent)} "
                      f"missing); install them with: pip install 'lowdisc[render]'")

__all__ = ["RenderResult", "Scene", "SceneError", "load_image", "load_scene", "render",
           "save_image", "scenes"]

#: Where each public name lives. They load on first use (SPEC 1 lazy loading), so the
#: command line answers ``--help`` and handles signals before the renderer is imported.
_HOME = {"load_image": "film", "save_image": "film", "RenderResult": "render",
         "render": "render", "Scene": "scene", "SceneError": "scene", "load_scene": "scene"}
_SUBMODULES = ("scenes", "experiments")


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBMODULES})


class _Package(types.ModuleType):
    """bdpt's module type: ``bdpt.render`` stays the function when its module (which
    shares the name) is imported and bound to the package."""

    def __setattr__(self, name, value):
        if not (name in _HOME and isinstance(value, types.ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

if TYPE_CHECKING:  # what static tools (type checkers, the API docs) see
    from . import scenes
    from .film import load_image, save_image
    from .render import RenderResult, render
    from .scene import Scene, SceneError, load_scene

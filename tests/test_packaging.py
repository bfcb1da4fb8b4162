"""Packaging: the sampling library installs with numpy, scipy and numba alone, and the
renderer and the experiments say which extra they need when it is missing."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def metadata(tmp_path_factory):
    """The METADATA of a wheel built from a copy of the sources (pip, build isolation)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src)
    for package in ("lowdisc", "bdpt"):
        shutil.copytree(ROOT / package, src / package,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    dist = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist),
                    str(src)], check=True, capture_output=True)
    (wheel,) = dist.glob("lowdisc-*.whl")
    with zipfile.ZipFile(wheel) as z:
        name = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        return Parser().parsestr(z.read(name).decode())


def test_the_core_install_needs_numpy_scipy_and_numba_only(metadata):
    requires = metadata.get_all("Requires-Dist")
    core = sorted(r.split(">")[0].split("=")[0].strip() for r in requires if "extra ==" not in r)
    assert core == ["numba", "numpy", "scipy"]
    assert {"render", "experiments", "dev", "docs", "bench"} <= set(
        metadata.get_all("Provides-Extra"))


@pytest.mark.parametrize("blocked, module, extra", [
    ("embreex", "bdpt", "lowdisc[render]"),
    ("OpenEXR", "bdpt", "lowdisc[render]"),
    ("distributed", "bdpt.experiments", "lowdisc[experiments]"),
])
def test_a_missing_extra_is_named_in_one_line(blocked, module, extra):
    # sys.modules[name] = None is how Python blocks an import: as if it were not installed
    code = f"import sys; sys.modules[{blocked!r}] = None; import {module}"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError:") and blocked in last and f"'{extra}'" in last


def test_reproduce_without_the_experiments_extra_says_what_to_install():
    code = ("import sys; sys.modules['distributed'] = None\n"
            "from bdpt.cli import main; sys.exit(main(['reproduce', '--quick']))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "bdpt reproduce: error: bdpt.experiments needs Dask (distributed missing); install it "
        "with: pip install 'lowdisc[experiments]'"]

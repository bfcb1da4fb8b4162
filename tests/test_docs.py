"""The documentation site: it builds with --strict (so a broken reference fails), every
public name has an API entry, the pages' examples run, the command-line page covers every
option, and the gallery script works."""

from __future__ import annotations

import argparse
import doctest
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS))
import griffe_rst  # noqa: E402  (the docs' own griffe extension)
import hooks  # noqa: E402  (the docs' build hooks)

sys.path.remove(str(DOCS))


def _build(config: Path, out: Path) -> subprocess.CompletedProcess:
    """``mkdocs build --strict``, as ``make docs`` runs it. Not ``--quiet``: that hides the
    warnings from strict mode's count, and a broken reference would pass."""
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(out)],
        capture_output=True, text=True, cwd=config.parent, env=env)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    run = _build(ROOT / "mkdocs.yml", out)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "WARNING" not in run.stderr, run.stderr
    return out


def test_a_broken_reference_fails_the_build(tmp_path):
    """The build the site fixture runs fails on a reference to nothing (the project's own
    plugins: mkdocstrings resolving through autorefs)."""
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text(
        "# x\n\n::: lowdisc.files.write_text\n\nSee [nothing][lowdisc.no_such_name].\n")
    (tmp_path / "mkdocs.yml").write_text(
        "site_name: x\nplugins:\n  - autorefs\n  - mkdocstrings:\n      handlers:\n"
        f"        python:\n          paths: [{str(ROOT)!r}]\n")
    run = _build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert run.returncode != 0
    assert "lowdisc.no_such_name" in run.stderr


def _anchors(site: Path) -> set[str]:
    ids = set()
    for page in (site / "api").rglob("*.html"):
        ids.update(re.findall(r'id="([\w.]+)"', page.read_text()))
    return ids


def _public(module_name: str) -> list[tuple[str, object]]:
    module = importlib.import_module(module_name)
    return [(name, getattr(module, name)) for name in module.__all__]


@pytest.mark.parametrize("module", ["lowdisc", "lowdisc.samplers", "lowdisc.discrepancy",
                                    "lowdisc.testing", "lowdisc.files", "bdpt", "bdpt.scenes"])
def test_every_public_name_has_an_api_entry(site, module):
    ids = _anchors(site)
    missing = []
    for name, obj in _public(module):
        candidates = {f"{module}.{name}"}
        if hasattr(obj, "__module__") and hasattr(obj, "__qualname__"):
            candidates.add(f"{obj.__module__}.{obj.__qualname__}")
        if isinstance(obj, type(sys)):
            candidates.add(obj.__name__)
        if not (candidates & ids or any(i.endswith(f".{name}") for i in ids)):
            missing.append(name)
    assert not missing, f"{module}: no API entry for {missing}"


def test_pages_render_math_and_no_leftover_rst(site):
    for page in site.rglob("*.html"):
        text = page.read_text()
        for leftover in (":func:`", ":math:`", ":class:`", ":mod:`", ".. math::", "]_ ",
                         ".. [1]"):
            assert leftover not in text, (page.relative_to(site), leftover)
    theory = (site / "theory" / "randomization" / "index.html").read_text()
    assert theory.count("<math ") > 10 and 'display="block"' in theory


def test_math_is_mathml_built_in(site):
    # every formula converted when the site is built: no TeX left for a script to
    # typeset, and no page loads one (the site works offline)
    pages = list(site.rglob("*.html"))
    assert sum(p.read_text().count("<math ") for p in pages) > 100
    for page in pages:
        text = page.read_text()
        assert not re.search(r'class="arithmatex">\s*\\[(\[]', text), page.relative_to(site)
        assert "mathjax" not in text.lower(), page.relative_to(site)


def test_a_formula_that_cannot_be_converted_stops_the_build():
    page = SimpleNamespace(file=SimpleNamespace(src_path="theory/x.md"))  # what it reads
    ok = hooks.on_page_content('<p><span class="arithmatex">\\(a &lt; b_i\\)</span></p>', page,
                               {}, None)
    # the TeX was unescaped before conversion: "<" is an operator, not the text "lt"
    assert "<math " in ok and "<msub><mi>b</mi><mi>i</mi></msub>" in ok
    assert "lt" not in ok and "\\(" not in ok
    with pytest.raises(ValueError, match=r"theory/x\.md.*\\nosuchmacro"):
        hooks.on_page_content('<div class="arithmatex">\\[\\nosuchmacro{x}\\]</div>', page,
                              {}, None)


def _examples(page: Path):
    parser = doctest.DocTestParser()
    return parser.get_doctest(page.read_text(), {}, page.name, str(page), 0)


@pytest.mark.parametrize("page", ["index.md", "getting-started.md", "testing.md"])
def test_page_examples_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the render example writes an image
    test = _examples(DOCS / page)
    assert test.examples, page
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE
                                   | doctest.ELLIPSIS)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} example(s) of {page} failed"


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings if s.startswith("--")} - {
        "--help"}


def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def _help_options(main, command: str, capsys) -> set[str]:
    """The long options a console entry point's ``COMMAND --help`` lists."""
    try:
        main([command, "--help"])
    except SystemExit:
        pass
    text = capsys.readouterr().out
    return set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", text)) - {"--help"}


def test_command_line_page_covers_every_option(capsys):
    from lowdisc import cli

    page = (DOCS / "cli.md").read_text()
    subs = _subparsers(cli._parser())
    commands = {f"lowdisc {name}": _options(p) for name, p in subs.items()}
    for method in cli.METHODS:
        assert f"| `{method}` |" in page, method
    try:
        from bdpt import cli as bdpt_cli
    except ImportError:  # the renderer's command line is documented once it exists
        bdpt_cli = None
    if bdpt_cli is not None:
        for name in ("render", "reproduce"):
            commands[f"bdpt {name}"] = _help_options(bdpt_cli.main, name, capsys)
            assert commands[f"bdpt {name}"], name
    for command, options in commands.items():
        assert f"## {command}" in page, command
        section = page.split(f"## {command}")[1].split("\n## ")[0]
        missing = sorted(o for o in options if o not in section)
        assert not missing, f"docs/cli.md does not explain {missing} of {command}"


def test_gallery_script_draws_every_picture_it_links(tmp_path):
    run = subprocess.run([sys.executable, str(DOCS / "gallery.py"), "--quick", "--out",
                          str(tmp_path / "gallery"), "--page", str(tmp_path / "gallery.md")],
                         capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    page = (tmp_path / "gallery.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(gallery/([^)]+)\)", page)
    assert len(links) >= 10
    for link in links:
        assert (tmp_path / "gallery" / link).stat().st_size > 1000, link
    assert "<!-- gallery:images -->" in page
    # The committed page is the script's output for the committed pictures.
    committed = re.findall(r"!\[[^\]]*\]\(gallery/([^)]+)\)", (DOCS / "gallery.md").read_text())
    assert sorted(set(committed) - {c for c in committed if c.startswith("paper/")}) == \
        sorted(set(links))
    for link in committed:
        assert (DOCS / "gallery" / link).exists(), link


# --- the docstring conversion (docs/griffe_rst.py) ------------------------------------------


@pytest.fixture(scope="module")
def converter():
    import griffe

    ext = griffe_rst.RstToMarkdown()
    ext.pkg = griffe.load("lowdisc", search_paths=[str(ROOT)])
    ext.runtime = importlib.import_module("lowdisc")
    return ext, ext.pkg


def test_references_link_to_documented_paths(converter):
    ext, pkg = converter
    ctx = pkg["halton"]
    out = ext.convert(":func:`lowdisc.rqmc_estimate`, :func:`halton`, :mod:`lowdisc.owen`, "
                      ":class:`~lowdisc.samplers.Sampler`, :func:`lowdisc._seed.as_key`, "
                      ":class:`numpy.random.Generator`", ctx)
    assert "[`lowdisc.rqmc_estimate()`][lowdisc.rqmc.rqmc_estimate]" in out
    assert "[`halton()`][lowdisc.halton.halton]" in out  # the function, not the module
    assert "[`lowdisc.owen`][lowdisc.owen]" in out
    # Defined in a private module, documented where it is exported.
    assert "[`Sampler`][lowdisc.samplers.Sampler]" in out
    assert "`lowdisc._seed.as_key()`" in out and "[lowdisc._seed" not in out
    assert "`numpy.random.Generator`" in out and "][numpy" not in out


def test_math_references_tables_and_definition_lists(converter):
    ext, pkg = converter
    text = "\n".join([
        "Intro :math:`\\sigma_b` and n**2 but ``2**63``.",
        "",
        ".. math:: a = b",
        "   + c",
        "",
        "==========  ======",
        "name        value",
        "==========  ======",
        "``a``       one",
        "            more",
        "``b``       two",
        "==========  ======",
        "",
        "``None``",
        "    Plain.",
        "",
        "References",
        "----------",
        ".. [1] A. Author, a title,",
        "   a journal.",
        "See [1]_.",
    ])
    out = ext.convert(text, pkg)
    assert "$\\sigma_b$" in out and "n\\*\\*2" in out and "``2**63``" in out
    assert "$$\na = b\n+ c\n$$" in out
    assert "| name | value |" in out and "| ``a`` | one more |" in out
    assert "``None``\n:   Plain." in out
    assert "1. A. Author, a title, a journal." in out and "See [1]." in out


def test_parameter_sections_are_left_to_griffe(converter):
    ext, pkg = converter
    text = "Parameters\n----------\nn : int\n    Number of points.\n"
    assert ext.convert(text, pkg) == text.rstrip("\n")


def test_literal_blocks_are_fenced_and_left_as_written(converter):
    ext, pkg = converter
    text = "\n".join(["A file is one object::", "", "    {", '      "a": [1, 2],',
                      '      "b": ":math:`x` n**2"', "    }", "", "term", "    definition"])
    out = ext.convert(text, pkg["halton"])
    assert out.split("\n\n")[:2] == [
        "A file is one object:",
        '```text\n{\n  "a": [1, 2],\n  "b": ":math:`x` n**2"\n}\n```']
    assert out.endswith("term\n:   definition")  # the text after the block is still rewritten


def test_the_scene_files_page_example_renders(tmp_path):
    """The page's example, copied as a user would: its JSON and OBJ blocks saved side by
    side, loaded and rendered (every shape and material kind in one scene)."""
    import numpy as np

    import bdpt

    page = (DOCS / "scenes.md").read_text()
    blocks = re.findall(r"```(\w+)\n(.*?)```", page, flags=re.S)
    (tmp_path / "room.json").write_text(next(b for lang, b in blocks if lang == "json"))
    (tmp_path / "box.obj").write_text(next(b for lang, b in blocks if b.startswith("v ")))
    scene = bdpt.load_scene(tmp_path / "room.json")
    kinds = {s["type"] for s in scene.shapes}
    assert kinds == {"triangles", "mesh", "sphere"}
    assert {m["type"] for m in scene.materials.values()} == {"diffuse", "mirror", "dielectric"}
    r = bdpt.render(scene, spp=2, width=8, height=8, seed=1)
    assert np.isfinite(r.image).all() and r.image.mean() > 0

"""bdpt's command line: what it tells about itself (version, samplers, scenes)."""

from __future__ import annotations

import re

import pytest

import bdpt
from bdpt.cli import main
from lowdisc import samplers


def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"bdpt {bdpt.__version__}"


def _listed(text: str) -> dict[str, str]:
    """The sampler lines of a listing: name -> the rest of the line."""
    found = {}
    for line in text.splitlines():
        m = re.match(r"  (\S+)\s+(.*)$", line)
        if m and m[1] in samplers.NAMES:
            found[m[1]] = m[2]
    return found


def _check_listing(text: str) -> None:
    listed = _listed(text)
    assert list(listed) == list(samplers.NAMES)
    for name, rest in listed.items():
        params = samplers.parameters(name)
        for key, default in params.items():
            assert f"{key}={default!r}" in rest, (name, rest)
        assert rest.endswith(samplers.summary(name)), (name, rest)
        if not params:
            assert rest.startswith("- "), (name, rest)


def test_samplers_lists_every_sampler_with_its_parameters(capsys):
    assert main(["samplers"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("sampler      parameters (-P KEY=VALUE")
    _check_listing(out)
    assert "rqmc-padded  m=None, basis='hammersley'" in out


def test_render_help_ends_with_the_samplers(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    out = capsys.readouterr().out
    _check_listing(out.split("samplers (--sampler NAME) and their parameters (-P):")[1])


def test_summaries_are_sentences():
    for name in samplers.NAMES:
        text = samplers.summary(name)
        assert text[:1].isupper() and text.endswith("."), (name, text)


def test_scenes_lists_the_built_in_scenes(capsys):
    from bdpt import scenes

    assert main(["scenes"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert [r[0] for r in rows] == list(scenes.NAMES)
    assert all(r[1] == str(scenes.path(r[0])) for r in rows)

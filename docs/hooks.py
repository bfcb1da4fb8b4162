"""MkDocs hooks, run when the site is built.

- The gallery lists the test scenes' images (``<!-- gallery:images -->``).
- An API page can ask for every public module of a package
  (``<!-- api-modules: PACKAGE [FIRST SECOND ...] -->``): the named ones first, in that
  order, then every other public module of the package alphabetically, each as a
  mkdocstrings ``::: module`` block. A module added to the package is documented
  without editing the page, and a cross reference to it resolves.
- Math is turned into MathML when the page is built: pymdownx.arithmatex marks each
  formula (``\\(...\\)`` inline, ``\\[...\\]`` displayed) and latex2mathml converts it, so
  the pages need no script and no network to show their formulas (browsers render MathML
  natively). A formula it cannot convert stops the build, naming the page.

``docs/images/`` is filled by the renderer (``python -m bdpt.scenes`` and the experiment
report); listing it at build time keeps the Gallery page right without a rerun of
``docs/gallery.py``. Each image ``NAME.png`` is shown with a caption made from its name,
or from ``NAME.txt`` beside it when there is one.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

from latex2mathml.converter import convert as latex_to_mathml

MARKER = "<!-- gallery:images -->"
SUFFIXES = (".png", ".jpg", ".jpeg", ".svg")


def scene_images(docs_dir: Path) -> str:
    images = sorted(p for p in (docs_dir / "images").glob("*") if p.suffix.lower() in SUFFIXES)
    if not images:
        return ("No scene images yet: the renderer writes them to `docs/images/` "
                "(see [light transport](theory/rendering.md)).")
    parts = []
    for p in images:
        note = p.with_suffix(".txt")
        caption = (note.read_text().strip() if note.exists()
                   else p.stem.replace("_", " ").replace("-", " "))
        parts += [f"![{caption}](images/{p.name})", "", f"*{caption}*", ""]
    return "\n".join(parts)


API_MARKER = re.compile(r"<!-- api-modules: ([\w.]+)((?: [\w]+)*) -->")


def public_modules(package: str, root: Path) -> list[str]:
    """The public submodules (and subpackages) of ``package``, found on disk."""
    where = root.joinpath(*package.split("."))
    names = [p.stem for p in where.glob("*.py") if not p.stem.startswith("_")]
    names += [p.name for p in where.iterdir()
              if p.is_dir() and (p / "__init__.py").exists() and not p.name.startswith("_")]
    return sorted(set(names))


def api_modules(match: re.Match, root: Path) -> str:
    package, first = match.group(1), match.group(2).split()
    found = public_modules(package, root)
    order = [m for m in first if m in found] + [m for m in found if m not in first]
    return "\n\n".join(f"::: {package}.{m}" for m in order)


def on_page_markdown(markdown: str, page, config, files) -> str:
    root = Path(config["config_file_path"]).parent
    if MARKER in markdown:
        markdown = markdown.replace(MARKER, scene_images(Path(config["docs_dir"])))
    return API_MARKER.sub(lambda m: api_modules(m, root), markdown)


# pymdownx.arithmatex's generic output: the TeX, HTML-escaped, inside its delimiters
MATH = re.compile(r'<(span|div) class="arithmatex">\s*\\([(\[])(.*?)\\[)\]]\s*</\1>', re.S)
# a command latex2mathml does not know is copied into the MathML as text
UNCONVERTED = re.compile(r"\\[A-Za-z]+")


def mathml(match: re.Match, where: str) -> str:
    tag, tex = match.group(1), html.unescape(match.group(3)).strip()
    display = "block" if match.group(2) == "[" else "inline"
    try:
        out = latex_to_mathml(tex, display=display)
    except Exception as exc:  # latex2mathml raises its own exception types
        raise ValueError(f"{where}: cannot convert the formula {tex!r} to MathML: {exc}") from exc
    left = UNCONVERTED.search(out)
    if left:
        raise ValueError(f"{where}: the formula {tex!r} uses {left.group(0)}, which latex2mathml "
                         "does not convert")
    return f'<{tag} class="arithmatex">{out}</{tag}>'


def on_page_content(content: str, page, config, files) -> str:
    return MATH.sub(lambda m: mathml(m, page.file.src_path), content)

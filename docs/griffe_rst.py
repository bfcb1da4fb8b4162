"""A griffe extension that turns the reStructuredText of numpydoc docstrings into Markdown.

The docstrings are written for numpydoc and doctest (``:func:`x```, ``:math:`x```,
``.. math::``, ``.. [1]`` references, simple tables, definition lists); mkdocstrings
renders Markdown. This rewrites every docstring of the loaded package before it is parsed:

- cross references become autorefs to the canonical path of the object they name, so a
  reference to a public object that is not documented fails ``mkdocs build --strict``;
  references to private or outside objects become plain code;
- inline and display math become ``$...$`` and ``$$...$$`` (marked by
  pymdownx.arithmatex and turned into MathML by ``docs/hooks.py``);
- ``.. [1] text`` becomes a numbered reference line and ``[1]_`` a citation ``[1]``;
- simple tables (``=====  =====`` borders) become Markdown tables, RST definition lists
  become Markdown definition lists, and a paragraph ending in ``::`` ends in ``:``,
  its literal block a fenced code block, left as written;
- ``#:`` comments above a module attribute become its docstring, as in Sphinx;
- a docstring filled in at import time (``f.__doc__ = f.__doc__.format(...)``) is taken
  from the imported object, since the source holds only its template.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from pathlib import Path

import griffe

_ROLE = re.compile(r":(?:py:)?(func|class|mod|meth|data|attr|exc|obj):`([^`]+)`")
_MATH = re.compile(r":math:`([^`]+)`")
_CITATION = re.compile(r"\[(\d+)\]_")
_BORDER = re.compile(r"^\s*=+(\s+=+)+\s*$")
_FREE_SECTIONS = ("Notes", "Warnings")
_LITERAL = re.compile(r"^[ ]*\x00literal (\d+)\x00$", re.M)


_PROTECTED = re.compile(
    r"(``.*?``|`[^`\n]*`|\$\$.*?\$\$|\$[^$\n]+\$|^\s*(?:>>>|\.\.\.)[^\n]*$)", re.M | re.S)


def _escape_powers(text: str) -> str:
    """``n**2`` in prose would start bold text in Markdown; code and math are left alone."""
    parts = _PROTECTED.split(text)
    for k in range(0, len(parts), 2):  # the unprotected pieces
        parts[k] = re.sub(r"(?<=[\w)\]])\*\*(?=[\w(\-])", r"\*\*", parts[k])
    return "".join(parts)


def _is_private(path: str) -> bool:
    return any(part.startswith("_") and not part.startswith("__") for part in path.split("."))


class RstToMarkdown(griffe.Extension):
    """Rewrite every docstring of a package from numpydoc RST to Markdown."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        self.pkg = pkg
        # Import the same source griffe read (a clone, not an installed copy elsewhere).
        source_root = str(Path(pkg.filepath).parent.parent)
        sys.path.insert(0, source_root)
        try:
            self.runtime = importlib.import_module(pkg.path)
        except ImportError:  # the static docstrings are all there is
            self.runtime = None
        finally:
            sys.path.remove(source_root)
        self._walk(pkg)

    # --- walking ----------------------------------------------------------------------

    def _walk(self, obj) -> None:
        if obj.is_alias:
            return
        if obj.is_attribute and obj.docstring is None:
            self._comment_docstring(obj)
        self._fill_runtime_docstring(obj)
        if obj.docstring is not None:
            obj.docstring.value = self.convert(obj.docstring.value, obj)
        for member in list(obj.members.values()):
            if not member.is_alias:
                self._walk(member)

    @staticmethod
    def _comment_docstring(obj) -> None:
        """Sphinx's ``#:`` comments above an assignment document it (griffe skips them)."""
        try:
            source = obj.filepath.read_text().splitlines()
        except (OSError, AttributeError):
            return
        i, comment = obj.lineno - 2, []
        while i >= 0 and source[i].strip().startswith("#:"):
            comment.insert(0, source[i].strip()[2:].strip())
            i -= 1
        if comment:
            obj.docstring = griffe.Docstring(" ".join(comment), parent=obj)

    def _fill_runtime_docstring(self, obj) -> None:
        if obj.docstring is None or "{" not in obj.docstring.value or self.runtime is None:
            return
        target = self._runtime_object(obj.path)
        doc = getattr(target, "__doc__", None)
        if isinstance(doc, str) and doc.strip():
            obj.docstring.value = inspect.cleandoc(doc)

    def _runtime_object(self, path: str):
        parts = path.split(".")
        for i in range(len(parts), 0, -1):
            try:
                target = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            try:
                for name in parts[i:]:
                    target = getattr(target, name)
            except AttributeError:
                return None
            return target
        return None

    # --- references -------------------------------------------------------------------

    def _lookup(self, path: str, role: str):
        """The object at ``path`` and the path to link to (None if not in the package)."""
        root, _, rest = path.partition(".")
        if root != self.pkg.name:
            return None
        try:
            obj = self.pkg[rest] if rest else self.pkg
        except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None
        # ``lowdisc.halton`` is both a module and the function it exports; a function role
        # means the function.
        last = path.rsplit(".", 1)[-1]
        if role not in ("mod", "obj") and obj.is_module and last in obj.members:
            obj = obj.members[last]
        if not obj.is_alias:
            return obj.path
        try:
            target = obj.final_target
        except (griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None
        # An object defined in a private module is documented where it is exported.
        return obj.path if _is_private(target.path) else target.path

    def _resolve(self, target: str, context, role: str):
        """The documented path a reference names, searched as Python scoping would."""
        target = target.lstrip(".")
        candidates = [target]
        scope = context
        while scope is not None:
            candidates.append(f"{scope.path}.{target}")
            scope = scope.parent
        for path in candidates:
            found = self._lookup(path, role)
            if found is not None:
                return found
        return None

    def _reference(self, match: re.Match, context) -> str:
        text = match.group(2).strip()
        title = None
        explicit = re.fullmatch(r"(.+?)\s*<(.+)>", text)
        if explicit:
            title, text = explicit.group(1), explicit.group(2)
        short = text.startswith("~")
        text = text.lstrip("~")
        shown = title or (text.rsplit(".", 1)[-1] if short else text)
        if match.group(1) in ("func", "meth") and not title and not shown.endswith(")"):
            shown += "()"
        path = self._resolve(text, context, match.group(1))
        if path is None or _is_private(path):
            return f"`{shown}`"
        return f"[`{shown}`][{path}]"

    # --- the conversion ----------------------------------------------------------------

    def convert(self, text: str, context) -> str:
        lines, literals = self._literal_blocks(text.splitlines())
        lines = self._display_math(lines)
        lines = self._tables(lines)
        lines = self._references(lines)
        lines = self._definition_lists(lines)
        out = "\n".join(lines)
        out = _ROLE.sub(lambda m: self._reference(m, context), out)
        out = _MATH.sub(lambda m: f"${m.group(1)}$", out)
        out = _CITATION.sub(r"[\1]", out)
        out = re.sub(r"(\S)::$", r"\1:", out, flags=re.M)
        out = re.sub(r"^::$", "", out, flags=re.M)
        out = _escape_powers(out)
        return _LITERAL.sub(lambda m: literals[int(m.group(1))], out)

    def _literal_blocks(self, lines: list[str]) -> tuple[list[str], list[str]]:
        """RST literal blocks (a paragraph ending in ``::``, then an indented block) ->
        fenced code blocks, taken out of the text (a placeholder line stands for each) so
        that no later rewrite (definition lists, math, references) touches their lines."""
        out, blocks, i = [], [], 0
        while i < len(lines):
            line = lines[i]
            out.append(line)
            i += 1
            if not line.rstrip().endswith("::") or line.lstrip().startswith(".."):
                continue
            base = self._indent(line)
            j = i
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j == len(lines) or self._indent(lines[j]) <= base:
                continue
            k = j
            while k < len(lines) and (not lines[k].strip() or self._indent(lines[k]) > base):
                k += 1
            body = lines[j:k]
            while not body[-1].strip():
                body.pop()
            cut = min(self._indent(b) for b in body if b.strip())
            pad = " " * base
            blocks.append("\n".join([f"{pad}```text", *(pad + b[cut:] if b.strip() else ""
                                                        for b in body), f"{pad}```"]))
            out += ["", f"{pad}\x00literal {len(blocks) - 1}\x00", ""]
            i = k
        return out, blocks

    @staticmethod
    def _indent(line: str) -> int:
        return len(line) - len(line.lstrip())

    def _display_math(self, lines: list[str]) -> list[str]:
        out, i = [], 0
        while i < len(lines):
            line = lines[i]
            m = re.match(r"^(\s*)\.\. math::\s*(.*)$", line)
            if not m:
                out.append(line)
                i += 1
                continue
            pad, body = m.group(1), [m.group(2)] if m.group(2).strip() else []
            i += 1
            while i < len(lines) and (not lines[i].strip()
                                      or self._indent(lines[i]) > len(pad)):
                body.append(lines[i].strip())
                i += 1
            while body and not body[-1]:
                body.pop()
            out += [f"{pad}$$", *[f"{pad}{b}" for b in body if b], f"{pad}$$", ""]
        return out

    def _tables(self, lines: list[str]) -> list[str]:
        """Simple RST tables (border, header, border, body, border) as Markdown tables."""
        out, i = [], 0
        while i < len(lines):
            if not _BORDER.match(lines[i]):
                out.append(lines[i])
                i += 1
                continue
            starts = [m.start() for m in re.finditer(r"=+", lines[i])]
            header, body, section, j = [], [], 0, i + 1
            while j < len(lines) and section < 2:
                line = lines[j]
                j += 1
                if _BORDER.match(line):
                    section += 1
                    continue
                if not line.strip():
                    continue
                cells = [line[a:b].strip() for a, b in
                         zip(starts, [*starts[1:], None], strict=True)]
                rows = header if section == 0 else body
                if rows and not cells[0]:  # a continuation line of the previous row
                    rows[-1] = [f"{p} {c}".strip() for p, c in zip(rows[-1], cells,
                                                                    strict=True)]
                else:
                    rows.append(cells)
            if section < 2 or len(header) != 1:
                out.append(lines[i])
                i += 1
                continue
            out += ["", "| " + " | ".join(header[0]) + " |",
                    "|" + "|".join(" --- " for _ in header[0]) + "|"]
            out += ["| " + " | ".join(r) + " |" for r in body]
            out.append("")
            i = j
        return out

    def _references(self, lines: list[str]) -> list[str]:
        out, i = [], 0
        while i < len(lines):
            m = re.match(r"^(\s*)\.\. \[(\d+)\]\s+(.*)$", lines[i])
            if not m:
                out.append(lines[i])
                i += 1
                continue
            pad, text = m.group(1), [m.group(3)]
            i += 1
            while i < len(lines) and lines[i].strip() and self._indent(lines[i]) > len(pad):
                text.append(lines[i].strip())
                i += 1
            out += [f"{pad}{m.group(2)}. {' '.join(text)}"]
        return out

    def _definition_lists(self, lines: list[str]) -> list[str]:
        """``term`` then an indented definition (RST) -> ``term`` / ``:   definition``.

        Only in free text (before the first numpydoc section, and in Notes): the
        Parameters-like sections have the same shape and are griffe's to parse.
        """
        out, i, free = [], 0, True
        while i < len(lines):
            line = lines[i]
            nxt = lines[i + 1] if i + 1 < len(lines) else ""
            if nxt.strip() and set(nxt.strip()) == {"-"} and line.strip():
                free = line.strip() in _FREE_SECTIONS
                out += [line, nxt]
                i += 2
                continue
            starts_block = i == 0 or not lines[i - 1].strip()
            if (free and starts_block and line.strip() and not line.rstrip().endswith(":")
                    and nxt.strip() and self._indent(nxt) > self._indent(line)
                    and not nxt.strip().startswith((">>>", "$$", "|"))
                    and not line.lstrip().startswith(("-", "*", "$$", "|", ">>>"))):
                out.append(line)
                pad = " " * self._indent(line)
                i += 1
                first = True
                while i < len(lines) and lines[i].strip() and \
                        self._indent(lines[i]) > len(pad):
                    out.append(f"{pad}{':   ' if first else '    '}{lines[i].strip()}")
                    first = False
                    i += 1
                continue
            out.append(line)
            i += 1
        return out

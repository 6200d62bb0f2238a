"""Links and cross-references of fshv's pages and docstrings, as the project writes them.

- **Repository links in the Markdown pages.** docs/*.md (MODEL.md included) link to files
  of the repository outside docs/ (``[text](../crates/fshv-core/src/sim.rs)``). The site
  holds no copy of those files: such a link becomes a link to the repository browser when
  ``fshv_source_url`` is set (``FSHV_DOCS_SOURCE_URL``, e.g.
  ``https://github.com/OWNER/fshv/blob/main/``), else its text alone.
- **Names in docstrings as Python resolves them.** A docstring of ``fshv.hil`` that says
  :meth:`Simulator.run` means ``fshv.Simulator.run``; Sphinx looks only in the page's own
  module and class. An unresolved Python reference is looked up among fshv's documented
  objects ending in ``.TARGET``: the page's own namespace first, then ``fshv.TARGET``, then
  the shortest name. A reference that names nothing documented stays a warning.
- **Absolute values in docstrings.** ``|φ|`` and ``|1 + L|`` are absolute values, not
  reStructuredText substitutions: a ``|`` in docstring prose (outside literals, doctest
  and literal blocks, line blocks and tables) is escaped.
- **A class under several names** (``fshv.TuneResult``, ``fshv.tuning.TuneResult``) is noted
  by each page under its canonical name too (``fshv.tuning.result.TuneResult``): that alias
  is kept once instead of being reported as a duplicate description.
"""

from __future__ import annotations

import os
import re
from typing import Any, List, Optional

from docutils import nodes
from sphinx import addnodes
from sphinx.domains.python import PythonDomain
from sphinx.transforms import SphinxTransform

# -- repository links --------------------------------------------------------------------


class RepositoryLinks(SphinxTransform):
    """Markdown links to repository files outside the source directory."""

    default_priority = 500

    def _outside(self, node: nodes.Element) -> Optional[str]:
        """The link's path relative to the repository root when it leaves docs/, else None."""
        target = str(node.get("reftarget", ""))
        if not target or "://" in target:
            return None
        srcdir = os.path.abspath(str(self.env.srcdir))
        if node.get("refdomain") == "doc" and os.path.isabs(target):
            path = target  # myst already resolved it: a document name outside the sources
            if node.get("reftargetid"):
                path += ".md"
        else:
            path_part = target.split("#", 1)[0]
            if not path_part:
                return None
            docdir = os.path.dirname(self.env.doc2path(self.env.docname))
            path = os.path.abspath(os.path.join(docdir, path_part))
            if os.path.isabs(path_part):
                return None
        path = os.path.normpath(path)
        if path == srcdir or path.startswith(srcdir + os.sep):
            return None
        root = os.path.dirname(srcdir)
        rel = os.path.relpath(path, root)
        if node.get("refdomain") == "doc" and not os.path.splitext(rel)[1]:
            rel += ".md"
        return rel.replace(os.sep, "/")

    def apply(self, **kwargs: Any) -> None:
        base = self.config.fshv_source_url
        for node in list(self.document.findall(addnodes.pending_xref)) + list(
            self.document.findall(addnodes.download_reference)
        ):
            if node.get("reftype") != "myst":
                continue
            rel = self._outside(node)
            if rel is None:
                continue
            children = [child.deepcopy() for child in node.children]
            if base:
                anchor = node.get("reftargetid") or str(node.get("reftarget", "")).partition("#")[2]
                uri = base + rel + (f"#{anchor}" if anchor else "")
                new: nodes.Element = nodes.reference("", "", *children, refuri=uri)
            else:
                new = nodes.inline("", "", *children, classes=["repository-path"])
                new["title"] = rel
            node.replace_self(new)


# -- Python references as a docstring's module sees them ------------------------------------


def _resolve_missing(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    if not target or target.startswith(".") or target.startswith("fshv._"):
        return None
    domain = env.get_domain("py")
    types = set(domain.objtypes_for_role(node["reftype"]) or ())
    suffix = "." + target
    candidates = [
        name
        for name, obj in domain.objects.items()
        if (name.endswith(suffix) or name == target)
        and name.startswith("fshv")
        and (not types or obj.objtype in types)
        and not any(part.startswith("_") for part in name.split("."))
    ]
    if not candidates:
        return _resolve_alias(app, env, node, contnode, target)
    module = node.get("py:module") or ""
    own = [c for c in candidates if module and c == f"{module}.{target}"]
    top = [c for c in candidates if c == f"fshv.{target}"]
    best = (own or top or sorted(candidates, key=lambda c: (c.count("."), len(c), c)))[0]
    node["reftarget"] = best
    return domain.resolve_xref(
        env, node["refdoc"], app.builder, node["reftype"], best, node, contnode
    )


_ALIASES: Optional[dict] = None


def _resolve_alias(app, env, node, contnode, target: str):
    """``fshv.scenarios.X`` where ``fshv.scenarios`` is ``fshv.model.presets``."""
    global _ALIASES
    if _ALIASES is None:
        import fshv_api

        _ALIASES = fshv_api.aliases()
    for alias in sorted(_ALIASES, key=len, reverse=True):
        if target.startswith(alias + "."):
            node["reftarget"] = _ALIASES[alias] + target[len(alias) :]
            return _resolve_missing(app, env, node, contnode)
    return None


# -- |x| in docstrings ----------------------------------------------------------------------

_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_bars(line: str) -> str:
    parts = _LITERAL.split(line)
    for i in range(0, len(parts), 2):  # the even parts are outside literals and roles
        parts[i] = re.sub(r"(?<!\\)\|", r"\\|", parts[i])
    return "".join(parts)


def _process_docstring(app, what, name, obj, options, lines: List[str]) -> None:
    block: Optional[int] = None  # indentation of the line that opened a literal block
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if block is not None:
            if not stripped or indent > block:
                continue  # inside the literal (or math, code) block
            block = None
        if "|" in line and not stripped.startswith(("|", "+", ">>>", "...", ".. ")):
            lines[i] = _escape_bars(line)
        if stripped.endswith("::"):
            block = indent


# -- doc comments of data re-exported elsewhere -------------------------------------------

_ATTR_DOCS: dict = {}


def _attr_docs(modname: str) -> dict:
    if modname not in _ATTR_DOCS:
        from sphinx.pycode import ModuleAnalyzer

        try:
            _ATTR_DOCS[modname] = ModuleAnalyzer.for_module(modname).find_attr_docs()
        except Exception:  # no source (a compiled module)
            _ATTR_DOCS[modname] = {}
    return _ATTR_DOCS[modname]


def _data_docstring(app, what, name, obj, options, lines: List[str]) -> None:
    """The ``#:`` comment of a constant where it is defined, also when it is documented
    under a namespace that imports it (``fshv.METRIC_NAMES``), never the docstring of its
    type (``tuple``'s)."""
    if what != "data":
        return
    import sys

    modname, _, attr = name.rpartition(".")
    order = [modname] + sorted(
        m for m in list(sys.modules) if m.startswith("fshv") and m != modname
    )
    for m in order:
        module = sys.modules.get(m)
        if module is None:
            continue
        for (cls, key), doc in _attr_docs(m).items():
            if cls == "" and key == attr and getattr(module, key, None) is obj:
                lines[:] = list(doc)
                return
    if lines and getattr(obj, "__doc__", None) == getattr(type(obj), "__doc__", None):
        lines[:] = []


# -- canonical aliases noted by several pages ---------------------------------------------------


class FshvPythonDomain(PythonDomain):
    def note_object(self, name, objtype, node_id, aliased=False, location=None):
        other = self.objects.get(name)
        if aliased and other is not None and other.aliased:
            return  # the canonical name of a class documented under several names
        super().note_object(name, objtype, node_id, aliased=aliased, location=location)


def setup(app):
    app.add_config_value(
        "fshv_source_url", os.environ.get("FSHV_DOCS_SOURCE_URL", ""), "env", types=[str]
    )
    app.add_transform(RepositoryLinks)
    app.add_domain(FshvPythonDomain, override=True)
    app.connect("missing-reference", _resolve_missing)
    app.connect("autodoc-process-docstring", _data_docstring, priority=400)  # before numpydoc
    app.connect("autodoc-process-docstring", _process_docstring, priority=600)  # after it
    return {"parallel_read_safe": True, "parallel_write_safe": True}

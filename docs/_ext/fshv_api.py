"""The API reference, generated from the live package at every build.

Which names are public is read from the package itself, never listed here:

- every name in ``fshv.__all__``, documented as ``fshv.NAME``;
- every public submodule or subpackage of ``fshv`` (``pkgutil.iter_modules(fshv.__path__)``,
  names not starting with ``_``) that defines ``__all__``: every name in its ``__all__``,
  documented as ``fshv.SUB.NAME``;
- a module object exported in one of those ``__all__`` that defines ``__all__`` itself
  (``fshv.studies.paper``, ``fshv.model.presets``) is a namespace too, under its own name.

Names starting with ``_`` are skipped (the old module paths are import aliases with no
file, so the walk never meets them). A name in several
``__all__`` gets a page under each namespace, as NumPy documents ``numpy.mean``. A module
object exported under another name than its own (``fshv.paper`` is
``fshv.studies.paper``) gets a short page under that name pointing to its own.

The pages are written into ``docs/api/`` (generated, git-ignored): ``api/index.rst``, one
page per namespace (``api/fshv.rst``, ``api/fshv.analysis.rst``: the module's docstring and
a summary table of its names) and one per name (``api/generated/fshv.Simulator.rst``).
``tests/test_docs.py`` uses :func:`public_names` to check the built inventory.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pkgutil
import types
from typing import Dict, List, Tuple

PACKAGE = "fshv"

#: a data object whose repr is longer than this is documented without its value
MAX_VALUE_REPR = 120

KIND_TITLES = [
    ("module", "Modules"),
    ("class", "Classes"),
    ("exception", "Exceptions"),
    ("function", "Functions"),
    ("data", "Constants and data"),
]


def namespaces() -> Dict[str, types.ModuleType]:
    """The documented namespaces, by full name: the package, every public submodule (or
    subpackage) defining ``__all__``, and every module object that one of those exports
    in its ``__all__`` and that defines ``__all__`` itself, under the module's own name
    (``fshv.studies.paper``, exported by ``fshv.studies``)."""
    root = importlib.import_module(PACKAGE)
    out = {PACKAGE: root}
    for info in sorted(pkgutil.iter_modules(root.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{PACKAGE}.{info.name}")
        if hasattr(module, "__all__"):
            out[module.__name__] = module
    for ns in list(out):
        _exported_modules(out, out[ns])
    return {PACKAGE: root, **{k: out[k] for k in sorted(out) if k != PACKAGE}}


def _exported_modules(out: Dict[str, types.ModuleType], module: types.ModuleType) -> None:
    for name in _public(module):
        obj = getattr(module, name)
        if (
            isinstance(obj, types.ModuleType)
            and obj.__name__.startswith(PACKAGE + ".")
            and obj.__name__ not in out
            and hasattr(obj, "__all__")
        ):
            out[obj.__name__] = obj
            _exported_modules(out, obj)


def aliases() -> Dict[str, str]:
    """``{exported name: the module's own name}`` of the module objects exported under
    another name than their own (``fshv.paper``: ``fshv.studies.paper``)."""
    out = {}
    for ns, module in namespaces().items():
        for name in _public(module):
            obj = getattr(module, name)
            if isinstance(obj, types.ModuleType) and obj.__name__ != f"{ns}.{name}":
                out[f"{ns}.{name}"] = obj.__name__
    return out


def _public(module: types.ModuleType) -> List[str]:
    return [name for name in module.__all__ if not name.startswith("_")]


def public_names() -> Dict[str, List[str]]:
    """``{namespace: [name, ...]}``: what the API reference documents."""
    return {ns: _public(module) for ns, module in namespaces().items()}


def kind(obj: object) -> str:
    """module, exception, class, function or data (typing aliases are data)."""
    if isinstance(obj, types.ModuleType):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj) or (callable(obj) and type(obj).__module__ != "typing"):
        return "function"
    return "data"


def _title(text: str) -> str:
    text = text.replace("_", r"\_")
    return f"{text}\n{'=' * len(text)}\n"


def _object_page(ns: str, name: str, obj: object) -> str:
    k = kind(obj)
    lines = [_title(f"{ns}.{name}"), f".. currentmodule:: {ns}\n"]
    if k in ("class", "exception"):
        lines.append(f".. auto{k}:: {name}\n   :members:\n")
    elif k == "function":
        lines.append(f".. autofunction:: {name}\n")
    else:
        opts = ""
        try:
            long_repr = len(repr(obj)) > MAX_VALUE_REPR
        except Exception:  # pragma: no cover - a repr that fails
            long_repr = True
        if long_repr or type(obj).__module__ == "typing":
            opts = "   :no-value:\n"
        lines.append(f".. autodata:: {name}\n{opts}")
    return "\n".join(lines)


def _module_page(ns: str, module: types.ModuleType, names: List[str], index: bool) -> str:
    """A namespace's page: its docstring, then a table of its names by kind."""
    out = [_title(ns)]
    no_index = "" if index else "   :no-index:\n"
    out.append(f".. automodule:: {ns}\n{no_index}")
    out.append(f".. currentmodule:: {ns}\n")
    by_kind: Dict[str, List[str]] = {}
    for name in names:
        by_kind.setdefault(kind(getattr(module, name)), []).append(name)
    pages = []
    for k, heading in KIND_TITLES:
        if k not in by_kind:
            continue
        out.append(f".. rubric:: {heading}\n")
        out.append(".. autosummary::\n   :nosignatures:\n")
        out.append("\n".join(f"   {name}" for name in by_kind[k]) + "\n")
        if k != "module":
            pages += [f"generated/{ns}.{name}" for name in by_kind[k]]
    if pages:
        out.append(".. toctree::\n   :hidden:\n\n" + "\n".join(f"   {p}" for p in pages) + "\n")
    return "\n".join(out)


def _write(path: str, text: str, written: List[str]) -> None:
    written.append(os.path.abspath(path))
    old = None
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            old = f.read()
    if old != text:  # unchanged pages keep their mtime: Sphinx rereads only what changed
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)


def generate(outdir: str) -> Tuple[int, int]:
    """Writes the API pages into ``outdir``, removing stale ones; (namespaces, names)."""
    os.makedirs(os.path.join(outdir, "generated"), exist_ok=True)
    spaces = namespaces()
    root = spaces[PACKAGE]
    written: List[str] = []
    n_names = 0
    toc = []
    for ns, module in spaces.items():
        names = _public(module)
        n_names += len(names)
        # ``fshv.tune`` is both a module and, in ``fshv.__all__``, the function ``fshv.tune``:
        # the function keeps the name ``fshv.tune`` in the index, the module's names stay
        # ``fshv.tune.NAME``
        short = ns.rpartition(".")[2]
        shadowed = ns != PACKAGE and getattr(root, short, module) is not module
        _write(
            os.path.join(outdir, f"{ns}.rst"),
            _module_page(ns, module, names, not shadowed),
            written,
        )
        toc.append(ns)
        for name in names:
            obj = getattr(module, name)
            if kind(obj) == "module":
                full = f"{ns}.{name}"
                if full in spaces:  # a namespace of its own: its page is written above
                    continue
                if obj.__name__ in spaces:  # exported under another name: an alias page
                    body = (
                        f".. py:module:: {full}\n\n"
                        f"``{full}`` is the module :mod:`{obj.__name__}` under another name "
                        "(the very same module object): its names are documented there.\n"
                    )
                else:  # a module without __all__: its docstring
                    body = f".. automodule:: {obj.__name__}\n"
                _write(os.path.join(outdir, f"{full}.rst"), _title(full) + "\n" + body, written)
                toc.append(full)
                continue
            _write(
                os.path.join(outdir, "generated", f"{ns}.{name}.rst"),
                _object_page(ns, name, obj),
                written,
            )
    index = [
        _title("API reference"),
        "Every public name of fshv, under the namespace it is imported from: the names of "
        "``fshv.__all__`` as ``fshv.NAME``, and those of each public submodule's "
        "``__all__`` as ``fshv.SUB.NAME`` (a name exported by both has a page under each). "
        "These pages are generated from the installed package at every build.\n",
        ".. toctree::\n   :maxdepth: 1\n\n"
        + "\n".join(f"   {ns}" for ns in [PACKAGE] + sorted(set(toc) - {PACKAGE}))
        + "\n",
    ]
    _write(os.path.join(outdir, "index.rst"), "\n".join(index), written)
    keep = set(written)
    for dirpath, _dirs, files in os.walk(outdir):
        for f in files:
            path = os.path.abspath(os.path.join(dirpath, f))
            if path not in keep:
                os.remove(path)
    return len(spaces), n_names


def _builder_inited(app) -> None:
    n_spaces, n_names = generate(os.path.join(app.srcdir, "api"))
    from sphinx.util import logging

    logging.getLogger(__name__).info(
        f"fshv_api: {n_names} names in {n_spaces} namespaces written to api/"
    )


def setup(app):
    app.connect("builder-inited", _builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

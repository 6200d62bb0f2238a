"""Sphinx configuration of fshv's documentation site: ``bash scripts/docs.sh``.

pydata-sphinx-theme, numpydoc, autosummary, myst-parser (the Markdown pages of docs/,
MODEL.md included, read as they are) and sphinx-gallery (examples/python/plot_*.py, run
at every build). The API pages are generated from the installed package by
``_ext/fshv_api.py``. The build runs with ``-W --keep-going -n``: a broken
cross-reference to one of fshv's own names is an error; only targets in other projects
(numpy, typing, builtins, ...) are ignored, since intersphinx cannot fetch their
inventories here.
"""

from __future__ import annotations

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(HERE, "_ext"))

import fshv  # noqa: E402  (the installed package: docs.sh installs it)

project = "fshv"
author = "the fshv developers"
copyright = "the fshv developers; MIT OR Apache-2.0"
release = fshv.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "fshv_api",
    "fshv_links",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "**/.ipynb_checkpoints", "auto_examples/*.ipynb"]
templates_path: list = []

# -- autodoc, autosummary, numpydoc ---------------------------------------------------
# Signatures without annotations (the numpydoc Parameters section gives the types, as
# text): annotations would be cross-references to typing and numpy, unresolvable here.
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options: dict = {}
autosummary_generate = False  # the pages are written by fshv_api, not by autosummary
autosummary_imported_members = True
numpydoc_show_class_members = False  # the class pages list their members themselves
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set = set()
numpydoc_attributes_as_param_list = True

# -- cross-references: nitpicky, external targets ignored ------------------------------
nitpicky = True
_EXTERNAL = (
    "numpy|np|typing|typing_extensions|collections|collections\\.abc|os|pathlib|io|"
    "concurrent|concurrent\\.futures|dataclasses|enum|socket|threading|types|abc|"
    "matplotlib|mpl|plt|pandas|pd|pyarrow|pa|scipy|control|optuna|dask|distributed|"
    "fmpy|pythonfmu|tqdm|numbers|datetime|contextlib|functools|itertools|json|re"
)
_BUILTINS = (
    "int|float|complex|bool|str|bytes|bytearray|list|dict|tuple|set|frozenset|object|"
    "type|None|NoneType|callable|Callable|Any|Optional|Union|Sequence|Mapping|Iterable|"
    "Iterator|Tuple|List|Dict|Exception|BaseException|ValueError|TypeError|KeyError|"
    "IndexError|OSError|RuntimeError|ImportError|KeyboardInterrupt|StopIteration|"
    "NotImplementedError|AttributeError|FileNotFoundError|TimeoutError|ArithmeticError|"
    "ndarray|array_like|array-like|ArrayLike|DataFrame|Series|Figure|Axes|StateSpace|"
    "TransferFunction|Executor|Future|PathLike|os\\.PathLike|path-like|Path|Self"
)
nitpick_ignore_regex = [
    (r"py:.*", rf"({_EXTERNAL})(\..*)?"),
    (r"py:.*", rf"({_BUILTINS})"),
]

# -- myst --------------------------------------------------------------------------------
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]
# Pages such as hil.md and embedding.md start at "##": their first heading is the title.
suppress_warnings = ["myst.header"]

# -- sphinx-gallery ------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": [os.path.join(ROOT, "examples", "python")],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py",
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "download_all_examples": False,
    "write_computation_times": False,
    "show_signature": False,
    "min_reported_time": 1,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "capture_repr": (),
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    # every build runs every example: the gallery tests the API as it is now
    "run_stale_examples": True,
}

# -- the user guide: every Markdown page of docs/ -----------------------------------------
# guide/index.md's toctree holds the line GUIDE_MARKER, replaced as the page is read by
# every docs/*.md but the site's own index (in file-name order): a glob that would leave
# out index.md only, without warning when it matches nothing, does not exist.
GUIDE_MARKER = "fshv-guide-pages"


def _guide_pages(app, docname, source):
    if docname != "guide/index":
        return
    pages = sorted(
        f"../{os.path.splitext(f)[0]}"
        for f in os.listdir(HERE)
        if f.endswith(".md") and f != "index.md"
    )
    source[0] = source[0].replace(GUIDE_MARKER, "\n".join(pages))


def setup(app):
    app.connect("source-read", _guide_pages)


# -- HTML ---------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"fshv {release}"
html_theme_options = {
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path: list = []
html_show_sourcelink = False
html_copy_source = False

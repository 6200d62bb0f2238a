"""The built documentation site (``bash scripts/docs.sh``, which scripts/test.sh runs first):
every public name has its page in the API reference, and every gallery example drew its
figure. Reads ``docs/_build/html``; without it the tests fail saying how to build it
(``FSHV_SKIP_DOCS=1`` skips them, as it skips the build in scripts/test.sh)."""

from __future__ import annotations

import importlib.util
import os
import posixpath
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
HTML = ROOT / "docs" / "_build" / "html"
INVENTORY = HTML / "objects.inv"
EXAMPLES = sorted((ROOT / "examples" / "python").glob("plot_*.py"))

pytestmark = pytest.mark.skipif(
    os.environ.get("FSHV_SKIP_DOCS") == "1", reason="FSHV_SKIP_DOCS=1: the docs are not built"
)


def _built(path: Path) -> Path:
    if not path.exists():
        pytest.fail(
            f"{path.relative_to(ROOT)} is missing: build the documentation with "
            "`bash scripts/docs.sh` (or set FSHV_SKIP_DOCS=1 to skip these tests)",
            pytrace=False,
        )
    return path


def _fshv_api():
    """docs/_ext/fshv_api.py: what the site documents (read from the live package)."""
    spec = importlib.util.spec_from_file_location(
        "fshv_api", ROOT / "docs" / "_ext" / "fshv_api.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def inventory() -> dict:
    """``{full name: object type}`` of the Python objects in the built objects.inv."""
    from sphinx.util.inventory import InventoryFile

    with open(_built(INVENTORY), "rb") as f:
        data = InventoryFile.load(f, "", posixpath.join)
    return {name: kind for kind, items in data.items() if kind.startswith("py:") for name in items}


def test_the_namespaces_are_the_packages_own():
    import fshv

    spaces = _fshv_api().public_names()
    assert list(spaces)[0] == "fshv" and spaces["fshv"]
    assert spaces["fshv"] == [n for n in fshv.__all__ if not n.startswith("_")]
    # every subpackage of the layout (docs/layout.md), with its whole __all__, whatever
    # the generator's discovery finds
    import importlib

    from test_layout import SUBPACKAGES

    # the CLI's modules document themselves in cli.md, not in the API reference
    for sub in ("simulator", *(s for s in SUBPACKAGES if s != "cli")):
        module = importlib.import_module(f"fshv.{sub}")
        assert spaces[f"fshv.{sub}"] == [n for n in module.__all__ if not n.startswith("_")], sub


def test_every_public_name_is_in_the_inventory(inventory):
    """``fshv.NAME`` for each name of ``fshv.__all__``, ``fshv.SUB.NAME`` for each name of
    a public submodule's ``__all__`` (names starting with ``_`` excepted)."""
    spaces = _fshv_api().public_names()
    missing = [
        f"{ns}.{name}"
        for ns, names in spaces.items()
        for name in names
        if f"{ns}.{name}" not in inventory
    ]
    n = sum(len(v) for v in spaces.values())
    assert not missing, (
        f"{len(missing)} of {n} public names have no page in the built docs (rebuild with "
        f"`bash scripts/docs.sh`): {missing}"
    )
    for ns in spaces:  # each namespace has its page (fshv.tune: the function's)
        assert ns in inventory, ns


def test_the_module_objects_of_fshv_all_are_modules(inventory):
    import fshv

    for name in _fshv_api().public_names()["fshv"]:
        if isinstance(getattr(fshv, name), type(fshv)):
            assert inventory[f"fshv.{name}"] == "py:module", name


@pytest.mark.parametrize("example", [p.stem for p in EXAMPLES])
def test_each_gallery_example_drew_a_figure(example):
    page = _built(HTML / "auto_examples" / f"{example}.html").read_text(encoding="utf-8")
    images = re.findall(rf'<img[^>]+src="\.\./_images/(sphx_glr_{example}_\d+\.png)"', page)
    assert images, f"{example}: no figure on its page"
    for image in images:
        assert (HTML / "_images" / image).stat().st_size > 1000, image


def test_the_gallery_has_its_examples():
    assert len(EXAMPLES) >= 8
    index = _built(HTML / "auto_examples" / "index.html").read_text(encoding="utf-8")
    for p in EXAMPLES:
        assert f"{p.stem}.html" in index, p.stem

"""The Python examples of the README and of the docs pages run as written (so the tour
and the reference stay true), and the README stays a short front page (issue 20)."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: The pages whose ```python blocks must run: the README and every docs page (MODEL.md
#: has none; a page without blocks contributes nothing).
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```", flags=re.S | re.M)


def _blocks(path):
    return FENCE.findall(path.read_text(encoding="utf-8"))


#: (page relative to the repository, block index, code): one test each.
BLOCKS = [
    (str(page.relative_to(ROOT)), i, code) for page in PAGES for i, code in enumerate(_blocks(page))
]


def test_readme_has_python_examples():
    assert len(_blocks(README)) >= 1
    assert len(BLOCKS) >= 15  # the docs pages' examples are collected too


@pytest.mark.parametrize("page, i, code", BLOCKS, ids=[f"{page}:{i}" for page, i, _ in BLOCKS])
def test_doc_example_runs(page, i, code, tmp_path, monkeypatch):
    """Each block runs on its own (its own imports), in a fresh namespace and an empty
    temporary directory (examples may write plots and stores)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    exec(compile(code, f"{page} python block {i}", "exec"), {"__name__": "doc"})


def test_readme_is_a_short_front_page():
    """Issue 20: at most 150 lines; everything else lives in docs/."""
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 150


def test_readme_links_point_at_existing_files():
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if not re.match(r"[a-z]+:", t)]
    assert local, "the README links into docs/"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert missing == []


def _headings(path):
    """Markdown heading levels of ``path`` outside fenced code blocks."""
    levels, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"(#+) ", line)):
            levels.append(len(m.group(1)))
    return levels


@pytest.mark.parametrize(
    "page",
    [
        p
        for p in PAGES
        if p.name != "MODEL.md" and p.name != "index.md" and not p.name.startswith("api")
    ],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_page_has_one_title_and_consecutive_heading_levels(page):
    """One ``# Title`` first, and no level skipped going down (myst-parser with -W)."""
    levels = _headings(page)
    assert levels and levels[0] == 1 and levels.count(1) == 1, levels
    assert all(b <= a + 1 for a, b in zip(levels, levels[1:])), levels


def test_no_source_file_is_over_600_lines():
    """Issue 9's limit: Rust under crates/*/src and Python under python/ stay small
    enough to read (a file that grows past it is split, as sea/field's tests were)."""
    root = pathlib.Path(__file__).resolve().parent.parent
    files = [*root.glob("crates/*/src/**/*.rs"), *root.glob("python/**/*.py")]
    assert len(files) > 50
    long = {
        str(p.relative_to(root)): n
        for p in files
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600
    }
    assert long == {}

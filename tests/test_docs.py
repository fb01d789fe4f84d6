"""docs/: the project cites only itself — no file points to a document outside the
repository — and every docs/ page and relative link it names exists."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = [
    p
    for d in ("sole_fem", "walking_control", "cosim", "benchmarks", "examples", "docs", "tests", "data/scenarios")
    for p in sorted((ROOT / d).rglob("*"))
    if p.suffix in (".py", ".md", ".toml")
]
SOURCES += [ROOT / "README.md", ROOT / "pyproject.toml", ROOT / "Makefile"]

#: references to documents that are not in the repository
OUTSIDE = re.compile(
    r"shared/design|/work/shared|\.\./shared|(?<![\w/])method[._]md|architecture\.md|"
    r"field[- ]notes|H\d+ report|issue notes?\b|\bissues? #?\d+|\bthe issue\b|\bissue's\b|style\.md",
    re.IGNORECASE,
)


def test_no_file_cites_a_document_outside_the_repository():
    bad = []
    for p in SOURCES:
        if p.name == "test_docs.py":
            continue
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if OUTSIDE.search(line):
                bad.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not bad, "\n".join(bad)


def test_every_docs_page_named_exists():
    missing = []
    for p in SOURCES:
        for m in re.finditer(r"docs/([\w-]+\.md)", p.read_text(encoding="utf-8")):
            if not (ROOT / "docs" / m.group(1)).exists():
                missing.append(f"{p.relative_to(ROOT)}: docs/{m.group(1)}")
    assert not missing, missing


@pytest.mark.parametrize(
    "page",
    [ROOT / "README.md", ROOT / "examples" / "README.md", *sorted((ROOT / "docs").glob("*.md"))],
    ids=lambda p: p.name,
)
def test_relative_links_resolve(page):
    text = page.read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        assert (page.parent / target).exists(), f"{page.name}: broken link {target}"


def test_the_index_lists_every_page():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for page in (ROOT / "docs").glob("*.md"):
        if page.name != "index.md":
            assert f"]({page.name})" in index, page.name

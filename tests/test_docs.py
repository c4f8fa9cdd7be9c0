"""The documentation's links resolve and its pages stay short (pure Python, no simulation).

Every relative link of README.md, docs/*.md, decks/README.md and tests/README.md must name a file or
directory that exists (http(s) and mailto links and pure #anchors are not checked; a #fragment is
stripped); README.md is at most 16 kB and each docs/*.md page at most 20 kB, except the measurement
log docs/findings.md (1 kB = 1000 bytes).
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
KB = 1000
README_MAX = 16 * KB
PAGE_MAX = 20 * KB
NO_SIZE_LIMIT = {"findings.md"}

DOCS = sorted(
    [ROOT / "README.md", ROOT / "decks" / "README.md", ROOT / "tests" / "README.md", *(ROOT / "docs").glob("*.md")]
)

FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1", re.DOTALL)
# [text](target) and ![alt](target), with an optional title: (target "title")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
EXTERNAL = re.compile(r"^(?:https?:|mailto:)", re.IGNORECASE)


def relative_links(text: str) -> list[str]:
    """The relative link targets of a Markdown text, outside code blocks and code spans."""
    text = CODE_SPAN.sub("", FENCE.sub("", text))
    targets = []
    for target in LINK.findall(text):
        if EXTERNAL.match(target) or target.startswith("#"):
            continue
        targets.append(target.split("#", 1)[0])
    return targets


def test_the_pages_exist():
    assert (ROOT / "README.md").is_file()
    assert len([p for p in DOCS if p.parent.name == "docs"]) >= 10, "docs/ holds the study pages"


@pytest.mark.parametrize("page", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    broken = [t for t in relative_links(page.read_text(encoding="utf-8")) if not (page.parent / t).exists()]
    assert not broken, f"{page.relative_to(ROOT)}: links to missing files: {broken}"


def test_readme_is_a_front_page():
    size = (ROOT / "README.md").stat().st_size
    assert size <= README_MAX, f"README.md is {size} bytes, more than {README_MAX}"


@pytest.mark.parametrize("page", [p for p in DOCS if p.parent.name == "docs" and p.name not in NO_SIZE_LIMIT],
                         ids=lambda p: p.name)
def test_a_docs_page_is_at_most_20_kb(page):
    size = page.stat().st_size
    assert size <= PAGE_MAX, f"docs/{page.name} is {size} bytes, more than {PAGE_MAX}: move its measurement log to docs/findings.md"


def test_the_link_finder_sees_what_a_reader_follows():
    text = """[a](docs/a.md) ![f](figures/x.png "title") [b](https://example.org) [c](#top) [d](e.md#part)
`[not](code.md)`
```
[not](fenced.md)
```
[e [with] brackets](f.md) <mailto:x@y.z> [m](mailto:x@y.z)"""
    assert relative_links(text) == ["docs/a.md", "figures/x.png", "e.md", "f.md"]

"""The README is a front page: small, its set-up commands shown, every relative link live.

The same link check covers the docs' Results pages, which hold the tables the front page
leaves out. A link resolves when its file exists relative to the page; when it points at
a Markdown file with ``#anchor``, that file must have a heading with that anchor (the
slug Python-Markdown's ``toc`` gives it, as on the docs site).
"""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
RESULTS = sorted((REPO / "docs" / "results").glob("*.md"))
MAX_BYTES = 12 * 1024
"""The README's size limit [bytes]."""

FENCE = re.compile(r"^(```|~~~).*?^\1\s*$", re.M | re.S)
CODE_SPAN = re.compile(r"(`+)(?:(?!\n[ \t]*\n).)+?\1", re.S)
INLINE_LINK = re.compile(
    r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^()\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEF = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", re.M)
HTML_SRC = re.compile(r"<(?:img|a)\b[^>]*?\b(?:src|href)=\"([^\"]+)\"", re.I)
HEADING = re.compile(r"^#{1,6}[ \t]+(.+?)[ \t#]*$", re.M)


def _prose(text: str) -> str:
    """The Markdown without fenced blocks and code spans (links there are not links)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slugify(heading: str) -> str:
    """The anchor of a heading, as Python-Markdown's ``toc`` extension makes it."""
    text = re.sub(r"`([^`]*)`", r"\1", heading)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors(path: Path) -> set[str]:
    """Every heading anchor of a Markdown file (outside fenced blocks)."""
    text = FENCE.sub("", path.read_text(encoding="utf-8"))
    return {slugify(m.group(1)) for m in HEADING.finditer(text)}


def relative_links(path: Path) -> list[str]:
    """Every link and image target of a Markdown page that is not a URL."""
    text = _prose(path.read_text(encoding="utf-8"))
    targets = [m.group(1) for m in INLINE_LINK.finditer(text)]
    targets += REFERENCE_DEF.findall(text) + HTML_SRC.findall(text)
    return [t for t in targets if not re.match(r"^[a-z][a-z0-9+.-]*:", t, re.I)]


def broken_links(path: Path) -> list[str]:
    """The relative links of a page whose file, or Markdown heading, does not exist."""
    broken = []
    for target in relative_links(path):
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        if not dest.exists():
            broken.append(target)
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(target)
    return broken


def test_readme_is_under_12_kb():
    size = README.stat().st_size
    assert size < MAX_BYTES, f"README.md is {size} bytes; a front page stays under {MAX_BYTES}"


def test_readme_shows_the_two_setup_commands():
    blocks = "\n".join(m.group(0) for m in FENCE.finditer(README.read_text(encoding="utf-8")))
    for command in ("make demo", "make test"):
        assert re.search(rf"^{command}(\s|$)", blocks, re.M), f"README.md does not show `{command}`"


def test_readme_links_and_images_resolve():
    links = relative_links(README)
    assert len(links) >= 10, links
    assert any(t.endswith(".png") for t in links), "README.md shows no figure"
    assert any(t.startswith("docs/results/") for t in links), "README.md does not link the results"
    assert not broken_links(README), f"README.md: broken links {broken_links(README)}"


@pytest.mark.parametrize("page", RESULTS, ids=lambda p: p.name)
def test_results_page_links_resolve(page):
    assert not broken_links(page), f"{page.relative_to(REPO)}: broken links {broken_links(page)}"


def test_results_pages_exist():
    assert {p.name for p in RESULTS} >= {"index.md", "table-ii.md"}


def test_a_broken_link_is_found(tmp_path):
    (tmp_path / "there.md").write_text("# A heading\n\ntext\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text(
        "[ok](there.md) [ok](there.md#a-heading) ![missing](figures/none.png)\n"
        "[bad anchor](there.md#no-such-heading) [web](https://example.org/x.md)\n"
        "`[in code](nowhere.md)`\n\n```\n[in a block](nowhere.md)\n```\n",
        encoding="utf-8")
    assert broken_links(page) == ["figures/none.png", "there.md#no-such-heading"]


@pytest.mark.parametrize(("heading", "slug"), [
    ("Headline: the seed's Table II", "headline-the-seeds-table-ii"),
    ("The preview policy `pretrained-preview`", "the-preview-policy-pretrained-preview"),
    ("Comfort (ISO 2631-1)", "comfort-iso-2631-1"),
])
def test_slugify_matches_the_docs_site(heading, slug):
    assert slugify(heading) == slug

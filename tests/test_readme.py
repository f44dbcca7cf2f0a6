"""The README is for users: short, the two fresh-machine commands on its first screen, every link
live, and every block a generator rewrites still marked."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from study.pipeline.config import PROJECT_ROOT
from study.report import headline

README = PROJECT_ROOT / "README.md"
MAX_LINES = 220
FIRST_SCREEN = 40  # lines a reader sees before scrolling
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)|<(?:img|a)\s[^>]*?(?:src|href)=\"([^\"]+)\"")
HEADING = re.compile(r"^#+\s+(.+?)\s*$", re.MULTILINE)


def anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def broken_links(page: Path) -> list[str]:
    """Each relative link (or image) of a Markdown page whose file, or heading anchor, is missing."""
    broken = []
    for match in LINK.finditer(page.read_text(encoding="utf-8")):
        target = match.group(1) or match.group(2)
        if re.match(r"[a-z]+:", target):  # https:, mailto: - not a file of the repository
            continue
        path, _, fragment = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if PROJECT_ROOT.resolve() not in (file, *file.parents):
            broken.append(f"{page.name}: {target} (outside the repository)")
        elif not file.exists():
            broken.append(f"{page.name}: {target} (no such file)")
        elif fragment and file.suffix == ".md":
            anchors = {anchor(h) for h in HEADING.findall(file.read_text(encoding="utf-8"))}
            if fragment not in anchors:
                broken.append(f"{page.name}: {target} (no heading #{fragment} in {file.name})")
    return broken


def test_the_readme_is_short_and_opens_with_the_two_commands() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_LINES, f"README.md has {len(lines)} lines: move detail to docs/"
    first = "\n".join(lines[:FIRST_SCREEN])
    for command in ("make paper", "make test"):
        assert re.search(rf"^{command}\b", first, re.MULTILINE), f"{command} left the README's first screen"


@pytest.mark.parametrize(
    "page", [README, *sorted((PROJECT_ROOT / "docs").glob("*.md"))], ids=lambda p: p.name
)
def test_every_relative_link_resolves(page: Path) -> None:
    assert not broken_links(page)


def test_the_link_check_sees_a_missing_file_a_missing_heading_and_a_way_out(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "repo"
    root.mkdir()
    monkeypatch.setattr(f"{__name__}.PROJECT_ROOT", root)
    (tmp_path / "elsewhere.md").write_text("# Not ours\n")
    (root / "other.md").write_text("# The other page\n\n## Its `second` part\n")
    page = root / "page.md"
    page.write_text(
        '[ok](other.md) [ok](other.md#its-second-part) [web](https://x.org/a) <img src="gone.png">\n'
        "[gone](docs/none.md) [bad anchor](other.md#nowhere) [outside](../elsewhere.md)\n"
    )
    assert broken_links(page) == [
        "page.md: gone.png (no such file)",
        "page.md: docs/none.md (no such file)",
        "page.md: other.md#nowhere (no heading #nowhere in other.md)",
        "page.md: ../elsewhere.md (outside the repository)",
    ]


def test_every_generated_block_keeps_its_markers_in_order() -> None:
    text = README.read_text(encoding="utf-8")
    marks = [
        (headline.START, headline.END),
        (headline.MAP_START, headline.MAP_END),
        (headline.LENGTH_START, headline.LENGTH_END),
        (headline.READ_START, headline.READ_END),
    ]
    for start, end in marks:
        assert text.count(start) == 1 and text.count(end) == 1, f"{start} ... {end}: each exactly once"
        assert text.index(start) < text.index(end), f"{start} comes after {end}"

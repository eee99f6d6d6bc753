"""Every relative link and every repository path the README and docs/ name resolves."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)
# Folders of the repository a page may name in a code span (outputs such as results/ or runs/
# are made by the commands and are not checked).
TRACKED = ("docs/", "tests/", "racooper_sumo/", "sumo_scenarios/", "notebooks/")
FIGURE = re.compile(r"^[\w*]+\.(?:png|csv|txt)$")
GYM_ID = re.compile(r"^[\w/]+-v\d+$")


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    found = set()
    for line in FENCE.sub("", page.read_text()).splitlines():
        match = re.match(r"^#{1,6} (.+)$", line)
        if not match:
            continue
        slug = github_anchor(match.group(1))
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def _exists(pattern: str) -> bool:
    pattern = pattern.rstrip("/.,;:")
    if any(c in pattern for c in "*?["):
        return any(ROOT.glob(pattern))
    return (ROOT / pattern).exists()


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_resolve(page):
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"^[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        resolved = (page.parent / path) if path else page
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: no heading with anchor #{anchor}")
    assert not broken, f"{page.name}: " + "; ".join(broken)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_named_repository_paths_exist(page):
    text = page.read_text()
    missing = []
    for span in CODE_SPAN.findall(FENCE.sub("", text)):
        span = span.strip()
        if " " in span or GYM_ID.match(span):
            continue
        if span.startswith(TRACKED):
            if not _exists(span):
                missing.append(span)
        elif FIGURE.match(span) and "docs/figures" in text:
            if not _exists(f"docs/figures/{span}"):
                missing.append(f"docs/figures/{span}")
    assert not missing, f"{page.name} names paths that do not exist: {', '.join(missing)}"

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
GYM_ID = re.compile(r"^[\w/<>-]+-v\d+$")  # racooper_sumo/RACooper-Paper-v0, -<Name>-v0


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


# The pages a reader meets first stay a reference, not a log: superseded text moves to
# docs/history.md (verbatim, under its date) instead of growing these.
LINE_LIMITS = {"README.md": 200, "docs/benchmarks.md": 200, "docs/results.md": 800}
FIGURE_NAME = re.compile(r"^[\w*.-]+\.(?:png|csv|txt)$")
CITATION = re.compile(r"results\.md\)?,\s*\"([^\"]+)\"")


@pytest.mark.parametrize("name", sorted(LINE_LIMITS))
def test_reference_pages_stay_short(name):
    lines = len((ROOT / name).read_text().splitlines())
    assert lines <= LINE_LIMITS[name], (
        f"{name} has {lines} lines, at most {LINE_LIMITS[name]}: move what a newer number "
        "replaced to docs/history.md"
    )


def test_every_figure_results_names_exists():
    """Each figure file results.md links or names (`docs/figures/NAME`, or a bare file name in a
    code span) is in docs/figures; a pattern must match at least one file."""
    text = (ROOT / "docs" / "results.md").read_text()
    prose = FENCE.sub("", text)
    named = {
        target.removeprefix("figures/")
        for target in LINK.findall(text)
        if target.startswith("figures/")
    }
    named |= set(re.findall(r"docs/figures/([\w*.-]+)", text))
    named |= {span.strip() for span in CODE_SPAN.findall(prose) if FIGURE_NAME.match(span.strip())}
    named = {name.rstrip(".,;:") for name in named}
    assert len(named) >= 20, f"found only {sorted(named)}: has the page's form changed?"
    figures = ROOT / "docs" / "figures"
    missing = sorted(
        name
        for name in named
        if not (any(figures.glob(name)) if "*" in name else (figures / name).is_file())
    )
    assert not missing, f"results.md names figures that are not in docs/figures: {missing}"


def test_sections_cited_by_name_exist():
    """Code and docs cite results.md sections by name ("docs/results.md, \"the regime map and
    the rule that chooses the default\""); each name is (the start of, or in) a heading there."""
    headings = [
        " ".join(line.lstrip("#").split()).lower()
        for line in FENCE.sub("", (ROOT / "docs" / "results.md").read_text()).splitlines()
        if re.match(r"^#{1,6} ", line)
    ]
    sources = [*sorted((ROOT / "racooper_sumo").rglob("*.py")), *PAGES]
    broken, found = [], 0
    for source in sources:
        if source.name in ("results.md", "history.md"):
            continue  # results.md's own "above"/"below"; history.md quotes the page as it was
        for cited in CITATION.findall(source.read_text()):
            found += 1
            name = " ".join(cited.split()).lower()
            if not any(name in heading for heading in headings):
                broken.append(f"{source.relative_to(ROOT)}: {cited!r}")
    assert found >= 5, f"only {found} citations of results.md found: has their form changed?"
    assert not broken, "results.md has no heading for: " + "; ".join(broken)

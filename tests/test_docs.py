"""The docs site's sources: the README stays a front page, the API reference covers the public API,
and the nav lists every page. (`mkdocs build --strict`, run by .ci/run, checks links and names.)"""

from __future__ import annotations

import re
from pathlib import Path

import raytracer

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
MAX_README_LINES = 150  # issue 29: the README is the front page, the detail lives in docs/


def test_the_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= MAX_README_LINES, f"README.md has {len(lines)} lines; move detail into a docs/ page"
    for heading in ("## Set up and run", "## From Python", "## Tests"):  # .ci/readme_blocks.py runs these
        assert heading in lines, f"README.md lost its {heading!r} section, which CI runs"


def _documented() -> set[str]:
    """Dotted paths docs/api-reference.md renders: `::: path` lines and their `members: [...]`."""
    found: set[str] = set()
    current = ""
    for line in (DOCS / "api-reference.md").read_text().splitlines():
        if m := re.match(r"::: ([\w.]+)$", line):
            current = m[1]
            found.add(current)
        elif m := re.match(r"\s+members: \[(.*)\]$", line):
            found |= {f"{current}.{name.strip()}" for name in m[1].split(",")}
    return found


def test_every_public_name_is_in_the_api_reference():
    documented = _documented()
    missing = []
    for name in raytracer.__all__:
        obj = getattr(raytracer, name)
        path = f"{obj.__module__}.{obj.__qualname__}"
        if path not in documented:
            missing.append(f"raytracer.{name} ({path})")
    assert not missing, f"add to docs/api-reference.md: {', '.join(missing)}"


def test_the_nav_lists_every_page_and_only_pages_that_exist():
    config = (ROOT / "mkdocs.yml").read_text()
    nav = re.findall(r"^\s+- (?:[^:#\n]+: )?([\w./-]+\.md)\s*$", config.split("\nnav:", 1)[1], re.M)
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md") if "data" not in p.parts}
    assert "index.md" in nav and not (DOCS / "index.md").exists(), "index.md is README.md (docs/hooks)"
    assert sorted(pages - set(nav)) == [], "pages missing from mkdocs.yml's nav"
    assert sorted(set(nav) - pages - {"index.md"}) == [], "nav entries with no page in docs/"

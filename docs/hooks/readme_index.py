"""mkdocs hook: the site's front page is README.md itself, so the two cannot drift apart.

README links into the site as `docs/page.md` and `docs/images/x.png` (paths that work on a git host);
in the site those files sit at the root of docs/, so the prefix is dropped.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.structure.files import File, Files

README = Path(__file__).resolve().parents[2] / "README.md"
_DOCS_LINK = re.compile(r"\]\(docs/")  # a Markdown link or image into docs/


def index_markdown(text: str) -> str:
    """README.md as the site's index.md."""
    return _DOCS_LINK.sub("](", text)


def on_files(files: Files, config) -> Files:
    files.append(File.generated(config, "index.md", content=index_markdown(README.read_text(encoding="utf-8"))))
    return files

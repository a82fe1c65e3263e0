"""Print a README section's code blocks, as written: `python .ci/readme_blocks.py "Set up and run"`.

Indented (4-space) blocks come out as shell lines, a ```python block as Python; CI runs them.
"""

from __future__ import annotations

import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def blocks(heading: str) -> list[str]:
    """The code blocks under `## heading`, up to the next `## ` heading."""
    lines = README.read_text().splitlines()
    start = lines.index(f"## {heading}") + 1
    end = next((i for i in range(start, len(lines)) if lines[i].startswith("## ")), len(lines))
    found: list[list[str]] = []
    fenced = indented = False
    for line in lines[start:end]:
        if line.startswith("```"):
            fenced = not fenced and line.strip() == "```python"
            if fenced:
                found.append([])
        elif fenced:
            found[-1].append(line)
        elif line.startswith("    "):
            if not indented:
                found.append([])
            found[-1].append(line[4:])
            indented = True
        elif line.strip():
            indented = False  # prose ends an indented block; a blank line does not
    return ["\n".join(block) + "\n" for block in found]


if __name__ == "__main__":
    heading, index = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else None
    got = blocks(heading)
    print("".join(got) if index is None else got[index], end="")

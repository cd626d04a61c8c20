"""What the benchmark scripts share: a table's lines printed and written to its file."""

from __future__ import annotations

from pathlib import Path


def emit(lines: list[str], out: Path) -> str:
    """``lines`` as one text: printed, and written to ``out`` (its folder made); the text."""
    text = "\n".join(lines) + "\n"
    print(text)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    return text

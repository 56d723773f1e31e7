"""Reading line-based text formats (OBJ, MTL): the file's text, its logical lines, numbers on a line.

Errors name the file and the line (docs/errors.md).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import PhotometriaError

__all__ = ["read_text", "logical_lines", "floats"]


def read_text(path: Path, what: str) -> str:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise PhotometriaError(f"cannot read the {what}: {e.strerror or e}", f"a readable {what}", file=path) from None
    if b"\x00" in data:
        raise PhotometriaError(f"not a text {what} (binary data)", f"a text {what}", file=path)
    return data.decode("utf-8", errors="replace")


def logical_lines(text: str):
    """(line number, stripped content) pairs, comments removed, backslash continuations joined."""
    pending, pending_no = "", 0
    for no, line in enumerate(text.splitlines(), start=1):
        hash_at = line.find("#")
        if hash_at >= 0:
            line = line[:hash_at]
        line = line.strip()
        if line.endswith("\\"):
            if not pending:
                pending_no = no
            pending += line[:-1] + " "
            continue
        if pending:
            line, no = pending + line, pending_no
            pending = ""
        if line:
            yield no, line
    if pending.strip():
        yield pending_no, pending.strip()


def floats(tokens, count: int, path, line: int, what: str) -> list[float]:
    if len(tokens) < count:
        raise PhotometriaError(f"{what} has {len(tokens)} of {count} numbers", f"{what} with {count} numbers",
                               file=path, line=line)
    try:
        return [float(t) for t in tokens[:count]]
    except ValueError:
        raise PhotometriaError(f"cannot read {what} {' '.join(tokens[:count])!r}", "numbers", file=path, line=line) from None

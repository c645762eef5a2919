"""User-code regions in generated files, and the hash of a file's generated part.

A region is the lines between ``# region user: <id>`` and ``# endregion``; its
body belongs to the user and survives regeneration. Everything else is the
*generated part*, whose hash the generator records, so that a hand edit outside
the regions is detected and refused (unless forced).
"""

from __future__ import annotations

import hashlib
import re

__all__ = ["parse_regions", "strip_regions", "fill_regions", "generated_hash", "render_orphans", "RegionError"]

_OPEN = re.compile(r"^[ \t]*# region user: (?P<id>[A-Za-z0-9_.\-]+)[ \t]*$")
_CLOSE = re.compile(r"^[ \t]*# endregion\b.*$")


class RegionError(ValueError):
    """Unbalanced or duplicated region markers."""


def _scan(text: str) -> list[tuple[str, int, int]]:
    """(id, index of the first body line, index of the end marker), by line index."""
    lines = text.splitlines(keepends=True)
    found: list[tuple[str, int, int]] = []
    current: tuple[str, int] | None = None
    seen: set[str] = set()
    for i, line in enumerate(lines):
        m = _OPEN.match(line.rstrip("\r\n"))
        if m:
            if current is not None:
                raise RegionError(f"line {i + 1}: region '{m['id']}' opens inside region '{current[0]}'")
            if m["id"] in seen:
                raise RegionError(f"line {i + 1}: region '{m['id']}' appears twice")
            seen.add(m["id"])
            current = (m["id"], i + 1)
        elif _CLOSE.match(line.rstrip("\r\n")):
            if current is None:
                raise RegionError(f"line {i + 1}: '# endregion' without a region")
            found.append((current[0], current[1], i))
            current = None
    if current is not None:
        raise RegionError(f"region '{current[0]}' is not closed")
    return found


def parse_regions(text: str) -> dict[str, str]:
    """Region id -> body text (the lines between the markers)."""
    lines = text.splitlines(keepends=True)
    return {rid: "".join(lines[a:b]) for rid, a, b in _scan(text)}


def strip_regions(text: str) -> str:
    """The generated part: the text with every region body removed."""
    lines = text.splitlines(keepends=True)
    out: list[str] = []
    last = 0
    for _, a, b in _scan(text):
        out.extend(lines[last:a])
        last = b
    out.extend(lines[last:])
    return "".join(out)


def fill_regions(text: str, bodies: dict[str, str]) -> tuple[str, dict[str, str]]:
    """Put the kept ``bodies`` into the regions of ``text``; return the text and the
    bodies whose region no longer exists (the orphans)."""
    lines = text.splitlines(keepends=True)
    out: list[str] = []
    last = 0
    used: set[str] = set()
    for rid, a, b in _scan(text):
        out.extend(lines[last:a])
        if rid in bodies:
            out.append(bodies[rid])
            used.add(rid)
        else:
            out.extend(lines[a:b])
        last = b
    out.extend(lines[last:])
    orphans = {rid: body for rid, body in bodies.items() if rid not in used and body.strip()}
    return "".join(out), orphans


def generated_hash(text: str) -> str:
    """SHA-256 of the generated part (line endings normalised)."""
    part = strip_regions(text).replace("\r\n", "\n")
    return hashlib.sha256(part.encode("utf-8")).hexdigest()


def render_orphans(source: str, orphans: dict[str, str]) -> str:
    """The text kept in ``<file>.orphaned`` for regions whose anchor disappeared."""
    out = [f"# User code from {source} whose region no longer exists in the generated file.\n"]
    for rid in sorted(orphans):
        body = orphans[rid]
        out.append(f"# region user: {rid}\n{body}{'' if body.endswith(chr(10)) else chr(10)}# endregion\n")
    return "".join(out)

"""Graphviz: DOT text to SVG, where the ``dot`` program is installed (Debian package ``graphviz``)."""

from __future__ import annotations

import shutil
import subprocess

__all__ = ["render_svg", "FAST_LAYOUT"]

#: bounds on dot's network-simplex ranking and crossing minimisation: the Cranfield AND/OR
#: graph (174 nodes, 702 hyperarcs) lays out in about 2 s instead of 16 s, still readable
FAST_LAYOUT = ("-Gnslimit=1", "-Gnslimit1=1", "-Gmclimit=0.1")


def render_svg(dot_text: str, *, fast: bool = False, timeout: float = 120.0) -> tuple[bytes | None, str]:
    """(SVG bytes, "") or (None, why not): never raises for a missing or failing ``dot``."""
    dot = shutil.which("dot")
    if not dot:
        return None, "Graphviz 'dot' is not installed: no SVG"
    args = [dot, *(FAST_LAYOUT if fast else ()), "-Tsvg"]
    try:
        proc = subprocess.run(args, input=dot_text.encode(), capture_output=True, check=False, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"dot took longer than {timeout:g} s: no SVG"
    if proc.returncode != 0:
        return None, f"dot failed: {proc.stderr.decode(errors='replace').strip()}"
    return proc.stdout, ""

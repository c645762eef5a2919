"""``highlap examples``: list the shipped example assemblies, or copy one out to start from.

The examples ship inside the package (``highlap_mde/_data/examples/`` in a wheel), where
a user does not look. ``highlap examples NAME -o DIR`` copies one into ``DIR`` (default
``./NAME``) together with the ``.ecore`` files in ``DIR/metamodel/``; the copied model's
``xsi:schemaLocation`` is pointed at that copy, so Eclipse's reflective editor opens it
there as it opens the shipped one. Existing files are never overwritten.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from highlap_mde._resources import data_dir
from highlap_mde.commands._common import Log, Outcome, UsageError
from highlap_mde.errors import Diagnostic, HighlapError
from highlap_mde.model.resource import write_atomic

__all__ = ["shipped_examples", "copy_example", "COMMAND"]

NAME = "examples"
HELP = "list the shipped example assemblies, or copy one out (highlap examples NAME -o DIR) to start from"

#: how a shipped model names the metamodel folder (examples/<name>/ -> metamodel/)
_SHIPPED_SCHEMA = "../../metamodel/"
_COPIED_SCHEMA = "metamodel/"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME", nargs="?", help="the example to copy out (omit it to list them)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="the folder that receives the example's files and metamodel/ (default: ./NAME)")


def _summary(folder: Path) -> str:
    """The example's title: the first heading of its README.md."""
    readme = folder / "README.md"
    if readme.is_file():
        for line in readme.read_text(encoding="utf-8").splitlines():
            if line.startswith("#"):
                return line.lstrip("# ").strip()
    return ""


def shipped_examples() -> dict[str, Path]:
    """The shipped examples by name: every folder ``<name>/`` holding ``<name>.assembly.xmi``."""
    root = data_dir("examples")
    return {d.name: d for d in sorted(root.iterdir())
            if d.is_dir() and (d / f"{d.name}.assembly.xmi").is_file()}


def copy_example(name: str, dest: Path) -> list[Path]:
    """Copy the example ``name`` into ``dest`` with the metamodel in ``dest/metamodel``;
    returns the files written. Nothing is written when any of them exists already."""
    examples = shipped_examples()
    if name not in examples:
        raise UsageError(f"no example '{name}'; the examples are: {', '.join(examples)}")
    files: dict[Path, bytes] = {}
    for src in sorted(p for p in examples[name].rglob("*") if p.is_file()):
        data = src.read_bytes()
        if src.suffix == ".xmi":
            data = data.replace(f'"{_SHIPPED_SCHEMA}'.encode(), f'"{_COPIED_SCHEMA}'.encode()) \
                .replace(f" {_SHIPPED_SCHEMA}".encode(), f" {_COPIED_SCHEMA}".encode())
        files[dest / src.relative_to(examples[name])] = data
    for ecore in sorted(data_dir("metamodel").glob("*.ecore")):
        files[dest / "metamodel" / ecore.name] = ecore.read_bytes()
    existing = [p for p in files if p.exists()]
    if existing:
        problems = [Diagnostic(str(p), 0, "error", "exists already: not overwritten; choose another folder with -o")
                    for p in existing]
        raise HighlapError(f"{len(existing)} file(s) exist already in {dest}; nothing was copied",
                           str(existing[0]), diagnostics=problems)
    for path, data in files.items():
        write_atomic(path, data)
    return list(files)


def run(args: argparse.Namespace, log: Log) -> Outcome:
    examples = shipped_examples()
    if not args.name:
        listed = [{"name": n, "title": _summary(d), "model": str(d / f"{n}.assembly.xmi")}
                  for n, d in examples.items()]
        lines = [f"{e['name']}: {e['title']}" for e in listed]
        lines.append("copy one out with: highlap examples NAME -o DIR")
        return Outcome({"ok": True, "examples": listed}, "\n".join(lines), 0)
    dest = Path(args.output) if args.output else Path(args.name)
    written = copy_example(args.name, dest)
    model = dest / f"{args.name}.assembly.xmi"
    text = f"copied the example '{args.name}' to {dest} ({len(written)} files); try: highlap run {model}"
    return Outcome({"ok": True, "name": args.name, "model": str(model), "files": [str(p) for p in written]},
                   text, 0)


COMMAND = (NAME, HELP, add_arguments, run)

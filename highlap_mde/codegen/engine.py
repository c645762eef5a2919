"""The generator engine: a :class:`Generator` per target owns :class:`Task` s, each
making one artefact per element from one template (after pyecoregen/pymultigen);
:func:`write_artefacts` writes them incrementally and atomically, keeps user-code
regions, and refuses files whose generated part was edited by hand. The targets
are registered by name in :mod:`highlap_mde.codegen.registry`.

Each output folder holds ``.highlap-generated.json``: for every generated file its
target and the hash of its generated part. That record tells which files the
generator owns, which were hand-edited, and which to remove when a target no
longer produces them.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from highlap_mde import __version__
from highlap_mde.codegen.regions import (
    RegionError,
    fill_regions,
    generated_hash,
    parse_regions,
    render_orphans,
)
from highlap_mde.codegen.templates import environment
from highlap_mde.errors import CodegenError, Diagnostic
from highlap_mde.model.resource import free_name, write_atomic

__all__ = [
    "Task",
    "single",
    "Generator",
    "Artefact",
    "GenerationResult",
    "MANIFEST",
    "write_artefacts",
    "plan_writes",
    "WritePlan",
]

MANIFEST = ".highlap-generated.json"


@dataclass(frozen=True)
class Artefact:
    """One file a task made: its path relative to the output folder and its text."""

    path: str
    text: str
    target: str


class Task:
    """Makes one artefact per element from ``template_name`` (pymultigen's task).

    The base class owns :meth:`artefacts`; a task says only what differs, through
    the hooks: :meth:`elements` (what it makes a file for: the root by default),
    :meth:`filename_for_element` (``path`` by default), :meth:`create_template_context`
    and, for an artefact that no template makes, :meth:`render`.
    """

    template_name: str = ""
    #: the file of a task that makes one artefact, relative to the target's folder
    path: str = ""

    def __init__(self, generator: Generator) -> None:
        self.generator = generator

    def elements(self, root: Any, **context: Any) -> Iterable[Any]:
        """The elements this task makes an artefact for (the root by default)."""
        return [root]

    def filename_for_element(self, element: Any, **context: Any) -> str:
        """The artefact's path relative to the target's folder (:attr:`path` by default)."""
        if not self.path:
            raise NotImplementedError(f"{type(self).__name__} names no path for its artefacts")
        return self.path

    def create_template_context(self, element: Any, **context: Any) -> dict[str, Any]:
        """What the template sees for ``element``: the target's context and ``element``."""
        return {"element": element, **context}

    def render(self, element: Any, **context: Any) -> str:
        """The artefact's text: the template rendered with :meth:`create_template_context`."""
        ctx = self.create_template_context(element, **context)
        return self.format(environment(self.generator.target).get_template(self.template_name).render(**ctx))

    def format(self, text: str) -> str:
        """The post-step on the rendered text (pymultigen's formatter hook): as it is here."""
        return text

    def artefacts(self, root: Any, **context: Any) -> Iterator[Artefact]:
        """One artefact per element, in the order of :meth:`elements`."""
        for element in self.elements(root, **context):
            yield Artefact(self.filename_for_element(element, **context), self.render(element, **context),
                           self.generator.target)


def single(template_name: str, path: str, base: type[Task] = Task) -> type[Task]:
    """The task that renders ``template_name`` once, for the root, into ``path``
    (a subclass of ``base``, e.g. a task with a formatter post-step)."""
    return type(f"Single({path})", (base,), {"template_name": template_name, "path": path,
                                             "__doc__": f"``{path}`` from ``{template_name}``."})


class Generator:
    """A target: a named list of tasks writing into one output folder."""

    target: str = ""
    description: str = ""
    tasks: tuple[type[Task], ...] = ()

    def __init__(self, shared: dict[Any, Any] | None = None) -> None:
        #: what the generators of one run share (computed contexts)
        self.shared: dict[Any, Any] = shared if shared is not None else {}

    def folder(self, root: Any) -> str:
        """The output folder (below ``-o DIR``): the program's name by default."""
        return str(root.name)

    def context(self, root: Any, source: str) -> dict[str, Any]:
        """What every template of this target sees."""
        return {"source": source, "generator": f"highlap-mde {__version__}", "target": self.target,
                "version": __version__}

    def artefacts(self, root: Any, source: str) -> list[Artefact]:
        ctx = self.context(root, source)
        out: list[Artefact] = []
        for task_class in self.tasks:
            out.extend(task_class(self).artefacts(root, **ctx))
        return out


@dataclass
class GenerationResult:
    """What a generation did: every file it produced and the counts."""

    files: list[str] = field(default_factory=list)
    written: list[str] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)
    orphaned: list[str] = field(default_factory=list)
    #: hand-edited files that --force overwrote or removed, kept as ``<file>.orig``
    kept: list[str] = field(default_factory=list)

    def merge(self, other: GenerationResult) -> None:
        for name in ("files", "written", "unchanged", "removed", "orphaned", "kept"):
            getattr(self, name).extend(getattr(other, name))

    def as_dict(self) -> dict[str, Any]:
        return {"files": list(self.files), "written": len(self.written), "unchanged": len(self.unchanged),
                "removed": len(self.removed), "orphaned": list(self.orphaned), "kept": list(self.kept)}


def _read_manifest(folder: Path) -> dict[str, dict[str, str]]:
    path = folder / MANIFEST
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return {str(k): dict(v) for k, v in data.get("files", {}).items()}
    except (ValueError, AttributeError) as exc:
        raise CodegenError(f"the generation record is damaged: {exc}; delete it and rerun with --force",
                           str(path)) from exc


def _manifest_text(entries: dict[str, dict[str, str]]) -> str:
    doc = {"generator": "highlap-mde", "files": {k: entries[k] for k in sorted(entries)}}
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


@dataclass
class WritePlan:
    """What :func:`plan_writes` decided for one folder; :meth:`apply` carries it out."""

    folder: Path
    result: GenerationResult
    writes: list[tuple[Path, str]]
    orphan_writes: dict[Path, str]
    removals: list[Path]
    manifest: str
    #: hand-edited files (path -> its text) to keep as ``<file>.orig`` before --force overwrites them
    backups: dict[Path, str] = field(default_factory=dict)

    def apply(self) -> GenerationResult:
        result = self.result
        for path, old in sorted(self.backups.items()):
            kept = free_name(path.with_name(path.name + ".orig"))
            write_atomic(kept, old.encode("utf-8"))
            result.kept.append(str(kept))
        for path, text in self.writes:
            write_atomic(path, text.encode("utf-8"))
            result.written.append(str(path))
        for opath, text in sorted(self.orphan_writes.items()):
            write_atomic(opath, text.encode("utf-8"))
            result.orphaned.append(str(opath))
        for path in self.removals:
            os.unlink(path)
            result.removed.append(str(path))
            parent = path.parent
            while parent != self.folder and parent.is_dir() and not any(parent.iterdir()):
                parent.rmdir()
                parent = parent.parent
        mpath = self.folder / MANIFEST
        if not mpath.exists() or mpath.read_text(encoding="utf-8") != self.manifest:
            write_atomic(mpath, self.manifest.encode("utf-8"))
        return result


def first_difference(old: str, new: str) -> tuple[int, str]:
    """(1-based line number in ``old``, that line) of the first line where ``old``
    differs from ``new``; (0, "") when they are equal."""
    a, b = old.splitlines(), new.splitlines()
    for k, (x, y) in enumerate(zip(a, b, strict=False), start=1):
        if x != y:
            return k, x
    if len(a) == len(b):
        return 0, ""
    k = min(len(a), len(b)) + 1
    return k, a[k - 1] if k <= len(a) else ""


def _edited_line(old: str, fresh: str) -> tuple[int, str]:
    """Where the hand edit of ``old`` starts: its first line that differs from the
    fresh generation with the user regions of ``old`` put back (the generated text
    of the last run is not kept, so a model change since then shows up here too)."""
    try:
        expected, _ = fill_regions(fresh, parse_regions(old))
    except RegionError:
        expected = fresh
    line, text = first_difference(old, expected)
    return (line or 1), text


def _region_line(exc: RegionError) -> int:
    m = re.match(r"line (\d+):", str(exc))
    return int(m.group(1)) if m else 1


def write_artefacts(folder: Path, artefacts: list[Artefact], targets_run: Iterable[str],
                    force: bool = False) -> GenerationResult:
    """Write ``artefacts`` into ``folder``: unchanged files untouched, user-code
    regions kept (orphans to ``<file>.orphaned``), files of ``targets_run`` that are
    no longer produced removed. Nothing is written when any file is refused."""
    return plan_writes(folder, artefacts, targets_run, force).apply()


def plan_writes(folder: Path, artefacts: list[Artefact], targets_run: Iterable[str],
                force: bool = False) -> WritePlan:
    """Decide every write, merge and removal of :func:`write_artefacts` without
    touching the folder; a refused file raises :class:`CodegenError` here."""
    result = GenerationResult()
    manifest = _read_manifest(folder)
    run = set(targets_run)
    problems: list[Diagnostic] = []
    writes: list[tuple[Path, str]] = []
    orphan_writes: dict[Path, str] = {}
    backups: dict[Path, str] = {}
    new_manifest = {k: v for k, v in manifest.items() if v.get("target") not in run}

    def owned(rel: str, text: str) -> bool:
        recorded = manifest.get(rel)
        try:
            return recorded is not None and recorded.get("sha256") == generated_hash(text)
        except RegionError:
            return False

    def orphan(path: Path, rel: str, bodies: dict[str, str]) -> None:
        if not bodies:
            return
        opath = path.with_name(path.name + ".orphaned")
        previous = orphan_writes.get(opath) or (opath.read_text(encoding="utf-8") if opath.exists() else "")
        add = render_orphans(rel, bodies)
        orphan_writes[opath] = previous + ("\n" if previous else "") + add

    seen: set[str] = set()
    for art in artefacts:
        if art.path in seen:
            raise CodegenError(f"two artefacts want the same file '{art.path}'", str(folder / art.path))
        seen.add(art.path)
        path = folder / art.path
        text = art.text
        if path.exists():
            old = path.read_text(encoding="utf-8")
            # a file that is what the generator makes now holds no edit, whatever the record says
            if old != text and not owned(art.path, old):
                if force:
                    backups[path] = old  # --force overwrites, and keeps the edit beside it
                else:
                    edited = art.path in manifest
                    why = ("its generated part was edited by hand" if edited
                           else "it was not written by the generator")
                    # only Python modules have user-code regions; a report or diagram is regenerated whole
                    hint = ("move hand-written code into a '# region user: <id>' block" if path.suffix == ".py"
                            else "move the file away to keep the edit")
                    line, content = _edited_line(old, text) if edited else (1, "")
                    where = f" (the first edited line: {content.strip()[:80]!r})" if edited else ""
                    problems.append(Diagnostic(str(path), line, "error",
                                               f"refusing to overwrite: {why}{where}; {hint}, or rerun with "
                                               f"--force (which keeps the edited file as {path.name}.orig)"))
                    continue
            try:
                text, orphans = fill_regions(text, parse_regions(old))
            except RegionError as exc:
                if not force:
                    problems.append(Diagnostic(str(path), _region_line(exc), "error",
                                               f"unbalanced user-code regions: {exc}"))
                    continue
                backups[path] = old
                orphans = {}
            orphan(path, art.path, orphans)
            if text == old:
                result.unchanged.append(str(path))
            else:
                writes.append((path, text))
        else:
            writes.append((path, text))
        result.files.append(str(path))
        new_manifest[art.path] = {"target": art.target, "sha256": generated_hash(art.text)}

    removals: list[Path] = []
    for rel, entry in sorted(manifest.items()):
        if entry.get("target") not in run or rel in seen:
            continue
        path = folder / rel
        if path.exists():
            old = path.read_text(encoding="utf-8")
            if not owned(rel, old):
                if not force:
                    problems.append(Diagnostic(str(path), 1, "error",
                                               "refusing to remove a file no longer generated: its generated part "
                                               "was edited by hand; move it away or rerun with --force (which "
                                               f"keeps it as {path.name}.orig)"))
                    continue
                backups[path] = old
            try:
                orphan(path, rel, {k: v for k, v in parse_regions(old).items() if v.strip()})
            except RegionError:
                pass
            removals.append(path)
    if problems:
        raise CodegenError(f"{len(problems)} file(s) refused", problems[0].file, 1, diagnostics=problems)
    return WritePlan(folder, result, writes, orphan_writes, removals, _manifest_text(new_manifest), backups)

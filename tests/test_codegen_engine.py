"""The generator engine: regions, hand-edit refusal, orphans, removal, counts, atomicity."""

from __future__ import annotations

from pathlib import Path

import pytest

from highlap_mde.codegen import MANIFEST, Artefact, write_artefacts
from highlap_mde.codegen.regions import (
    RegionError,
    fill_regions,
    generated_hash,
    parse_regions,
    strip_regions,
)
from highlap_mde.errors import CodegenError

TEXT = "a = 1\n# region user: one\n# endregion\nb = 2\n# region user: two\n# endregion\n"


def arts(text: str = TEXT, path: str = "m.py", target: str = "t") -> list[Artefact]:
    return [Artefact(path, text, target)]


def test_regions_parse_strip_fill() -> None:
    edited = TEXT.replace("# region user: one\n", "# region user: one\nmine = 3\n")
    assert parse_regions(edited) == {"one": "mine = 3\n", "two": ""}
    assert strip_regions(edited) == strip_regions(TEXT)
    assert generated_hash(edited) == generated_hash(TEXT)
    filled, orphans = fill_regions(TEXT.replace("two", "three"), parse_regions(edited))
    assert "mine = 3\n" in filled and orphans == {}
    _, orphans = fill_regions(TEXT.replace("one", "uno"), parse_regions(edited))
    assert orphans == {"one": "mine = 3\n"}
    with pytest.raises(RegionError):
        parse_regions("# region user: x\n")


def test_counts_and_unchanged_files_are_not_rewritten(tmp_path: Path) -> None:
    r = write_artefacts(tmp_path, arts(), ["t"])
    assert (len(r.written), len(r.unchanged), len(r.removed)) == (1, 0, 0)
    before = (tmp_path / "m.py").stat().st_mtime_ns
    r = write_artefacts(tmp_path, arts(), ["t"])
    assert (len(r.written), len(r.unchanged)) == (0, 1)
    assert (tmp_path / "m.py").stat().st_mtime_ns == before
    assert (tmp_path / MANIFEST).is_file()


def test_user_region_survives_regeneration(tmp_path: Path) -> None:
    write_artefacts(tmp_path, arts(), ["t"])
    f = tmp_path / "m.py"
    f.write_text(f.read_text().replace("# region user: one\n", "# region user: one\nmine = 3\n"))
    r = write_artefacts(tmp_path, arts(TEXT.replace("a = 1", "a = 10")), ["t"])
    assert len(r.written) == 1
    assert f.read_text() == TEXT.replace("a = 1", "a = 10").replace("# region user: one\n",
                                                                    "# region user: one\nmine = 3\n")


def test_orphaned_region_is_kept(tmp_path: Path) -> None:
    write_artefacts(tmp_path, arts(), ["t"])
    f = tmp_path / "m.py"
    f.write_text(f.read_text().replace("# region user: one\n", "# region user: one\nmine = 3\n"))
    r = write_artefacts(tmp_path, arts(TEXT.replace("user: one", "user: uno")), ["t"])
    orphan = tmp_path / "m.py.orphaned"
    assert r.orphaned == [str(orphan)]
    assert "# region user: one\nmine = 3\n# endregion" in orphan.read_text()
    assert "mine = 3" not in f.read_text()


def test_hand_edit_is_refused_unless_forced(tmp_path: Path) -> None:
    write_artefacts(tmp_path, arts(), ["t"])
    f = tmp_path / "m.py"
    f.write_text(f.read_text().replace("b = 2", "b = 3"))
    with pytest.raises(CodegenError) as err:
        write_artefacts(tmp_path, arts(TEXT.replace("a = 1", "a = 5")), ["t"])
    assert "edited by hand" in str(err.value) and str(f) in str(err.value)
    assert "b = 3" in f.read_text() and "a = 1" in f.read_text()  # nothing written
    write_artefacts(tmp_path, arts(TEXT.replace("a = 1", "a = 5")), ["t"], force=True)
    assert "a = 5" in f.read_text() and "b = 2" in f.read_text()


def test_refusal_hint_fits_the_kind_of_file(tmp_path: Path) -> None:
    report = "# Report\nvalue 1\n"
    write_artefacts(tmp_path, arts() + arts(report, path="r.md"), ["t"])
    for name, old, new in (("m.py", "b = 2", "b = 3"), ("r.md", "value 1", "value 2")):
        f = tmp_path / name
        f.write_text(f.read_text().replace(old, new))
    with pytest.raises(CodegenError) as err:
        write_artefacts(tmp_path, arts() + arts(report, path="r.md"), ["t"])
    by_file = {Path(d.file).name: d.message for d in err.value.diagnostics}
    assert "'# region user: <id>' block" in by_file["m.py"]
    assert "region" not in by_file["r.md"] and "move the file away" in by_file["r.md"]


def test_foreign_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "m.py").write_text("mine\n")
    with pytest.raises(CodegenError, match="not written by the generator"):
        write_artefacts(tmp_path, arts(), ["t"])
    assert (tmp_path / "m.py").read_text() == "mine\n"


def test_files_no_longer_generated_are_removed_with_their_user_code_kept(tmp_path: Path) -> None:
    write_artefacts(tmp_path, arts() + arts(path="sub/old.py"), ["t"])
    old = tmp_path / "sub" / "old.py"
    old.write_text(old.read_text().replace("# region user: two\n", "# region user: two\nkeep = 1\n"))
    r = write_artefacts(tmp_path, arts(), ["t"])
    assert r.removed == [str(old)] and not old.exists()
    assert "keep = 1" in (tmp_path / "sub" / "old.py.orphaned").read_text()
    # another target's files are not touched
    write_artefacts(tmp_path, arts(path="other.txt", target="u"), ["u"])
    r = write_artefacts(tmp_path, arts(), ["t"])
    assert (tmp_path / "other.txt").exists() and not r.removed


def test_interrupted_write_leaves_the_previous_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    write_artefacts(tmp_path, arts(), ["t"])
    import highlap_mde.codegen.engine as engine

    def boom(path: Path, data: bytes) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(engine, "write_atomic", boom)
    with pytest.raises(OSError):
        write_artefacts(tmp_path, arts(TEXT.replace("a = 1", "a = 2")), ["t"])
    assert (tmp_path / "m.py").read_text() == TEXT


def test_tasks_say_only_what_differs_through_the_hooks() -> None:
    """The base class owns artefacts(): every built-in task fills in the hooks instead."""
    from highlap_mde.codegen.builtin import BUILTIN
    from highlap_mde.codegen.engine import Generator, Task, single

    for name, generator in BUILTIN.items():
        assert generator.artefacts is Generator.artefacts, name
        for task in generator.tasks:
            assert task.artefacts is Task.artefacts, f"{name}: {task.__name__}"

    class Letters(Task):
        def elements(self, root: object, **context: object) -> list[str]:
            return list(str(root))

        def filename_for_element(self, element: str, **context: object) -> str:
            return f"{context['folder']}/{element}.txt"

        def render(self, element: str, **context: object) -> str:
            return element.upper()

    class Target(Generator):
        target = "letters"
        tasks = (Letters,)

    made = list(Letters(Target()).artefacts("ab", folder="out"))
    assert [(a.path, a.text, a.target) for a in made] == [("out/a.txt", "A", "letters"), ("out/b.txt", "B", "letters")]
    one = single("__init__.py.j2", "pkg/__init__.py")
    assert one.template_name == "__init__.py.j2"
    assert one(Target()).filename_for_element(None) == "pkg/__init__.py"
    with pytest.raises(NotImplementedError, match="names no path"):
        Task(Target()).filename_for_element(None)

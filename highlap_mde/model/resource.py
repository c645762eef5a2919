"""Reading and writing models as XMI that Eclipse EMF opens as it is.

One :class:`ModelSet` (a pyecore ResourceSet with the metamodel registered)
holds every model of one run, so that cross-document references (a plan refers
into its assembly) resolve. Saving is our own canonical serializer:

* features in metamodel order, defaults omitted, many-valued attributes as one
  space-separated attribute (EMF reads both that and child elements);
* ``xmi:id`` on every named or referenced element, derived from names
  (``Sideplate1.Hole1``) and kept as loaded afterwards, so that references stay
  stable when a user reorders elements in Eclipse;
* cross-document references as relative ``href``s;
* ``xsi:schemaLocation`` with the relative path to the ``.ecore`` file, as
  Eclipse's "Create Dynamic Instance" writes it, so the reflective editor opens
  the file with no plugin installed;
* atomic writes (a temporary file renamed over the target): an interrupted save
  leaves the previous file intact, and saving twice gives identical bytes.

Every loaded element remembers the line where its XMI element starts
(:func:`location`), so that later stages can report ``file:line`` too.
"""

from __future__ import annotations

import contextlib
import copy
import gc
import io
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Iterator
from functools import lru_cache
from pathlib import Path
from typing import Any

from lxml import etree
from pyecore.ecore import EEnum, EObject, EProxy
from pyecore.resources import URI, ResourceSet
from pyecore.resources.xmi import XMIResource

from highlap_mde.errors import Diagnostic, ModelError, ValidationError
from highlap_mde.model.metamodel import Metamodel, ecore_file, metamodel
from highlap_mde.model.pyecore_adapter import feature_values, proxy_href, real, set_xmi_id, xmi_id

__all__ = [
    "collector_paused",
    "ModelSet",
    "ModelResource",
    "load",
    "save",
    "serialize",
    "location",
    "model_path",
    "write_atomic",
    "free_name",
    "same_class",
    "XMI_NS",
    "XSI_NS",
]

XMI_NS = "http://www.omg.org/XMI"
XSI_NS = "http://www.w3.org/2001/XMLSchema-instance"

_ID_ATTRS = ("name", "label")
_SAFE_ID = re.compile(r"[^A-Za-z0-9_.\-]+")


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector waits while the block runs (and runs as before
    afterwards; nested blocks are fine). For code that makes tens of thousands of live
    objects, such as a pyecore model (whose elements and value lists hold each other):
    the collections it would trigger walk every object, young and old, and free nothing."""
    paused = gc.isenabled()
    if paused:
        gc.disable()
    try:
        yield
    finally:
        if paused:
            gc.enable()


class ModelSet:
    """A resource set for the models of one run, with the metamodel registered."""

    def __init__(self, mm: Metamodel | None = None) -> None:
        self.mm = mm or metamodel()
        self.rset = self.mm.register(ResourceSet())
        self.rset.resource_factory["xmi"] = ModelResource

    def load(self, path: str | os.PathLike[str], expected: str | None = None,
             prune: Callable[[Any], bool] | None = None) -> Any:
        """Load the model in ``path`` and return its root element.

        ``expected`` is the qualified root class (``"assembly.Assembly"``).
        Structural problems raise :class:`ValidationError` with located
        diagnostics; a file that is not well-formed XML raises one naming the line.
        ``prune(tree)`` may remove elements the caller does not need from the parsed
        lxml tree before anything is checked or built (it returns whether it removed
        any); the model is then partial (:func:`is_partial`) and :meth:`save` never
        writes it over a file. Lines stay those of the file.
        """
        file = Path(path)
        shown = str(path)
        if prune is None:
            # loaded whole before and unchanged on disk since: the same checks would pass
            # again, and the loaded model is what they would return
            again = self._unchanged_root(file, expected)
            if again is not None:
                return again
        tree = _parse_xml(file, shown)
        partial = bool(prune(tree)) if prune is not None else False
        from highlap_mde.model.structure import check_structure

        diagnostics = check_structure(tree, shown, self.mm, expected)
        errors = [d for d in diagnostics if d.severity == "error"]
        if errors:
            raise ValidationError(f"{shown}: {len(errors)} error(s)", shown, errors[0].line,
                                  diagnostics=diagnostics)
        uri = URI(str(file.resolve()))
        existing = self.rset.resources.get(uri.normalize())
        if existing is not None and existing.contents:
            return existing.contents[0]
        try:
            with collector_paused():
                resource = self._read(uri, tree, partial)
        except Exception as exc:  # pyecore raises bare exceptions: locate and wrap them
            raise ModelError(f"cannot load the model: {exc}", shown) from exc
        root = resource.contents[0]
        if isinstance(resource, ModelResource):
            resource.partial = partial
            resource.file_stat = _stat_key(file)
            resource.shown_file = shown
            resource.element_lines = _element_lines(root, tree.getroot())
        unresolved = list(_unresolved(root))
        if unresolved:
            diags = [Diagnostic(shown, *location(obj)[1:], "error",
                                f"reference '{feat}' to '{target}' cannot be resolved")
                     for obj, feat, target in unresolved]
            diags = [Diagnostic(d.file, d.line, d.severity, d.message, d.path) for d in diags]
            raise ValidationError(f"{shown}: unresolved references", shown, diags[0].line,
                                  diagnostics=diags)
        return root

    def _read(self, uri: URI, tree: Any, partial: bool) -> Any:
        """The resource of ``uri`` read (from the pruned ``tree`` when ``partial``)."""
        if partial:
            resource = self.rset.create_resource(_TreeURI(uri.plain, tree))
            try:
                resource.load()
            except Exception:
                self.rset.remove_resource(resource)
                raise
            return resource
        return self.rset.get_resource(uri)

    def _unchanged_root(self, file: Path, expected: str | None) -> Any:
        """The root of ``file`` when this set loaded it whole, the file has not changed
        since (size and modification time) and the root is of the ``expected`` class;
        else None (the caller loads and checks it)."""
        try:
            existing = self.rset.resources.get(URI(str(file.resolve())).normalize())
        except OSError:
            return None
        if not isinstance(existing, ModelResource) or not existing.contents or existing.partial:
            return None
        if existing.file_stat is None or existing.file_stat != _stat_key(file):
            return None
        root = existing.contents[0]
        eclass = root.eClass
        if expected is not None and f"{eclass.ePackage.name}.{eclass.name}" != expected:
            return None
        return root

    def save(self, root: Any, path: str | os.PathLike[str]) -> Path:
        """Save ``root`` (and only it) to ``path``; return the path written."""
        target = Path(path).resolve()
        resource = root.eResource
        uri = URI(str(target))
        if is_partial(root):
            # loaded with elements left out: the file it came from holds the whole model
            source = Path(resource.uri.plain).resolve()
            if source != target:
                whole = ModelSet(self.mm)
                whole.save(whole.load(source), target)
                # references saved later (a task's trace link) go to the copy, as for a whole model
                self.rset.resources.setdefault(resource.uri.normalize(), resource)
                resource.uri = uri
            return target
        if resource is None:
            resource = self.rset.create_resource(uri)
            resource.append(root)
        elif Path(resource.uri.plain).resolve() != target:
            # pyecore's uri setter moves the resource set's entry to the new key
            self.rset.resources.setdefault(resource.uri.normalize(), resource)
            resource.uri = uri
        data = serialize(root, target)
        write_atomic(target, data)
        return target


class _ModelURI(URI):
    """A file URI whose input stream is the XMI without comments, processing instructions
    and ``xmi:Extension`` elements: pyecore's reader fails on the first two and does not
    know the third, while EMF (and the structural checks) skip all three."""

    def create_instream(self) -> Any:
        parser = etree.XMLParser(remove_comments=True, remove_pis=True, resolve_entities=False,
                                 no_network=True)
        tree = etree.parse(self.plain, parser)
        for ext in list(tree.getroot().iter(f"{{{XMI_NS}}}Extension")):
            ext.getparent().remove(ext)
        self._stream = io.BytesIO(etree.tostring(tree))
        return self._stream

    def close_stream(self) -> None:
        stream = getattr(self, "_stream", None)
        if stream is not None:
            stream.close()


def _stat_key(file: Path) -> tuple[int, int] | None:
    """(size, modification time in ns) of a file, None when it cannot be read."""
    try:
        st = file.stat()
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns


class ModelResource(XMIResource):
    """The XMI resource of a :class:`ModelSet` (its factory for ``.xmi`` files).

    Reads through :class:`_ModelURI` and remembers, for located diagnostics, the file
    name as the user gave it (``shown_file``) and the line where the XMI element of
    each element starts (``element_lines``, by ``id()`` of the element): set when
    :meth:`ModelSet.load` reads the file; for a document reached only through an href,
    the lines are read on the first :func:`location` of one of its elements."""

    def __init__(self, uri: URI | None = None, **kwargs: Any) -> None:
        if uri is not None and type(uri) is URI:  # not a subclass: those read as they choose
            uri = _ModelURI(uri.plain)
        super().__init__(uri, **kwargs)
        self.shown_file: str | None = None
        self.element_lines: dict[int, int] | None = None
        #: loaded with elements left out (:meth:`ModelSet.load` with ``prune``)
        self.partial = False
        #: (size, modification time) of the file when :meth:`ModelSet.load` read it
        self.file_stat: tuple[int, int] | None = None


class _TreeURI(_ModelURI):
    """A file URI whose input stream is an already parsed (and pruned) lxml tree, without
    the comments, processing instructions and ``xmi:Extension`` elements (as :class:`_ModelURI`)."""

    def __init__(self, plain: str, tree: Any) -> None:
        super().__init__(plain)
        self._tree = tree

    def create_instream(self) -> Any:
        root = copy.deepcopy(self._tree.getroot())
        for node in list(root.iter(etree.Comment, etree.ProcessingInstruction, f"{{{XMI_NS}}}Extension")):
            parent = node.getparent()
            if parent is not None:
                parent.remove(node)
        self._stream = io.BytesIO(etree.tostring(root))
        return self._stream


def is_partial(root: Any) -> bool:
    """Whether ``root`` was loaded with elements left out (:meth:`ModelSet.load` ``prune``)."""
    return bool(getattr(getattr(root, "eResource", None), "partial", False))


def load(path: str | os.PathLike[str], expected: str | None = None) -> Any:
    """Load one model file in a fresh :class:`ModelSet`."""
    return ModelSet().load(path, expected)


def save(root: Any, path: str | os.PathLike[str]) -> Path:
    """Save ``root`` to ``path`` (its resource set is kept, or a new one made)."""
    rset = root.eResource.resource_set if root.eResource is not None else None
    ms = ModelSet()
    if rset is not None:
        ms.rset = rset
    return ms.save(root, path)


def free_name(path: Path) -> Path:
    """``path``, or ``path.1``, ``path.2``...: the first that does not exist, so that a
    kept copy (``.orig``, ``.orphaned``) never replaces an older one."""
    candidate, k = path, 0
    while candidate.exists():
        k += 1
        candidate = path.with_name(f"{path.name}.{k}")
    return candidate


def write_atomic(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` through a temporary file in the same folder."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        # mkstemp creates 0600; give the file the permissions a plain open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# --------------------------------------------------------------------------- reading


def _parse_xml(file: Path, shown: str) -> Any:
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise ModelError(f"cannot read the model: {exc.strerror}", shown) from exc
    if not data.strip():
        raise ValidationError("the file is empty", shown, diagnostics=[
            Diagnostic(shown, 1, "error", "the file is empty; expected an XMI model")])
    parser = etree.XMLParser(remove_blank_text=False, resolve_entities=False, no_network=True)
    try:
        return etree.fromstring(data, parser).getroottree()
    except etree.XMLSyntaxError as exc:
        line = exc.lineno or 1
        msg = exc.msg or str(exc)
        msg = re.sub(r", line \d+, column \d+$", "", msg)
        if not data.lstrip().startswith(b"<"):
            msg += " (this is not an XML file)"
        elif line >= data.rstrip().count(b"\n") + 1:
            msg += " (at the end of the file: is it truncated?)"
        raise ValidationError(f"malformed XML: {msg}", shown, line, diagnostics=[
            Diagnostic(shown, line, "error", f"malformed XML: {msg}; fix the file or restore it")]) from exc


def _containments(obj: EObject) -> Iterator[tuple[Any, list[Any]]]:
    for feat in obj.eClass.eAllStructuralFeatures():
        if getattr(feat, "containment", False):
            value = obj.eGet(feat)
            if value is None:
                continue
            yield feat, (list(value) if feat.many else [value])


def _element_lines(root: EObject, element: Any) -> dict[int, int]:
    """Pair each element with its XMI element (same order): ``id()`` of the element to
    the line where its XMI element starts."""
    lines: dict[int, int] = {}

    def walk(obj: EObject, el: Any) -> None:
        lines[id(obj)] = el.sourceline or 0
        for feat, children in _containments(obj):
            els = [c for c in el if isinstance(c.tag, str) and etree.QName(c).localname == feat.name]
            for child, child_el in zip(children, els, strict=False):
                walk(child, child_el)

    walk(root, element)
    return lines


def model_path(obj: EObject) -> str:
    """The element's path in the model, e.g. ``/components[Base]/features[Face1]``."""
    parts: list[str] = []
    while obj is not None and obj.eContainer() is not None and isinstance(obj.eContainer(), EObject):
        feat = obj.eContainmentFeature()
        key = _key_of(obj)
        if key is None:
            if feat.many:
                key = str(list(obj.eContainer().eGet(feat)).index(obj))
        parts.append(f"{feat.name}[{key}]" if key is not None else feat.name)
        obj = obj.eContainer()
    return "/" + "/".join(reversed(parts))


def location(obj: EObject) -> tuple[str, int, str]:
    """(file, line, model path) of a loaded element; line 0 when unknown."""
    obj = real(obj)
    resource = getattr(obj, "eResource", None)
    ours = resource if isinstance(resource, ModelResource) else None
    file = (ours.shown_file if ours else None) or (resource.uri.plain if resource else "<memory>")
    line = 0
    lines = ours.element_lines if ours else None
    if lines is None and resource is not None and resource.contents:
        # a model reached only through an href (or a resource not of a ModelSet): read
        # its lines now, once for a ModelResource
        try:
            lines = _element_lines(resource.contents[0], etree.parse(resource.uri.plain).getroot())
            file = resource.uri.plain
        except (OSError, etree.XMLSyntaxError):
            lines = {}
        if ours:
            ours.element_lines = lines
    if lines:
        line = lines.get(id(obj), 0)
    return file, line, model_path(obj)


def _unresolved(root: EObject) -> Iterator[tuple[EObject, str, str]]:
    for obj in _all(root):
        for feat in obj.eClass.eAllStructuralFeatures():
            if getattr(feat, "containment", True) or feat.derived:
                continue
            if not hasattr(feat, "eOpposite"):
                continue
            value = obj.eGet(feat)
            for target in (list(value) if feat.many else [value]):
                if isinstance(target, EProxy):
                    try:
                        target.force_resolve()
                    except Exception:
                        yield obj, feat.name, proxy_href(target)


def _all(root: EObject) -> Iterator[EObject]:
    """``root`` and everything it contains, in the order of pyecore's ``eAllContents``
    (each element's children, then theirs), with the containment features looked up
    once per class."""
    yield root
    yield from _contents_below(root)


_CONTAINMENTS: dict[int, tuple[Any, list[tuple[str, bool]]]] = {}


def _children(obj: EObject) -> list[EObject]:
    eclass = obj.eClass
    hit = _CONTAINMENTS.get(id(eclass))
    if hit is None or hit[0] is not eclass:
        # eAllReferences is a set: its order is the one eContents walks
        hit = _CONTAINMENTS[id(eclass)] = (eclass, [(f.name, bool(f.many)) for f in eclass.eAllReferences()
                                                    if f.containment and not f.derived])
    out: list[EObject] = []
    for name, many in hit[1]:
        value = getattr(obj, name)
        if many:
            out.extend(x for x in value if x)
        elif value:
            out.append(value)
    return out


def _contents_below(obj: EObject) -> Iterator[EObject]:
    contents = _children(obj)
    yield from contents
    for x in contents:
        yield from _contents_below(x)


# --------------------------------------------------------------------------- writing


def _key_of(obj: EObject) -> str | None:
    """The name-like key of an element: its name or label, ``node50`` for a numbered
    element, ``Spacer1.Shaft1-fits-Sideplate1.Hole1`` for a spatial relation."""
    eclass = obj.eClass
    names, numbered, spatial, lower = _key_features(eclass)
    if spatial:
        fp, fq = obj.featureP, obj.featureQ
        if fp is not None and fq is not None and obj.type is not None:
            return f"{_qualified(fp)}-{obj.type.name}-{_qualified(fq)}"
    for attr in names:
        value = getattr(obj, attr)
        if value:
            return str(value)
    if numbered:
        return f"{lower}{obj.number}"
    return None


_KEY_FEATURES: dict[int, tuple[Any, tuple[list[str], bool, bool, str]]] = {}


def _key_features(eclass: Any) -> tuple[list[str], bool, bool, str]:
    """(the single-valued name-like attributes of a class, whether it has a ``number``,
    whether it is a spatial relation, its name in lower case)."""
    hit = _KEY_FEATURES.get(id(eclass))
    if hit is None or hit[0] is not eclass:
        names = [a for a in _ID_ATTRS if (f := eclass.findEStructuralFeature(a)) is not None and not f.many]
        hit = _KEY_FEATURES[id(eclass)] = (eclass, (names, eclass.findEStructuralFeature("number") is not None,
                                                    eclass.name == "SpatialRelation", eclass.name.lower()))
    return hit[1]


def _qualified(obj: EObject) -> str:
    names = []
    while obj is not None and isinstance(obj, EObject) and obj.eContainer() is not None:
        key = _key_of(obj)
        if key:
            names.append(key)
        obj = obj.eContainer()
    return ".".join(reversed(names))


def same_class(a: Any, b: Any) -> bool:
    """Whether two EClasses are one (either may be a cross-package proxy)."""
    if a is b:
        return True
    if a is None or b is None:
        return False
    return bool(a.name == b.name and a.ePackage.nsURI == b.ePackage.nsURI)


@lru_cache(maxsize=1)
def _referenceable() -> frozenset[tuple[str, str]]:
    """(nsURI, class name) of every class that a non-containment reference can target."""
    mm = metamodel()
    targets: set[tuple[str, str]] = set()
    classes = [c for p in mm.packages() for c in p.epackage.eClassifiers if hasattr(c, "eAllSuperTypes")]
    for c in classes:
        for feat in c.eStructuralFeatures:
            if hasattr(feat, "containment") and not feat.containment:
                targets.add((feat.eType.ePackage.nsURI, feat.eType.name))
    result = set(targets)
    for c in classes:
        for sup in c.eAllSuperTypes():
            if (sup.ePackage.nsURI, sup.name) in targets:
                result.add((c.ePackage.nsURI, c.name))
    return frozenset(result)


def _assign_ids(root: EObject) -> list[EObject]:
    """Give an ``xmi:id`` to every element that a reference can target and has none; the
    elements of the model (``root`` and everything it contains)."""
    objects = list(_all(root))
    referenceable = _referenceable()
    ids = [xmi_id(o) for o in objects]
    used = set(ids) - {None}
    # an element's place in its container's list, and the nearest id above a container: a
    # container comes before its contents in ``objects``, so its id (or none) is final by
    # then and the answer is the same for all its contents
    positions: dict[tuple[int, str], dict[int, int]] = {}
    nearest: dict[int, str] = {}
    targetable: dict[int, bool] = {}  # by class
    resource = root.eResource  # every element's: they are all below the root
    for obj, own in zip(objects, ids, strict=True):
        if own:
            continue
        container = obj.eContainer()
        if container is None or not isinstance(container, EObject):
            base = _key_of(obj) or obj.eClass.name
        else:
            eclass = obj.eClass
            ok = targetable.get(id(eclass))
            if ok is None:
                ok = targetable[id(eclass)] = (eclass.ePackage.nsURI, eclass.name) in referenceable
            if not ok:
                continue  # no reference can point to it: it needs no id
            key = _key_of(obj)
            if key is None:
                feat = obj.eContainmentFeature()
                if feat.many:
                    where = positions.get((id(container), feat.name))
                    if where is None:
                        where = positions[(id(container), feat.name)] = {
                            id(x): k for k, x in enumerate(container.eGet(feat))}
                    key = feat.name + str(where[id(obj)])
                else:
                    key = feat.name
            parent = nearest.get(id(container))
            if parent is None:
                parent = nearest[id(container)] = _nearest_id(container)
            base = f"{parent}.{key}" if parent and container.eContainer() is not None else key
        base = _SAFE_ID.sub("_", base).strip("_") or obj.eClass.name
        candidate, i = base, 2
        while candidate in used:
            candidate, i = f"{base}_{i}", i + 1
        used.add(candidate)
        set_xmi_id(obj, candidate, resource)
    return objects


def _nearest_id(obj: EObject | None) -> str:
    while obj is not None and isinstance(obj, EObject):
        own = xmi_id(obj)
        if own and obj.eContainer() is not None:
            return own
        if obj.eContainer() is None:
            return ""
        obj = obj.eContainer()
    return ""


def _format(etype: Any, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        return repr(value + 0.0)  # + 0.0 turns -0.0 into 0.0
    if isinstance(etype, EEnum):
        return str(value.name if hasattr(value, "name") else value)
    return str(value)


def _ref_string(obj: EObject, target: EObject, here: Path,
                rel_cache: dict[int, tuple[Any, str]] | None = None) -> tuple[str, bool]:
    """(reference text, is cross-document) for a reference from ``obj`` to ``target``;
    ``rel_cache`` keeps the relative path of each other document for one write."""
    if isinstance(target, EProxy):
        if not target.resolved:
            return proxy_href(target), True
        target = real(target)
    own = obj.eResource
    other = target.eResource
    frag = xmi_id(target) or target.eURIFragment()
    if other is None and target.eRoot() is not obj.eRoot():
        raise ModelError(f"cannot save: a reference points to {model_path(target)} in a model "
                         f"(root {target.eRoot().eClass.name}) that has no file yet; save that model first")
    if other is None or other is own or (own is None and target.eRoot() is obj.eRoot()):
        return frag, False
    hit = rel_cache.get(id(other)) if rel_cache is not None else None
    if hit is None or hit[0] is not other:
        other_path = Path(other.uri.plain).resolve()
        hit = (other, os.path.relpath(other_path, here.parent).replace(os.sep, "/"))
        if rel_cache is not None:
            rel_cache[id(other)] = hit
    return f"{hit[1]}#{frag}", True


def serialize(root: EObject, target: Path) -> bytes:
    """The canonical XMI bytes of ``root`` as it would be saved at ``target``."""
    out = io.BytesIO()
    write_stream(root, target, out)
    return out.getvalue()


class _Feature:
    """What the writer needs of one structural feature, looked up once per class."""

    __slots__ = ("feat", "name", "many", "kind", "etype", "enum", "default", "skip_first_literal", "first")

    def __init__(self, feat: Any) -> None:
        self.feat = feat
        self.name = feat.name
        self.many = bool(feat.many)
        is_ref = hasattr(feat, "containment")
        self.kind = "attr" if not is_ref else "contain" if feat.containment else "ref"
        self.etype = feat.eType
        self.enum = isinstance(feat.eType, EEnum)
        self.default = feat.get_default_value() if self.kind == "attr" and not self.many else None
        # EMF's implicit default of an enum is its first literal
        self.skip_first_literal = bool(self.enum and feat.defaultValueLiteral is None and feat.lowerBound == 0)
        self.first = feat.eType.eLiterals[0] if self.enum and feat.eType.eLiterals else None


_FEATURES: dict[int, tuple[Any, list[_Feature], list[tuple[str, bool]]]] = {}


def _class_features(eclass: Any) -> tuple[Any, list[_Feature], list[tuple[str, bool]]]:
    """(the class, its saved features, their (name, many) pairs), looked up once per class."""
    hit = _FEATURES.get(id(eclass))
    if hit is None or hit[0] is not eclass:
        feats = [_Feature(f) for f in eclass.eAllStructuralFeatures() if not (f.derived or f.transient)]
        hit = _FEATURES[id(eclass)] = (eclass, feats, [(f.name, f.many) for f in feats])
    return hit


_SPACE = re.compile(r"\s")
_INVALID_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")
_ATTR_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}
_ATTR_SPECIAL = re.compile('[&<>"\n\r\t]')
_TEXT_SPECIAL = re.compile("[&<>\r]")


def _checked(text: str) -> str:
    if _INVALID_XML.search(text):
        raise ValueError("All strings must be XML compatible: Unicode or ASCII, no NULL bytes or control characters")
    return text


#: what an attribute value must not hold as it is: a character to escape or one XML forbids
_ATTR_ANY = re.compile('[&<>"\n\r\t\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]')


def _attr(text: str) -> str:
    if not _ATTR_ANY.search(text):  # the common case (names, numbers): one scan
        return text
    text = _checked(text)
    return _ATTR_SPECIAL.sub(lambda m: _ATTR_ESCAPES[m.group(0)], text)


def _text(text: str) -> str:
    text = _checked(text)
    return _TEXT_SPECIAL.sub(lambda m: _ATTR_ESCAPES[m.group(0)], text) if _TEXT_SPECIAL.search(text) else text


def _number(value: float) -> str:
    """:func:`_format` of a finite float, the common case."""
    return repr(value + 0.0)


def write_stream(root: EObject, target: Path, out: Any) -> None:
    """Write the canonical XMI of ``root`` (as saved at ``target``) to the binary stream
    ``out``, element by element: no document tree is built. The bytes are those of
    :func:`serialize_tree` (lxml's pretty print: two spaces per level, empty elements closed
    in place, attributes escaped as libxml2 does)."""
    # the elements of this model: a reference to one of them is its fragment, as
    # _ref_string gives it (same resource, or no resource and the same root)
    local = {id(o) for o in _assign_ids(root)}
    root_pkg = root.eClass.ePackage
    used_packages: dict[str, Any] = {root_pkg.nsPrefix: root_pkg}
    ns_prefix = {XMI_NS: "xmi", XSI_NS: "xsi"}
    same: dict[tuple[int, int], bool] = {}

    def same_as(eclass: Any, declared: Any) -> bool:
        key = (id(eclass), id(declared))
        hit = same.get(key)
        if hit is None:
            hit = same[key] = same_class(eclass, declared)
        return hit

    # a reference into another document reads the same from every element of this one
    # (_ref_string uses the element's resource and root only): once per target
    remote: dict[int, tuple[Any, str, bool]] = {}

    def ref(t: Any) -> tuple[Any, str, bool]:
        if id(t) in local:
            return t, xmi_id(t) or t.eURIFragment(), False
        hit = remote.get(id(t))
        if hit is None:
            hit = remote[id(t)] = (t, *_ref_string(obj_of_refs[0], t, target, rel_cache))
        return hit

    obj_of_refs: list[Any] = [None]

    def qn(obj: EObject) -> str:
        pkg = obj.eClass.ePackage
        used_packages[pkg.nsPrefix] = pkg
        return f"{pkg.nsPrefix}:{obj.eClass.name}"

    chunks: list[str] = []
    emit = chunks.append
    rel_cache: dict[int, tuple[Any, str]] = {}

    def element(obj: EObject, tag: str, declared: Any, indent: str) -> None:
        attrs: list[str] = []
        eclass = obj.eClass
        if declared is not None and eclass is not declared and not same_as(eclass, declared):
            attrs.append(f' xsi:type="{_attr(qn(obj))}"')
        own_id = xmi_id(obj)
        if own_id:
            attrs.append(f' xmi:id="{_attr(own_id)}"')
        children: list[tuple[str, Any]] = []  # ("text", (tag, text)) | ("obj", (child, tag, type)) | ("href", (tag, type, href))
        _, feats, pairs = _class_features(eclass)
        # the values as obj.eGet gives them, without creating empty holders
        for f, value in zip(feats, feature_values(obj, pairs), strict=True):
            if f.kind == "attr":
                if f.many:
                    if not value:
                        continue
                    if all(type(v) is float and math.isfinite(v) for v in value):
                        # numbers (the common case): repr gives neither a space, nor nothing,
                        # nor a character to escape
                        attrs.append(f' {f.name}="{" ".join([repr(v + 0.0) for v in value])}"')
                        continue
                    items = [_number(v) if type(v) is float and math.isfinite(v) else _format(f.etype, v)
                             for v in value]
                    if any(not t or _SPACE.search(t) for t in items):
                        children += [("text", (f.name, t)) for t in items]
                    else:
                        attrs.append(f' {f.name}="{_attr(" ".join(items))}"')
                    continue
                # the cheap tests first (unset, or the default: not written); an attribute
                # that is not an enum and differs from its default has been set
                if value is None or (not f.enum and value == f.default) or \
                        (f.skip_first_literal and value is f.first) or (f.enum and not obj.eIsSet(f.feat)):
                    continue
                vtype = type(value)
                if vtype is float and math.isfinite(value):
                    attrs.append(f' {f.name}="{repr(value + 0.0)}"')  # nothing to escape in a number
                elif vtype is int:
                    attrs.append(f' {f.name}="{value}"')
                else:
                    attrs.append(f' {f.name}="{_attr(_format(f.etype, value))}"')
            elif f.kind == "contain":
                for child in (list(value) if f.many else [value] if value is not None else []):
                    children.append(("obj", (child, f.name, f.etype)))
            else:
                targets = list(value) if f.many else ([value] if value is not None else [])
                obj_of_refs[0] = obj
                refs = [ref(t) for t in targets]
                if any([cross for _, _, cross in refs]):
                    # As EMF writes it: once one target is in another document, every
                    # target is a child element (local ones as href="#id"), so that the
                    # order of the list survives (an IDREFS attribute is read after them).
                    for t, text, cross in refs:
                        element_ = real(t) if isinstance(t, EProxy) and t.resolved else t
                        xtype = qn(element_) if not isinstance(element_, EProxy) \
                            and not same_as(element_.eClass, f.etype) else None
                        children.append(("href", (f.name, xtype, text if cross else f"#{text}")))
                elif refs:
                    attrs.append(f' {f.name}="{_attr(" ".join([text for _, text, _ in refs]))}"')
        if tag is None:  # the root: its attributes follow the namespace declarations
            root_attrs.extend(attrs)
        else:
            emit(f"{indent}<{tag}{''.join(attrs)}")
            if not children:
                emit("/>\n")
                return
            emit(">\n")
        inner = indent + "  " if tag is not None else "  "
        for kind, item in children:
            if kind == "obj":
                element(item[0], item[1], item[2], inner)
            elif kind == "text":
                emit(f"{inner}<{item[0]}>{_text(item[1])}</{item[0]}>\n")
            else:
                xtype = f' xsi:type="{_attr(item[1])}"' if item[1] is not None else ""
                emit(f'{inner}<{item[0]}{xtype} href="{_attr(item[2])}"/>\n')
        if tag is not None:
            emit(f"{indent}</{tag}>\n")

    root_attrs: list[str] = []
    element(root, None, None, "")  # type: ignore[arg-type]
    nsmap = {"xmi": XMI_NS, "xsi": XSI_NS}
    for prefix, pkg in used_packages.items():
        nsmap[prefix] = pkg.nsURI
    locations = []
    for pkg in used_packages.values():
        ecore = ecore_file(pkg.name).resolve()
        rel = os.path.relpath(ecore, target.parent).replace(os.sep, "/")
        locations.append(f"{pkg.nsURI} {rel}")
    del ns_prefix
    tag = f"{root_pkg.nsPrefix}:{root.eClass.name}"
    head = (f"<?xml version='1.0' encoding='UTF-8'?>\n<{tag}"
            + "".join(f' xmlns:{p}="{_attr(u)}"' for p, u in nsmap.items())
            + ' xmi:version="2.0"' + f' xsi:schemaLocation="{_attr(" ".join(locations))}"' + "".join(root_attrs))
    write = out.write
    if not chunks:
        write((head + "/>\n").encode("utf-8"))
        return
    write((head + ">\n").encode("utf-8"))
    batch: list[str] = []
    size = 0
    for c in chunks:
        batch.append(c)
        size += len(c)
        if size > 1 << 20:
            write("".join(batch).encode("utf-8"))
            batch, size = [], 0
    batch.append(f"</{tag}>\n")
    write("".join(batch).encode("utf-8"))


def serialize_tree(root: EObject, target: Path) -> bytes:
    """The canonical XMI bytes of ``root`` as it would be saved at ``target``, through an
    lxml tree of the whole model (the reference :func:`serialize` is tested against)."""
    _assign_ids(root)
    mm = metamodel()
    root_pkg = root.eClass.ePackage
    nsmap: dict[str | None, str] = {"xmi": XMI_NS, "xsi": XSI_NS}
    used_packages: dict[str, Any] = {root_pkg.nsPrefix: root_pkg}

    def qn(obj: EObject) -> str:
        pkg = obj.eClass.ePackage
        used_packages[pkg.nsPrefix] = pkg
        return f"{pkg.nsPrefix}:{obj.eClass.name}"

    def build(obj: EObject, tag: Any, declared: Any) -> Any:
        el = etree.Element(tag)
        if declared is not None and not same_class(obj.eClass, declared):
            el.set(f"{{{XSI_NS}}}type", qn(obj))
        own_id = xmi_id(obj)
        if own_id:
            el.set(f"{{{XMI_NS}}}id", own_id)
        children: list[Any] = []
        for feat in obj.eClass.eAllStructuralFeatures():
            if feat.derived or feat.transient:
                continue
            value = obj.eGet(feat)
            is_ref = hasattr(feat, "containment")
            if not is_ref:
                if feat.many:
                    items = [_format(feat.eType, v) for v in value]
                    if not items:
                        continue
                    if any(not s or any(ch.isspace() for ch in s) for s in items):
                        for s in items:
                            sub = etree.Element(feat.name)
                            sub.text = s
                            children.append(sub)
                    else:
                        el.set(feat.name, " ".join(items))
                    continue
                if value is None or not obj.eIsSet(feat):
                    continue
                if value == feat.get_default_value() and not isinstance(feat.eType, EEnum):
                    continue
                if isinstance(feat.eType, EEnum) and feat.defaultValueLiteral is None \
                        and value is feat.eType.eLiterals[0] and feat.lowerBound == 0:
                    # EMF's implicit default of an enum is its first literal
                    continue
                el.set(feat.name, _format(feat.eType, value))
            elif feat.containment:
                for child in (list(value) if feat.many else [value] if value is not None else []):
                    children.append(build(child, feat.name, feat.eType))
            else:
                targets = list(value) if feat.many else ([value] if value is not None else [])
                refs = [(t, *_ref_string(obj, t, target)) for t in targets]
                if any([cross for _, _, cross in refs]):
                    # As EMF writes it: once one target is in another document, every
                    # target is a child element (local ones as href="#id"), so that the
                    # order of the list survives (an IDREFS attribute is read after them).
                    for t, text, cross in refs:
                        sub = etree.Element(feat.name)
                        element = real(t) if isinstance(t, EProxy) and t.resolved else t
                        if not isinstance(element, EProxy) and not same_class(element.eClass, feat.eType):
                            sub.set(f"{{{XSI_NS}}}type", qn(element))
                        sub.set("href", text if cross else f"#{text}")
                        children.append(sub)
                elif refs:
                    el.set(feat.name, " ".join(text for _, text, _ in refs))
        el.extend(children)
        return el

    body = build(root, "placeholder", None)
    for prefix, pkg in used_packages.items():
        nsmap[prefix] = pkg.nsURI
    root_el = etree.Element(f"{{{root_pkg.nsURI}}}{root.eClass.name}", nsmap=nsmap)
    root_el.set(f"{{{XMI_NS}}}version", "2.0")
    locations = []
    for pkg in used_packages.values():
        ecore = ecore_file(pkg.name).resolve()
        rel = os.path.relpath(ecore, target.parent).replace(os.sep, "/")
        locations.append(f"{pkg.nsURI} {rel}")
    root_el.set(f"{{{XSI_NS}}}schemaLocation", " ".join(locations))
    for key, val in body.attrib.items():
        root_el.set(key, val)
    root_el.extend(list(body))
    del mm
    text = etree.tostring(root_el, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return bytes(text)


def _iter_models(roots: Iterable[EObject]) -> Iterator[EObject]:
    for r in roots:
        yield from _all(r)

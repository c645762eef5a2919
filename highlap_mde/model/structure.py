"""Structural checks of an XMI file against the metamodel, on the XML itself.

pyecore loads leniently: it skips unknown attributes of the root, turns a
misspelt enum literal into ``None`` and a boolean ``TRUE`` into ``False``, and
fails with bare exceptions on other mistakes. So the XML tree (lxml, which keeps
``sourceline``) is checked first, driven entirely by the metamodel (nothing here
names a model class):

* the root element is a concrete class of one of our packages (and the expected one);
* every XML attribute and child element is a feature of its element's class;
  containments are child elements, ``xsi:type`` names a concrete subclass of the
  feature's type; a many-valued attribute is one space-separated attribute or
  one child element per value (EMF writes the latter);
* every value parses for its type (EMF's spelling: ``NaN``, ``Infinity``,
  ``true``/``false``, enum literal names);
* multiplicities: required features present, upper bounds respected;
* ``xmi:id``\\ s unique in the file;
* references resolve: ids and ``//@feature.index`` fragments within the file,
  ``href="other.xmi#fragment"`` to an existing file (relative to this one) with
  that element in it, and each target of the reference's type.

Every diagnostic names the line where the offending XML element starts and the
element's path in the model (``/components[Sideplate1]/features[Hole1]``, from
name attributes). All problems are collected; none stops the walk.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from lxml import etree
from pyecore.ecore import EEnum

from highlap_mde.errors import Diagnostic
from highlap_mde.model.metamodel import Metamodel

__all__ = ["check_structure", "XMI_NS", "XSI_NS"]

XMI_NS = "http://www.omg.org/XMI"
XSI_NS = "http://www.w3.org/2001/XMLSchema-instance"

#: attributes in the XMI and XML-Schema-instance namespaces that EMF writes or reads
_XMI_ATTRIBUTES = {"id", "version", "uuid", "label", "type"}
_XSI_ATTRIBUTES = {"type", "schemaLocation", "noNamespaceSchemaLocation", "nil"}

# Java's Double.parseDouble spellings that Python's float() also reads (no hex, no 'd' suffix).
_DOUBLE = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|NaN|Infinity)\Z")
_INTEGER = re.compile(r"[+-]?\d+\Z")

#: data types whose Java instance class is primitive: EMF omits a value equal to the
#: intrinsic default (0, false), so a missing required value of these types is legal
_PRIMITIVE = {"EDouble", "EFloat", "EInt", "ELong", "EShort", "EByte", "EBoolean", "EChar"}


def _int_range(bits: int) -> Callable[[str], bool]:
    low, high = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    return lambda s: bool(_INTEGER.match(s)) and low <= int(s) <= high


#: data type name -> (does the text parse, what is expected)
_PARSERS: dict[str, tuple[Callable[[str], bool], str]] = {
    "EDouble": (lambda s: bool(_DOUBLE.match(s)), "a number such as 0.25, -1e-3, NaN or Infinity"),
    "EDoubleObject": (lambda s: bool(_DOUBLE.match(s)), "a number such as 0.25, -1e-3, NaN or Infinity"),
    "EFloat": (lambda s: bool(_DOUBLE.match(s)), "a number such as 0.25, -1e-3, NaN or Infinity"),
    "EFloatObject": (lambda s: bool(_DOUBLE.match(s)), "a number such as 0.25, -1e-3, NaN or Infinity"),
    "EInt": (_int_range(32), "a whole number between -2147483648 and 2147483647"),
    "EIntegerObject": (_int_range(32), "a whole number between -2147483648 and 2147483647"),
    "EShort": (_int_range(16), "a whole number between -32768 and 32767"),
    "ELong": (_int_range(64), "a 64-bit whole number"),
    "EBigInteger": (lambda s: bool(_INTEGER.match(s)), "a whole number"),
    "EBoolean": (lambda s: s in ("true", "false"), "true or false"),
    "EBooleanObject": (lambda s: s in ("true", "false"), "true or false"),
}


# --------------------------------------------------------------------------- metamodel helpers


def _qualified_name(eclass: Any) -> str:
    return f"{eclass.ePackage.name}.{eclass.name}"


def _same(a: Any, b: Any) -> bool:
    return a is b or (a is not None and b is not None and a.name == b.name
                      and a.ePackage.nsURI == b.ePackage.nsURI)


#: per class (and per class pair): the answers of _features and _conforms, which pyecore
#: computes afresh on every call (keyed by id, with the classes kept to check the key)
_FEATURES: dict[int, tuple[Any, list[Any]]] = {}
_CONFORMS: dict[tuple[int, int], tuple[Any, Any, bool]] = {}


def _conforms(eclass: Any, target: Any) -> bool:
    """Whether ``eclass`` is ``target`` or one of its subclasses."""
    key = (id(eclass), id(target))
    hit = _CONFORMS.get(key)
    if hit is None or hit[0] is not eclass or hit[1] is not target:
        ok = _same(eclass, target) or any(_same(s, target) for s in eclass.eAllSuperTypes())
        hit = _CONFORMS[key] = (eclass, target, ok)
    return hit[2]


def _features(eclass: Any) -> list[Any]:
    """The saved (neither derived nor transient) features of a class; not to be changed."""
    hit = _FEATURES.get(id(eclass))
    if hit is None or hit[0] is not eclass:
        hit = _FEATURES[id(eclass)] = (eclass, [f for f in eclass.eAllStructuralFeatures()
                                                if not f.derived and not f.transient])
    return hit[1]


_FEATURE: dict[tuple[int, str], tuple[Any, Any]] = {}


def _feature(eclass: Any, name: str) -> Any:
    """``eclass.findEStructuralFeature(name)`` (a linear search of the class's features),
    kept per class and name."""
    key = (id(eclass), name)
    hit = _FEATURE.get(key)
    if hit is None or hit[0] is not eclass:
        hit = _FEATURE[key] = (eclass, eclass.findEStructuralFeature(name))
    return hit[1]


def _is_reference(feat: Any) -> bool:
    return hasattr(feat, "containment")


def _may_be_omitted(feat: Any) -> bool:
    """A required single-valued attribute EMF leaves out when it holds its default."""
    etype = feat.eType
    return (feat.defaultValueLiteral is not None or isinstance(etype, EEnum)
            or getattr(etype, "name", "") in _PRIMITIVE)


def _suggest(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _a(name: str) -> str:
    return ("an " if name[:1].lower() in "aeiou" else "a ") + name


# --------------------------------------------------------------------------- the walk


@dataclass
class _Node:
    """One XML element with the metamodel class it instantiates."""

    el: Any
    eclass: Any
    path: str


@dataclass
class _Ref:
    """A reference value to check once every id of the file is known."""

    node: _Node
    feat: Any
    token: str
    line: int
    href: bool


@dataclass
class _Document:
    """One parsed XMI file: its elements, their classes, ids and references."""

    file: str
    real: Path
    root: Any
    nodes: dict[Any, _Node] = field(default_factory=dict)
    ids: dict[str, _Node] = field(default_factory=dict)
    refs: list[_Ref] = field(default_factory=list)
    errors: list[Diagnostic] = field(default_factory=list)


class _Checker:
    def __init__(self, mm: Metamodel) -> None:
        self.mm = mm
        self.diagnostics: list[Diagnostic] = []
        self.others: dict[Path, _Document | str] = {}
        self.reported: set[Path] = set()
        self._resolved: dict[Path, Path] = {}

    def error(self, doc: _Document, line: int | None, message: str, path: str = "") -> None:
        self.diagnostics.append(Diagnostic(doc.file, line or 1, "error", message, path))

    # -- the root --------------------------------------------------------

    def document(self, root: Any, file: str, real: Path, expected: str | None) -> _Document | None:
        doc = _Document(file, real, root)
        qn = etree.QName(root)
        if qn.namespace == XMI_NS and qn.localname == "XMI":
            self.error(doc, root.sourceline, "the file holds several root elements (xmi:XMI); "
                       "a model file must hold exactly one root element", "/")
            return None
        package = self.mm.by_uri(qn.namespace) if qn.namespace else None
        if package is None:
            known = ", ".join(p.nsURI for p in self.mm.packages())
            shown = f"'{qn.namespace}'" if qn.namespace else "no namespace"
            self.error(doc, root.sourceline, f"wrong namespace: the root element <{root.tag if not qn.namespace else qn.localname}> "
                       f"has {shown}; expected one of {known}", "/")
            return None
        eclass = package.epackage.getEClassifier(qn.localname)
        if eclass is None or not hasattr(eclass, "eAllSuperTypes"):
            names = [c.name for c in package.classifiers() if hasattr(c, "eAllSuperTypes") and not c.abstract]
            self.error(doc, root.sourceline, f"unknown root class '{qn.localname}' in package "
                       f"'{package.name}'{_suggest(qn.localname, names)}", "/")
            return None
        if eclass.abstract or eclass.interface:
            self.error(doc, root.sourceline, f"the root class {_qualified_name(eclass)} is abstract; "
                       "use one of its concrete subclasses", "/")
            return None
        if expected is not None and _qualified_name(eclass) != expected:
            self.error(doc, root.sourceline, f"wrong root class: the file holds {_a(_qualified_name(eclass))}; "
                       f"expected {_a(expected)}", "/")
            return None
        if expected is None:
            roots = self.root_classes()
            if _qualified_name(eclass) not in roots:
                self.error(doc, root.sourceline, f"wrong root class: {_qualified_name(eclass)} is a part of "
                           f"other model elements, not a model of its own; a model file holds one of "
                           f"{', '.join(roots)}", "/")
                return None
        self.element(doc, root, eclass, "/")
        return doc

    def root_classes(self) -> list[str]:
        """The concrete classes that no containment holds: the roots a model file may have."""
        classes = [c for p in self.mm.packages() for c in p.classifiers() if hasattr(c, "eAllSuperTypes")]
        held = [f.eType for c in classes for f in c.eStructuralFeatures if getattr(f, "containment", False)]
        return [_qualified_name(c) for c in classes
                if not c.abstract and not any(_conforms(c, t) for t in held)]

    # -- one element -----------------------------------------------------

    def element(self, doc: _Document, el: Any, eclass: Any, path: str) -> None:
        node = _Node(el, eclass, path)
        doc.nodes[el] = node
        line = el.sourceline
        counts: dict[str, int] = {}
        known = [f.name for f in _features(eclass)]
        for key, value in el.attrib.items():
            qn = etree.QName(key)
            if qn.namespace == XMI_NS and qn.localname in _XMI_ATTRIBUTES:
                if qn.localname == "id":
                    self.identify(doc, node, value)
                continue
            if qn.namespace == XSI_NS and qn.localname in _XSI_ATTRIBUTES:
                continue
            if qn.namespace:
                self.error(doc, line, f"unknown attribute '{key}' on {eclass.name}; remove it", path)
                continue
            feat = _feature(eclass, qn.localname)
            if feat is None or feat.derived or feat.transient:
                self.error(doc, line, f"unknown attribute '{qn.localname}' on {eclass.name}"
                           f"{_suggest(qn.localname, known)}; known features: {', '.join(known)}", path)
                continue
            if not _is_reference(feat):
                tokens = value.split() if feat.many else [value]
                for token in tokens:
                    self.value(doc, node, feat, token, line)
                counts[feat.name] = counts.get(feat.name, 0) + len(tokens)
            elif feat.containment:
                self.error(doc, line, f"'{feat.name}' of {eclass.name} contains elements: write it as "
                           f"child elements <{feat.name}>, not as an attribute", path)
                counts[feat.name] = counts.get(feat.name, 0) + 1
            else:
                tokens = value.split()
                for token in tokens:
                    doc.refs.append(_Ref(node, feat, token, line, "#" in token))
                counts[feat.name] = counts.get(feat.name, 0) + len(tokens)

        indices: dict[str, int] = {}
        for child in el:
            if not isinstance(child.tag, str):
                continue  # comments and processing instructions
            qn = etree.QName(child)
            if qn.namespace == XMI_NS and qn.localname == "Extension":
                continue  # XMI's extension mechanism: tools ignore what they do not know
            cline = child.sourceline
            feat = _feature(eclass, qn.localname)
            if feat is None or feat.derived or feat.transient:
                self.error(doc, cline, f"unknown element <{qn.localname}> in {eclass.name}"
                           f"{_suggest(qn.localname, known)}; known features: {', '.join(known)}", path)
                continue
            counts[feat.name] = counts.get(feat.name, 0) + 1
            if child.get(f"{{{XSI_NS}}}nil") == "true":
                continue
            if not _is_reference(feat):
                self.value(doc, node, feat, child.text or "", cline, element=True)
                continue
            if not feat.containment:
                href = child.get("href")
                if href is None:
                    self.error(doc, cline, f"the reference <{feat.name}> needs an href=\"file#fragment\" "
                               "attribute (or write the reference as an attribute of its owner)", path)
                else:
                    doc.refs.append(_Ref(node, feat, href.strip(), cline, True))
                continue
            index = indices.get(feat.name, 0)
            indices[feat.name] = index + 1
            child_class = self.child_class(doc, child, feat, path)
            if child_class is None:
                continue
            self.element(doc, child, child_class, _child_path(path, feat, child, child_class, index))

        for feat in _features(eclass):
            n = counts.get(feat.name, 0)
            if feat.upperBound != -1 and n > feat.upperBound:
                self.error(doc, line, f"too many values for '{feat.name}' of {eclass.name}: {n}, "
                           f"at most {feat.upperBound} allowed", path)
            elif n < feat.lowerBound:
                if not feat.many and not _is_reference(feat) and _may_be_omitted(feat):
                    continue
                if n == 0:
                    what = "child element" if _is_reference(feat) and feat.containment else "attribute"
                    self.error(doc, line, f"missing required {what} '{feat.name}' of {eclass.name}"
                               f"{'' if feat.lowerBound == 1 else f' (at least {feat.lowerBound} values)'}",
                               path)
                else:
                    self.error(doc, line, f"too few values for '{feat.name}' of {eclass.name}: {n}, "
                               f"at least {feat.lowerBound} required", path)

    def child_class(self, doc: _Document, child: Any, feat: Any, path: str) -> Any:
        """The class a contained child element instantiates, or ``None`` (reported)."""
        etype = feat.eType
        declared = child.get(f"{{{XSI_NS}}}type") or child.get(f"{{{XMI_NS}}}type")
        line = child.sourceline
        if declared is None:
            if etype.abstract or etype.interface:
                subs = self.concrete_subclasses(etype)
                self.error(doc, line, f"<{feat.name}> needs an xsi:type: {etype.name} is abstract; "
                           f"give one of {', '.join(subs)}", path)
                return None
            return etype
        prefix, _, name = declared.rpartition(":")
        ns = child.nsmap.get(prefix or None)
        package = self.mm.by_uri(ns) if ns else None
        if package is None:
            self.error(doc, line, f"xsi:type '{declared}': the prefix '{prefix}' is not bound to a "
                       "highlap-mde namespace", path)
            return None
        eclass = package.epackage.getEClassifier(name)
        if eclass is None or not hasattr(eclass, "eAllSuperTypes"):
            self.error(doc, line, f"xsi:type '{declared}': no class '{name}' in package '{package.name}'"
                       f"; expected one of {', '.join(self.concrete_subclasses(etype))}", path)
            return None
        if not _conforms(eclass, etype):
            self.error(doc, line, f"xsi:type '{declared}' is not {_a(etype.name)}; <{feat.name}> takes "
                       f"one of {', '.join(self.concrete_subclasses(etype))}", path)
            return None
        if eclass.abstract or eclass.interface:
            self.error(doc, line, f"xsi:type '{declared}' is abstract; use one of "
                       f"{', '.join(self.concrete_subclasses(eclass))}", path)
            return None
        return eclass

    def concrete_subclasses(self, etype: Any) -> list[str]:
        found = []
        for p in self.mm.packages():
            for c in p.classifiers():
                if hasattr(c, "eAllSuperTypes") and not c.abstract and _conforms(c, etype):
                    found.append(f"{p.nsPrefix}:{c.name}")
        return found

    def value(self, doc: _Document, node: _Node, feat: Any, text: str, line: int,
              element: bool = False) -> None:
        etype = feat.eType
        if element:
            text = text.strip() if getattr(etype, "name", "") != "EString" else text
        if isinstance(etype, EEnum):
            names = [lit.name for lit in etype.eLiterals]
            if text not in names:
                self.error(doc, line, f"unknown enum literal '{text}' for '{feat.name}' of "
                           f"{node.eclass.name}{_suggest(text, names)}; expected one of {', '.join(names)}",
                           node.path)
            return
        parser = _PARSERS.get(getattr(etype, "name", ""))
        if parser is not None and not parser[0](text):
            self.error(doc, line, f"bad value '{text}' for '{feat.name}' of {node.eclass.name}: "
                       f"expected {parser[1]}", node.path)

    def identify(self, doc: _Document, node: _Node, value: str) -> None:
        first = doc.ids.get(value)
        if first is not None:
            self.error(doc, node.el.sourceline, f"duplicate xmi:id '{value}' (first used at line "
                       f"{first.el.sourceline}); every xmi:id must be unique in a file", node.path)
            return
        doc.ids[value] = node

    # -- references ------------------------------------------------------

    def resolve_references(self, doc: _Document) -> None:
        # a whole missing or unreadable document (e.g. a moved output folder) is one
        # diagnostic at its first reference, with the count, not one per reference
        unreadable: dict[str, list[_Ref]] = {}
        for ref in doc.refs:
            feat = ref.feat
            other: _Document | None = None
            if ref.href or "#" in ref.token:
                target, why, other = self.external(doc, ref.token)
                if target is None and other is None and why in self.others.values():
                    unreadable.setdefault(why, []).append(ref)
                    continue
            else:
                target, why = self.fragment(doc, ref.token)
            if other is not None and other.errors and other.real not in self.reported:
                self.reported.add(other.real)
                first = other.errors[0]
                self.error(doc, ref.line, f"the referenced file '{other.file}' has {len(other.errors)} "
                           f"structural error(s), the first at line {first.line}: {first.message}; "
                           f"validate '{other.file}' and fix it", ref.node.path)
            if target is None:
                kind = "unresolved href" if ref.href or "#" in ref.token else "dangling reference"
                self.error(doc, ref.line, f"{kind} '{feat.name}' -> '{ref.token}': {why}", ref.node.path)
                continue
            if not _conforms(target.eclass, feat.eType):
                self.error(doc, ref.line, f"reference '{feat.name}' -> '{ref.token}' points to "
                           f"{_a(target.eclass.name)} at {target.path}; expected {_a(feat.eType.name)}",
                           ref.node.path)
        for why, refs in unreadable.items():
            head = refs[0]
            count = (f"{len(refs)} references of this file point into it, the first here" if len(refs) > 1
                     else "the only reference to it")
            self.error(doc, head.line, f"unresolved href '{head.feat.name}' -> '{head.token}': {why}; {count} "
                       f"(a moved or deleted file: put it back or fix the hrefs)", head.node.path)

    def fragment(self, doc: _Document, frag: str) -> tuple[_Node | None, str]:
        """The element an intra-file fragment names: an xmi:id or ``//@feature.index/...``."""
        if not frag.startswith("/"):
            node = doc.ids.get(frag)
            if node is None:
                hint = _suggest(frag, list(doc.ids))
                return None, f"no element has the xmi:id '{frag}' in this file{hint}"
            return node, ""
        segments = frag.split("/")[1:]
        if segments and segments[0] in ("", "0"):
            segments = segments[1:]  # "//@a.0" or "/0/@a.0": from the (first) root
        el = doc.root
        for seg in segments:
            m = re.fullmatch(r"@([A-Za-z_][\w]*)(?:\.(\d+))?", seg)
            if m is None:
                return None, f"'{seg}' is not a fragment segment of the form @feature.index"
            name, index = m.group(1), int(m.group(2) or 0)
            kids = [c for c in el if isinstance(c.tag, str) and etree.QName(c).localname == name]
            if index >= len(kids):
                return None, f"the element has {len(kids)} <{name}> child element(s), so '{seg}' is out of range"
            el = kids[index]
        node = doc.nodes.get(el)
        if node is None:
            return None, "the fragment names an element that is not a model element"
        return node, ""

    def external(self, doc: _Document, token: str) -> tuple[_Node | None, str, _Document | None]:
        """The element an ``href`` names in another file (read with lxml, not loaded),
        why there is none, and the other file's document."""
        file_part, _, frag = token.partition("#")
        if not file_part:
            return (*self.fragment(doc, frag), None)
        if re.match(r"[A-Za-z][A-Za-z0-9+.-]+:", file_part) and not file_part.startswith("file:"):
            return None, f"only relative file references are supported, not '{file_part}'", None
        rel = unquote(file_part.removeprefix("file://").removeprefix("file:"))
        target = self.resolved(doc.real.parent / rel)
        if target == self.resolved(doc.real):
            return (*self.fragment(doc, frag), None)
        other = self.other_document(target, rel)
        if isinstance(other, str):
            return None, other, None
        node, why = self.fragment(other, frag)
        if node is None:
            return None, why.replace("in this file", f"in '{rel}'"), other
        return node, "", other

    def resolved(self, path: Path) -> Path:
        """``path.resolve()``, once per path (every href of a file names the same few files)."""
        out = self._resolved.get(path)
        if out is None:
            out = self._resolved[path] = path.resolve()
        return out

    def other_document(self, target: Path, rel: str) -> _Document | str:
        if target in self.others:
            return self.others[target]
        result: _Document | str
        if not target.is_file():
            result = f"the file '{rel}' does not exist (looked for {target})"
        else:
            try:
                parser = etree.XMLParser(resolve_entities=False, no_network=True)
                root = etree.parse(str(target), parser).getroot()
            except (OSError, etree.XMLSyntaxError) as exc:
                result = f"the file '{rel}' cannot be read as XML ({exc}); validate it first"
            else:
                inner = _Checker(self.mm)
                inner.others = self.others
                doc = inner.document(root, rel, target, None)
                if doc is None:
                    result = f"the file '{rel}' is not a highlap-mde model ({inner.diagnostics[0].message})"
                else:
                    self.others[target] = doc  # before its own references: a cycle of hrefs ends here
                    inner.resolve_references(doc)
                    doc.errors = [d for d in inner.diagnostics if d.severity == "error"]
                    result = doc
        self.others[target] = result
        return result


def _child_path(parent: str, feat: Any, el: Any, eclass: Any, index: int) -> str:
    """The model path of a contained element, keyed as ``resource.model_path`` keys it."""
    key = el.get("name") or el.get("label")
    if not key and el.get("number") is not None and _feature(eclass, "number") is not None:
        key = f"{eclass.name.lower()}{el.get('number')}"
    if not key and feat.many:
        key = str(index)
    step = f"{feat.name}[{key}]" if key else feat.name
    return ("" if parent == "/" else parent) + "/" + step


def check_structure(tree: Any, file: str, mm: Metamodel, expected: str | None = None) -> list[Diagnostic]:
    """Every structural problem of the parsed XMI ``tree`` of ``file``, in line order.

    ``tree`` is an lxml tree or element; ``expected`` the qualified root class
    (``"assembly.Assembly"``) or ``None`` for any class of our packages. ``href``\\ s
    are resolved relative to ``file``.
    """
    root = tree.getroot() if hasattr(tree, "getroot") else tree
    checker = _Checker(mm)
    doc = checker.document(root, file, Path(file).resolve(), expected)
    if doc is not None:
        checker.resolve_references(doc)
    return sorted(checker.diagnostics, key=lambda d: d.line)

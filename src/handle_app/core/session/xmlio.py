"""Strict XML reading and atomic writing for the session files.

Reading is strict (lxml without recover mode): a file that is not well-formed, or
that lacks an element or attribute the contract requires, raises
:class:`~handle_app.core.errors.SessionFormatError` naming the file and element.

Every element that a model reads is wrapped in a :class:`Node`, which remembers
which attributes and children were consumed. What was not consumed is unknown to
this version of the format and is kept as :class:`XmlExtras`, so that a file read
and written back keeps it (the contract: writers never drop what they read).
"""

from __future__ import annotations

import math
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, cast

from lxml import etree

from handle_app.core import files
from handle_app.core.errors import OutputTargetError, SessionFormatError, SessionMissingFileError

XML_DECLARATION = b'<?xml version="1.0" encoding="UTF-8"?>\n'
MAX_XML_BYTES = 256 << 20
"""Largest session XML file read (a data.xml of 100,000 frames is about 10 MB)."""
PLAIN_FLOAT = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
PLAIN_INT = re.compile(r"[+-]?\d+", re.ASCII)


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_read_umask()
"""Mode of files written atomically: what ``open()`` would give (mkstemp's 0600 is not)."""


@dataclass(frozen=True)
class XmlExtras:
    """Attributes and child elements of one element that the reader did not know.

    Children are kept serialised, so that two extras compare by content.
    """

    attributes: tuple[tuple[str, str], ...] = ()
    children: tuple[bytes, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.attributes or self.children)

    def apply(self, element: etree._Element) -> None:
        """Add the kept attributes and children to ``element`` (after the known ones)."""
        for name, value in self.attributes:
            if name not in element.attrib:
                element.set(name, value)
        for child in self.children:
            element.append(etree.fromstring(child))


NO_EXTRAS = XmlExtras()


def _parser() -> etree.XMLParser:
    return etree.XMLParser(
        recover=False,
        resolve_entities=False,
        no_network=True,
        remove_blank_text=True,
        huge_tree=False,
    )


def parse_xml_bytes(data: bytes, label: str) -> etree._Element:
    """Parse ``data`` strictly; ``label`` names the file in errors.

    A document type declaration is refused (session files have none; it is how entity
    definitions and references get in, which a writer could not write back).
    """
    try:
        root = etree.fromstring(data, _parser())
    except etree.XMLSyntaxError as exc:
        raise SessionFormatError(label, f"not well-formed XML: {exc.msg}") from exc
    docinfo: Any = root.getroottree().docinfo
    if docinfo.doctype or docinfo.internalDTD is not None:
        raise SessionFormatError(
            label, "has a <!DOCTYPE> declaration; session files have none (remove it and any entities)"
        )
    return root


def read_regular_file(path: Path, label: str, *, limit: int, named_by: str | None = None) -> bytes:
    """The bytes of the regular file at ``path`` (see :func:`handle_app.core.files.read_regular_file`:
    no FIFO hangs, no device fills the memory).

    Raises:
        SessionMissingFileError: there is no such file.
        SessionFormatError: it is not a regular file, too large, or cannot be read.
    """
    try:
        return files.read_regular_file(path, limit=limit)
    except files.FileReadError as problem:
        if problem.missing:
            raise SessionMissingFileError(label, named_by=named_by) from None
        raise SessionFormatError(label, f"{problem.problem}; replace it with the session's file") from None


def parse_xml_file(path: Path, label: str, *, named_by: str | None = None) -> etree._Element:
    """Read and strictly parse the XML file at ``path``; ``label`` names it in errors."""
    return parse_xml_bytes(read_regular_file(path, label, limit=MAX_XML_BYTES, named_by=named_by), label)


class Node:
    """One element being read: typed access that names the file and element on error."""

    def __init__(self, element: etree._Element, file: str, path: str | None = None) -> None:
        self.element = element
        self.file = file
        self.path = str(element.tag) if path is None else path
        self._used_attributes: set[str] = set()
        self._used_children: set[int] = set()
        self._used_tags: set[str] = set()

    # errors -----------------------------------------------------------------
    def error(self, problem: str) -> SessionFormatError:
        """A format error about this element."""
        return SessionFormatError(self.file, problem, element=self.path)

    # attributes ---------------------------------------------------------------
    def attr(self, name: str) -> str:
        """The attribute ``name``; it must be present."""
        value = self.optional_attr(name)
        if value is None:
            raise self.error(f"attribute '{name}' is missing")
        return value

    def optional_attr(self, name: str) -> str | None:
        """The attribute ``name``, or None where it is absent."""
        self._used_attributes.add(name)
        value = self.element.get(name)
        return None if value is None else str(value).strip()

    def attr_int(self, name: str) -> int:
        """The attribute ``name`` as an integer."""
        return self._to_int(self.attr(name), f"attribute '{name}'")

    def optional_attr_int(self, name: str) -> int | None:
        """The attribute ``name`` as an integer, or None where it is absent."""
        value = self.optional_attr(name)
        return None if value is None else self._to_int(value, f"attribute '{name}'")

    def attr_float(self, name: str) -> float:
        """The attribute ``name`` as a finite float."""
        return self._to_float(self.attr(name), f"attribute '{name}'")

    # children -------------------------------------------------------------------
    def _wrap(self, index: int, child: etree._Element, label: str | None) -> Node:
        self._used_children.add(index)
        name = label or str(child.tag)
        return Node(child, self.file, f"{self.path}/{name}" if self.path else name)

    def _elements(self) -> Iterator[tuple[int, etree._Element]]:
        for index, child in enumerate(self.element):
            if isinstance(child.tag, str):
                yield index, child

    def children(self, tag: str | None = None) -> list[Node]:
        """Every child element with ``tag`` (every child element when None), in order."""
        return [self._wrap(i, c, None) for i, c in self._elements() if tag is None or c.tag == tag]

    def take_child_elements(self, tag: str) -> Iterator[etree._Element]:
        """Every child element ``tag``, marked as read but not wrapped (for long, plain lists)."""
        self._used_tags.add(tag)
        return self.element.iterchildren(tag)

    def children_where(self, accept: Callable[[str], bool]) -> list[Node]:
        """Child elements whose tag ``accept`` takes, in order."""
        return [self._wrap(i, c, None) for i, c in self._elements() if accept(str(c.tag))]

    def optional_child(self, tag: str) -> Node | None:
        """The single child ``tag``, or None; two of them are an error."""
        found = [(i, c) for i, c in self._elements() if c.tag == tag]
        if len(found) > 1:
            raise self.error(f"element <{tag}> appears {len(found)} times; it must appear once")
        if not found:
            return None
        return self._wrap(found[0][0], found[0][1], None)

    def child(self, tag: str) -> Node:
        """The single child ``tag``; it must be present."""
        node = self.optional_child(tag)
        if node is None:
            raise self.error(f"element <{tag}> is missing")
        return node

    # text -------------------------------------------------------------------
    def text(self) -> str:
        """The element's text, stripped (empty string where there is none)."""
        return (self.element.text or "").strip()

    def float_text(self) -> float:
        """The element's text as a finite float."""
        return self._to_float(self.text(), "value")

    def int_text(self) -> int:
        """The element's text as an integer."""
        return self._to_int(self.text(), "value")

    def float_child(self, tag: str) -> float:
        """The text of the single child ``tag`` as a finite float."""
        return self.child(tag).float_text()

    def text_child(self, tag: str) -> str:
        """The text of the single child ``tag``."""
        return self.child(tag).text()

    def optional_text_child(self, tag: str) -> str | None:
        """The text of the child ``tag``, or None where it is absent."""
        node = self.optional_child(tag)
        return None if node is None else node.text()

    def xyz_child(self, tag: str) -> tuple[float, float, float]:
        """A child with ``<x>``, ``<y>``, ``<z>`` children."""
        return self.child(tag).xyz()

    def xyz(self) -> tuple[float, float, float]:
        """This element's ``<x>``, ``<y>``, ``<z>`` children."""
        return (self.float_child("x"), self.float_child("y"), self.float_child("z"))

    # extras -------------------------------------------------------------------
    def extras(self) -> XmlExtras:
        """What this element holds that the reader did not consume."""
        attributes = tuple(
            (str(k), str(v)) for k, v in self.element.attrib.items() if k not in self._used_attributes
        )
        if self._used_tags:  # a long list taken whole: find the few others without walking it
            condition = " and ".join(f"not(self::{tag})" for tag in sorted(self._used_tags))
            others = cast(list[etree._Element], self.element.xpath(f"*[{condition}]"))
            children = tuple(
                etree.tostring(c) for c in others if self.element.index(c) not in self._used_children
            )
        else:
            children = tuple(
                etree.tostring(c)
                for i, c in enumerate(self.element)
                if isinstance(c.tag, str) and i not in self._used_children
            )
        return XmlExtras(attributes, children)

    # conversions -------------------------------------------------------------
    def _to_float(self, raw: str, what: str) -> float:
        return parse_float(
            raw, lambda: self.error(f"{what} '{raw}' is not a number (a finite decimal such as 12.5)")
        )

    def _to_int(self, raw: str, what: str) -> int:
        return parse_int(raw, lambda: self.error(f"{what} '{raw}' is not an integer"))


def parse_float(raw: str, error: Callable[[], Exception]) -> float:
    """``raw`` as a finite decimal number (``12``, ``-0.5``, ``1e-3``), else ``error()``.

    Stricter than ``float()``, which takes ``4_5`` (45), ``inf``, ``nan`` and
    non-ASCII digits.
    """
    text = raw.strip()
    if not PLAIN_FLOAT.fullmatch(text):
        raise error()
    value = float(text)
    if not math.isfinite(value):
        raise error()
    return value


def parse_int(raw: str, error: Callable[[], Exception]) -> int:
    """``raw`` as a decimal integer (ASCII digits, an optional sign), else ``error()``."""
    text = raw.strip()
    if not PLAIN_INT.fullmatch(text):
        raise error()
    return int(text)


def read_root(path: Path, label: str, tag: str, *, named_by: str | None = None) -> Node:
    """Parse ``path`` and check that its root element is ``<tag>``."""
    root = parse_xml_file(path, label, named_by=named_by)
    if root.tag != tag:
        raise SessionFormatError(label, f"root element is <{root.tag}>, expected <{tag}>")
    return Node(root, label)


# writing -------------------------------------------------------------------------


def sub(parent: etree._Element, tag: str, text: str | None = None, **attributes: str) -> etree._Element:
    """Append a child ``<tag>`` with ``text`` and ``attributes`` to ``parent``."""
    child = etree.SubElement(parent, tag, {k: v for k, v in attributes.items()})
    if text is not None:
        child.text = text
    return child


def fmt_float(value: float) -> str:
    """Shortest text that reads back as exactly ``value`` (configuration files)."""
    return repr(float(value))


def fmt_fixed(value: float) -> str:
    """Six decimals, as the thesis writes its results (output files)."""
    return f"{float(value):.6f}"


def sub_xyz(parent: etree._Element, tag: str, xyz: Iterable[float]) -> etree._Element:
    """Append ``<tag><x/><y/><z/></tag>`` with fixed six-decimal values."""
    node = etree.SubElement(parent, tag)
    for name, value in zip(("x", "y", "z"), xyz, strict=True):
        sub(node, name, fmt_fixed(value))
    return node


def xml_bytes(root: etree._Element) -> bytes:
    """The document: the contract's declaration and the indented tree."""
    etree.indent(root, space="  ")
    return XML_DECLARATION + etree.tostring(root, encoding="UTF-8", xml_declaration=False) + b"\n"


def check_write_target(path: Path) -> None:
    """Refuse to write ``path`` unless it is a regular file or absent, in an existing folder.

    An atomic write replaces the target by renaming over it: a device, FIFO, socket or
    symbolic link there would be replaced by a plain file, and a folder cannot be.

    Raises:
        OutputTargetError: the target or its folder is not one handle-app writes to.
    """
    path = Path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise OutputTargetError(f"{path}: cannot be written: {exc.strerror or exc}") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise OutputTargetError(
            f"{path}: is {files.file_kind(info.st_mode)}; handle-app writes only regular files, "
            "so name a file (nothing was written)"
        )
    parent = path.parent
    if not parent.is_dir():
        what = "does not exist" if not parent.exists() else "is not a folder"
        raise OutputTargetError(f"{path}: its folder {parent} {what}; create it or name another file")


@contextmanager
def atomic_output(path: Path, *, suffix: str | None = None) -> Iterator[tuple[IO[bytes], Path]]:
    """Open a temporary file beside ``path``; on success it is fsynced and renamed over it.

    Yields the open binary file and its temporary path (for writers, such as
    ``cv2.FileStorage``, that want a path). On error the temporary file is removed
    and ``path`` is untouched.

    Raises:
        OutputTargetError: ``path`` is not a regular file or absent
            (:func:`check_write_target`), or its folder cannot be written.
    """
    path = Path(path)
    check_write_target(path)
    directory = path.parent
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=suffix if suffix is not None else ".tmp", dir=directory
        )
    except OSError as exc:
        raise OutputTargetError(f"{path}: cannot be written in {directory}: {exc.strerror or exc}") from None
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "r+b") as handle:
            yield handle, tmp
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputTargetError(f"{path}: cannot be written: {exc.strerror or exc}") from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_directory(directory)


def fsync_directory(directory: Path) -> None:
    """Make ``directory``'s entries (files created, renamed or removed in it) durable; a
    filesystem that cannot fsync a folder is left as it is."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a crash leaves the old file or the new, never half."""
    with atomic_output(path) as (handle, _tmp):
        handle.write(data)


def write_bytes_unsynced(path: Path, data: bytes) -> os.stat_result:
    """Write ``data`` to ``path`` as ``Path.write_bytes`` does (no fsync: for a private
    staging folder made durable as a whole) and return the file's status as written
    (``os.fstat`` before closing: no second look-up of the path)."""
    handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_BINARY", 0), 0o666)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(handle, view) :]
        return os.fstat(handle)
    finally:
        os.close(handle)


def write_xml_atomic(path: Path, root: etree._Element) -> None:
    """Write the XML tree ``root`` to ``path`` atomically."""
    write_bytes_atomic(path, xml_bytes(root))

"""Strict, safe reading of the URDF elements the dynamics needs (links, joints, inertials).

The XML is parsed by lxml without recovery (a malformed or truncated file is an error naming
its line, never a smaller robot; an XML declaration of a version libxml2 does not know, such as
minitaur's ``"0.0"``, is read as 1.0 with a note, as Pinocchio's parser reads it), without entity expansion, DTD loading or network access
(XXE and billion laughs cannot happen: a document with a DOCTYPE is refused), and with
libxml2's nesting-depth limit. Numbers must be plain decimal literals and finite; an inertia must
be positive semi-definite, unless ``inertia_fix="nearest_psd"`` projects it. Everything
else in the file (visuals, collisions, limits, dynamics, transmissions, materials, gazebo
tags) is counted, not interpreted.

References
----------
ROS URDF specification, http://wiki.ros.org/urdf/XML.
"""

from __future__ import annotations

import collections
import dataclasses
import io
import os
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot._errors import shown

Array = NDArray[np.float64]

MAX_BYTES = 100 * 2**20
"""Largest URDF file read (URDFs of real robots are well under 1 MB; meshes are separate)."""
MAX_LINKS = 10_000
"""Most links accepted in one file."""

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def fail(message: str) -> ValueError:
    """The loader's error: ``urdf: <message>``."""
    return ValueError(f"urdf: {message}")


@dataclasses.dataclass(frozen=True)
class Inertial:
    """A link's ``<inertial>``: mass, CoM placement (4, 4) and inertia about the CoM (3, 3)."""

    mass: float
    origin: Array
    inertia: Array

    @property
    def is_zero(self) -> bool:
        """No mass and no inertia (the same as no ``<inertial>``)."""
        return self.mass == 0.0 and not self.inertia.any()


@dataclasses.dataclass(frozen=True)
class Link:
    name: str
    line: int
    inertial: Inertial | None


@dataclasses.dataclass(frozen=True)
class Mimic:
    master: str
    multiplier: float
    offset: float


@dataclasses.dataclass(frozen=True)
class Joint:
    name: str
    line: int
    type: str
    parent: str
    child: str
    origin: Array
    axis: Array
    mimic: Mimic | None


@dataclasses.dataclass(frozen=True)
class Document:
    """The parsed file: robot name, links (file order), joints (file order), ignored counts,
    and notes on what was read otherwise than written (the loader's report shows them)."""

    name: str
    links: dict[str, Link]
    joints: list[Joint]
    ignored: dict[str, int]
    notes: tuple[str, ...] = ()


# --------------------------------------------------------------------------- XML


#: An XML declaration at the very start (after a UTF-8 byte order mark), and its version.
_DECLARATION = re.compile(rb"\A(?:\xef\xbb\xbf)?<\?xml\s+version\s*=\s*(['\"])([0-9]+\.[0-9]+)\1")


def _declared_version(data: bytes) -> tuple[bytes, str | None]:
    """The file with a version libxml2 does not know (XML has ``1.x`` only; minitaur's URDF
    declares ``"0.0"``) read as ``1.0``, as TinyXML (Pinocchio's parser) reads any; and the
    note saying so (None where the file is read as it is)."""
    found = _DECLARATION.match(data)
    if found is None or re.fullmatch(rb"1\.[0-9]+", found.group(2)):
        return data, None
    version = found.group(2).decode("ascii")
    start, end = found.span(2)
    note = f"read the XML declaration's version {version!a} as 1.0"
    return data[:start] + b"1.0" + data[end:], note


def _xml_root(path: str) -> tuple[Any, str | None]:
    """The root element of the file, and a note on its XML declaration (or None)."""
    from lxml import etree

    size = os.path.getsize(path)
    if size > MAX_BYTES:
        raise fail(
            f"{shown(path)} is {size / 2**20:.0f} MB; at most {MAX_BYTES // 2**20} MB is read"
        )
    parser = etree.XMLParser(
        recover=False,
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
    )
    try:
        with open(path, "rb") as stream:
            data, note = _declared_version(stream.read(MAX_BYTES + 1))
        tree = etree.parse(io.BytesIO(data), parser)
    except etree.XMLSyntaxError as exc:
        line, column = exc.position if exc.position else ("?", "?")
        msg = re.sub(r", line \d+, column \d+$", "", str(exc.msg))
        raise fail(
            f"{shown(path)} is not well-formed XML: line {line}, column {column}: {msg}"
        ) from None
    except OSError as exc:
        raise ValueError(f"path: cannot read {shown(path)} ({exc})") from None
    if tree.docinfo.doctype:
        raise fail(
            f"{shown(path)} has a DOCTYPE (DTD, entities), which a URDF does not use; remove it"
        )
    return tree.getroot(), note


def _where(elem: Any) -> str:
    return f"line {elem.sourceline}"


def _numbers(elem: Any, attr: str, count: int, default: str | None = None) -> tuple[float, ...]:
    """``count`` finite decimal numbers from an attribute (whitespace separated)."""
    raw = elem.get(attr, default)
    tag = elem.tag
    if raw is None:
        raise fail(f"{_where(elem)}: <{tag}> needs the attribute {shown(attr)}")
    parts = raw.split()
    if len(parts) != count or not all(_NUMBER.fullmatch(p) for p in parts):
        raise fail(f'{_where(elem)}: <{tag} {attr}="{raw}"> needs {count} plain number(s)')
    values = tuple(float(p) for p in parts)
    if not all(np.isfinite(values)):
        raise fail(f'{_where(elem)}: <{tag} {attr}="{raw}"> is not finite')
    return values


def _one(parent: Any, tag: str, owner: str) -> Any:
    """The single child element ``tag`` (or None); two of them are an error."""
    found = parent.findall(tag)
    if len(found) > 1:
        raise fail(f"{_where(found[1])}: {owner} has {len(found)} <{tag}> elements; give one")
    return found[0] if found else None


def rpy_matrix(roll: float, pitch: float, yaw: float) -> Array:
    """URDF rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z), (3, 3)."""
    si, sj, sk = np.sin(roll), np.sin(pitch), np.sin(yaw)
    ci, cj, ck = np.cos(roll), np.cos(pitch), np.cos(yaw)
    cc, cs = ci * ck, ci * sk
    sc, ss = si * ck, si * sk
    return np.array(
        [
            [cj * ck, sj * sc - cs, sj * cc + ss],
            [cj * sk, sj * ss + cc, sj * cs - sc],
            [-sj, cj * si, cj * ci],
        ]
    )


def _origin(elem: Any) -> Array:
    """The homogeneous transform (4, 4) of an ``<origin>`` element (identity if absent)."""
    T = np.eye(4)
    if elem is not None:
        T[:3, 3] = _numbers(elem, "xyz", 3, "0 0 0")
        T[:3, :3] = rpy_matrix(*_numbers(elem, "rpy", 3, "0 0 0"))
    return T


# --------------------------------------------------------------------------- elements


#: The ways :func:`read` treats an inertia that is not positive semi-definite.
INERTIA_FIXES = ("nearest_psd",)


def nearest_psd(inertia: Array) -> tuple[Array, str]:
    """The positive semi-definite matrix nearest to a symmetric one in the Frobenius norm,
    by clipping its negative eigenvalues to zero (Higham 1988), and a phrase for the report.

    The triangle inequality of the principal moments (each at most the sum of the other two,
    as for every real mass distribution) is not enforced: no inertia the loader reads is held
    to it (nor does Pinocchio check it), and clipping can break it (moments 0.3, 0.1, -0.02
    become 0.3, 0.1, 0); the phrase says so where the result breaks it.
    """
    w, V = np.linalg.eigh(inertia)
    clipped = np.maximum(w, 0.0)
    fixed = (V * clipped) @ V.T
    fixed = 0.5 * (fixed + fixed.T)
    a, b, c = np.sort(clipped)
    scale = max(float(c), 1e-300)
    phrase = f"eigenvalue {float(w.min()):.3g} kg m^2 clipped to 0"
    if c > a + b + 1e-12 * scale:
        phrase += "; its principal moments break the triangle inequality, as no real body's do"
    return fixed, phrase


def _inertial(
    elem: Any, link: str, fix: str | None = None, notes: list[str] | None = None
) -> Inertial | None:
    inertial = _one(elem, "inertial", f"link {shown(link)}")
    if inertial is None:
        return None
    owner = f"link {shown(link)}"
    mass_el = _one(inertial, "mass", owner)
    if mass_el is None:
        raise fail(f"{_where(inertial)}: link {shown(link)} has an <inertial> without <mass>")
    (mass,) = _numbers(mass_el, "value", 1)
    if mass < 0:
        raise fail(f"{_where(mass_el)}: link {shown(link)} has mass {mass}; masses must be >= 0")
    inertia_el = _one(inertial, "inertia", owner)
    if inertia_el is None:
        raise fail(f"{_where(inertial)}: link {shown(link)} has an <inertial> without <inertia>")
    missing = [a for a in _INERTIA if inertia_el.get(a) is None]
    if missing:
        raise fail(
            f"{_where(inertia_el)}: link {shown(link)} <inertia> lacks {', '.join(missing)} "
            "(give all of ixx, ixy, ixz, iyy, iyz, izz)"
        )
    ixx, ixy, ixz, iyy, iyz, izz = (_numbers(inertia_el, a, 1)[0] for a in _INERTIA)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=np.float64)
    scale = max(1.0, float(np.abs(inertia).max()))
    least = float(np.linalg.eigvalsh(inertia).min())
    if least < -1e-12 * scale:
        if fix is None:
            raise fail(
                f"{_where(inertia_el)}: link {shown(link)} has an inertia that is not positive "
                f"semi-definite (an eigenvalue of {least:.3g} kg m^2); correct it, or load with "
                'inertia_fix="nearest_psd" to project it'
            )
        inertia, phrase = nearest_psd(inertia)
        if notes is not None:
            notes.append(
                f"projected the inertia of link {shown(link)} to the nearest positive "
                f"semi-definite one ({phrase})"
            )
    return Inertial(mass, _origin(_one(inertial, "origin", owner)), inertia)


def _name(elem: Any, what: str) -> str:
    name = elem.get("name")
    if not name:
        raise fail(f"{_where(elem)}: a <{what}> without a name")
    return str(name)


def _link_ref(elem: Any, tag: str, joint: str) -> str:
    ref = _one(elem, tag, f"joint {shown(joint)}")
    if ref is None or not ref.get("link"):
        raise fail(f'{_where(elem)}: joint {shown(joint)} needs <{tag} link="..."/>')
    return str(ref.get("link"))


def _mimic(elem: Any, joint: str) -> Mimic | None:
    mimic = _one(elem, "mimic", f"joint {shown(joint)}")
    if mimic is None:
        return None
    master = mimic.get("joint")
    if not master:
        raise fail(f'{_where(mimic)}: joint {shown(joint)} has a <mimic> without joint="..."')
    (mul,) = _numbers(mimic, "multiplier", 1, "1")
    (off,) = _numbers(mimic, "offset", 1, "0")
    return Mimic(str(master), mul, off)


def _joint(elem: Any) -> Joint:
    name = _name(elem, "joint")
    kind = elem.get("type")
    if not kind:
        raise fail(f"{_where(elem)}: joint {shown(name)} has no type")
    axis_el = _one(elem, "axis", f"joint {shown(name)}")
    axis = np.array(_numbers(axis_el, "xyz", 3, "1 0 0") if axis_el is not None else (1.0, 0, 0))
    return Joint(
        name=name,
        line=int(elem.sourceline or 0),
        type=str(kind),
        parent=_link_ref(elem, "parent", name),
        child=_link_ref(elem, "child", name),
        origin=_origin(_one(elem, "origin", f"joint {shown(name)}")),
        axis=axis,
        mimic=_mimic(elem, name),
    )


def _count_ignored(elem: Any, counts: collections.Counter[str]) -> None:
    for child in elem:
        if isinstance(child.tag, str) and child.tag not in ("inertial",):
            counts[f"<{child.tag}>"] += 1


def read(path: str, inertia_fix: str | None = None) -> Document:
    """Parse a URDF file strictly; raises ``ValueError("urdf: ...")`` naming the line.

    ``inertia_fix="nearest_psd"`` projects an inertia that is not positive semi-definite
    (:func:`nearest_psd`) instead of refusing it, with a note per link."""
    if inertia_fix is not None and inertia_fix not in INERTIA_FIXES:
        raise ValueError(f"inertia_fix: expected None or 'nearest_psd', got {shown(inertia_fix)}")
    root, note = _xml_root(path)
    fixed: list[str] = []
    if root.tag != "robot":
        raise fail(
            f"{shown(path)} line {root.sourceline}: the root element is <{root.tag}>, not <robot>"
        )
    links: dict[str, Link] = {}
    joints: list[Joint] = []
    ignored: collections.Counter[str] = collections.Counter()
    for elem in root:
        tag = elem.tag
        if not isinstance(tag, str):
            continue
        if tag.startswith("{") and "xacro" in tag:
            raise fail(
                f"{_where(elem)}: xacro elements; expand the file first (xacro in.xacro > out.urdf)"
            )
        if tag == "link":
            name = _name(elem, "link")
            if name in links:
                raise fail(f"{_where(elem)}: two links are named {shown(name)}")
            if len(links) >= MAX_LINKS:
                raise fail(f"more than {MAX_LINKS:,} links; not supported")
            inertial = _inertial(elem, name, inertia_fix, fixed)
            links[name] = Link(name, int(elem.sourceline or 0), inertial)
            _count_ignored(elem, ignored)
        elif tag == "joint":
            joints.append(_joint(elem))
            for child in elem:
                if isinstance(child.tag, str) and child.tag in (
                    "limit",
                    "dynamics",
                    "safety_controller",
                    "calibration",
                ):
                    ignored[f"<{child.tag}>"] += 1
        else:
            ignored[f"<{tag}>"] += 1
    notes = (*(() if note is None else (note,)), *fixed)
    return Document(str(root.get("name", "")), links, joints, dict(ignored), notes)

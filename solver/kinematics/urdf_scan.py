"""A URDF read once, cheaply and without recursion, before any parser of ours or pinocchio's sees it.

pinocchio's URDF parser recurses along the kinematic tree (a 4,000-deep chain of
fixed joints overflows the C stack and kills the process) and allocates per
joint. So a URDF text is first streamed through expat (linear time, no
recursion, no entity expansion: DOCTYPE declarations are refused) and checked
against size limits: bytes, elements, links, joints, movable joints, and the
depth of the kinematic tree, computed iteratively. Mimic joints are found here
too, on the parsed elements.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..model.errors import URDFError

MAX_BYTES = 4_000_000
MAX_ELEMENTS = 50_000
MAX_LINKS = 1024
MAX_JOINTS_ALL = 1024  # every joint, fixed ones included
MAX_MOVABLE = 256  # revolute, continuous and prismatic joints: the spec's joint cap
MAX_DEPTH = 256  # joints (fixed ones included) from the root to the deepest link

MOVABLE = {"revolute", "continuous", "prismatic"}


def _refused(message: str, oversized: bool = False) -> URDFError:
    """A URDF refused before parsing (``oversized``: a size limit), on the field that holds it."""
    return URDFError("robot.urdf", message, oversized=oversized)


@dataclass(frozen=True)
class Scan:
    links: int
    joints: int
    movable: int
    depth: int
    mimic: tuple[str, ...]


def _depth(parent_of: dict[str, str]) -> int:
    """Most joints on a path from a root link, iteratively (memoised); a cycle is an error."""
    depth: dict[str, int] = {}
    for start in parent_of:
        path, link = [], start
        on_path = set()
        while link in parent_of and link not in depth:
            if link in on_path:
                raise _refused(f"the joints form a cycle through link {link!r}")
            on_path.add(link)
            path.append(link)
            link = parent_of[link]
        d = depth.get(link, 0)
        for node in reversed(path):
            d += 1
            depth[node] = d
    return max(depth.values(), default=0)


def scan(text: str) -> Scan:
    """Check a URDF text against the limits above; raise :class:`URDFError` on ``robot.urdf`` if it breaks one."""
    data = text.encode("utf-8")
    if len(data) > MAX_BYTES:
        raise _refused(f"larger than {MAX_BYTES} bytes", oversized=True)
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise _refused("DOCTYPE and ENTITY declarations are not accepted in a URDF")
    elements = links = joints = movable = 0
    parent_of: dict[str, str] = {}
    mimic: list[str] = []
    open_joint: dict[str, str | None] | None = None
    try:
        for event, el in ET.iterparse(io.BytesIO(data), events=("start", "end")):
            if event == "start":
                elements += 1
                if elements > MAX_ELEMENTS:
                    raise _refused(f"more than {MAX_ELEMENTS} XML elements", oversized=True)
                if el.tag == "joint" and open_joint is None:
                    open_joint = {"name": el.get("name"), "type": el.get("type"), "parent": None, "child": None}
                elif el.tag == "link" and open_joint is None:
                    links += 1
                elif open_joint is not None and el.tag in ("parent", "child"):
                    open_joint[el.tag] = el.get("link")
                elif open_joint is not None and el.tag == "mimic":
                    mimic.append(str(open_joint["name"]))
                continue
            if el.tag == "joint" and open_joint is not None:
                joints += 1
                movable += open_joint["type"] in MOVABLE
                if open_joint["child"] and open_joint["parent"]:
                    parent_of[open_joint["child"]] = open_joint["parent"]
                open_joint = None
            el.clear()  # keep memory flat however long the text
    except ET.ParseError as exc:
        raise _refused(f"not a valid URDF: {exc}") from None
    for what, n, cap in (("links", links, MAX_LINKS), ("joints", joints, MAX_JOINTS_ALL)):
        if n > cap:
            raise _refused(f"{n} {what}, more than the {cap} accepted", oversized=True)
    if movable > MAX_MOVABLE:
        raise _refused(f"{movable} movable joints, more than the {MAX_MOVABLE} accepted", oversized=True)
    depth = _depth(parent_of)
    if depth > MAX_DEPTH:
        raise _refused(f"a kinematic chain of {depth} joints, more than the {MAX_DEPTH} accepted", oversized=True)
    return Scan(links, joints, movable, depth, tuple(mimic))

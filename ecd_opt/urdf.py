"""Planar serial chains read from a URDF file (optional: ``pip install "ecd-opt[urdf]"``).

Notation
--------
The named joints ``j_1 .. j_n`` (revolute or continuous, in order from the base) move
links ``1 .. n``: link ``i`` is the child link of ``j_i``, and ``j_{i+1}``'s parent.
Everything is read in the frame of ``j_1``'s parent link (the *base* frame, fixed): the
chain moves in its xy plane and gravity acts along its ``-y`` (the package's convention;
ROS's ``-z`` gravity does not apply to a chain whose axes are parallel to z).

- ``l_i`` [m]: the distance from ``j_i`` to ``j_{i+1}`` (the translation of
  ``j_{i+1}``'s origin), for ``i = n`` to the origin of the ``tip`` link fixed to link
  ``n`` (or an explicit length along link ``n``'s x axis);
- the *link axis*: the line from ``j_i`` towards ``j_{i+1}`` (or the tip);
- ``lc_i`` [m]: the centre of mass (the ``<inertial>`` origin) along that axis; it must
  lie on it;
- ``I_i`` [kg m^2]: the inertia about the axis through the centre of mass parallel to z,
  ``(R I R^T)_zz`` with ``R`` the rotation of the ``<inertial>`` origin; ``m_i`` its mass.

The model's relative angle of joint ``i`` is ``q_i = s_i q_i^urdf + offset_i``: ``s_i =
+1`` for an axis along ``+z``, ``-1`` along ``-z`` (both accepted), and ``offset_i =
psi_i + alpha_i - alpha_{i-1}`` with ``psi_i`` the rotation about z of ``j_i``'s origin
and ``alpha_i`` the direction of link ``i``'s axis in its own frame. The parameters do not
depend on ``s_i`` and the offsets; they are logged when not trivial.

Refused, with an :class:`~ecd_opt.errors.InputError` naming the joint or link: a joint
that is not revolute or continuous, an axis not parallel to z, a joint origin off the xy
plane or rotated about another axis than z, joints that do not form a serial chain in the
order given, a base moved by a joint, a branch (a joint off a chain link other than the
next one, unless it carries only massless links through fixed joints), a missing
``<inertial>`` or inertia, and a centre of mass off the link axis.
"""

from __future__ import annotations

import difflib
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _validate as v
from .errors import InputError
from .params import LINK_RANGES, MAX_LINKS, MIN_LINKS, ChainParams, LinkParams

__all__ = ["GEOMETRY_TOL", "read_urdf"]

logger = logging.getLogger(__name__)

#: largest out-of-plane or off-axis offset [m] (and direction-cosine error) taken as zero
GEOMETRY_TOL = 1e-9
#: the joint types that move a link of the chain
_REVOLUTE = ("revolute", "continuous")


def _load(path: Path) -> Any:
    try:
        import yourdfpy
    except ImportError:
        raise InputError('reading a URDF file needs yourdfpy: pip install "ecd-opt[urdf]"'
                         ) from None
    if not path.is_file():
        raise InputError(f"arm.urdf: {str(path)!r} is not a file")
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False).robot
    except Exception as exc:  # the parser's own errors (XML, missing attributes) vary
        raise InputError(f"arm.urdf: {str(path)!r} is not a readable URDF file: "
                         f"{type(exc).__name__}: {exc}") from None


def _origin(joint: Any) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


class _Reader:
    """The robot's links and joints, with messages that name the file."""

    def __init__(self, robot: Any, path: Path) -> None:
        self.where = f"urdf {path.name!r}"
        self.joints = {j.name: j for j in robot.joints}
        self.links = {k.name: k for k in robot.links}
        self.children: dict[str, list[Any]] = {}
        self.parent_joint: dict[str, Any] = {}
        for j in robot.joints:
            self.children.setdefault(j.parent, []).append(j)
            self.parent_joint[j.child] = j

    def fail(self, what: str) -> InputError:
        return InputError(f"{self.where}: {what}")

    def joint(self, name: Any) -> Any:
        if not isinstance(name, str) or name not in self.joints:
            close = difflib.get_close_matches(str(name), list(self.joints), 1, 0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise self.fail(f"no joint {name!r}; joints: {', '.join(self.joints)}{hint}")
        return self.joints[name]

    def in_plane(self, joint: Any) -> tuple[np.ndarray, float]:
        """The xy translation of ``joint``'s origin and its rotation about z [rad]."""
        T = _origin(joint)
        R, t = T[:3, :3], T[:3, 3]
        if abs(t[2]) > GEOMETRY_TOL:
            raise self.fail(f"joint {joint.name!r}: its origin is off the xy plane "
                            f"(z = {t[2]:g} m); a planar chain has every joint in the plane")
        if max(abs(R[0, 2]), abs(R[1, 2]), abs(R[2, 0]), abs(R[2, 1]),
               abs(R[2, 2] - 1.0)) > GEOMETRY_TOL:
            raise self.fail(f"joint {joint.name!r}: its origin rotates about an axis other "
                            "than z (rpy must be (0, 0, yaw)); the chain would leave the plane")
        return t[:2].copy(), math.atan2(R[1, 0], R[0, 0])

    def axis_sign(self, joint: Any) -> int:
        if joint.type not in _REVOLUTE:
            raise self.fail(f"joint {joint.name!r} is {joint.type}; a chain joint must be "
                            f"revolute or continuous")
        a = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        norm = float(np.linalg.norm(a))
        if norm == 0.0 or max(abs(a[0]), abs(a[1])) > GEOMETRY_TOL * norm:
            raise self.fail(f"joint {joint.name!r}: its axis {tuple(float(x) for x in a)} is "
                            "not parallel to z (+z or -z); the chain must be planar")
        return 1 if a[2] > 0 else -1

    def massless(self, link: str) -> bool:
        """True if ``link`` and everything fixed below it carry no mass and no joint moves."""
        inertial = self.links[link].inertial
        if inertial is not None and inertial.mass:
            return False
        return all(j.type == "fixed" and self.massless(j.child)
                   for j in self.children.get(link, []))

    def check_fixed_base(self, first: Any) -> None:
        link = first.parent
        while link in self.parent_joint:
            j = self.parent_joint[link]
            if j.type != "fixed":
                raise self.fail(f"joint {j.name!r} ({j.type}) moves the base link {link!r} of "
                                f"the chain; the base must be fixed (only fixed joints between "
                                f"the root and joint {first.name!r})")
            link = j.parent

    def check_branches(self, link: str, keep: Sequence[Any], owner: Any) -> None:
        for j in self.children.get(link, []):
            if any(j is k for k in keep):
                continue
            if j.type == "fixed" and self.massless(j.child):
                continue  # a frame (sensor, tool marker): no mass, no motion
            raise self.fail(f"joint {j.name!r} branches off link {link!r} (moved by joint "
                            f"{owner.name!r}); a serial chain carries only the next joint on "
                            "each link")

    def inertia(self, link: str, joint: Any) -> tuple[float, np.ndarray, float]:
        """Mass, centre of mass (x, y, z) in the link frame and I_zz about it."""
        inertial = self.links[link].inertial
        if inertial is None or inertial.mass is None:
            raise self.fail(f"link {link!r} (moved by joint {joint.name!r}) has no "
                            "<inertial> with a <mass>")
        if inertial.inertia is None:
            raise self.fail(f"link {link!r} (moved by joint {joint.name!r}) has no <inertia>")
        T = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
        R = T[:3, :3]
        izz = float((R @ np.asarray(inertial.inertia, dtype=float) @ R.T)[2, 2])
        return float(inertial.mass), T[:3, 3].copy(), izz


def read_urdf(path: str | os.PathLike[str], joints: Sequence[str],
              tip: str | float | None = None, *, H: float | None = None,
              g: float = 9.81) -> ChainParams:
    """The planar chain moved by the named joints of a URDF file.

    Parameters
    ----------
    path : path-like
        The URDF file.
    joints : sequence of str
        The names of the chain's 2 to 6 revolute (or continuous) joints, from the base.
    tip : str, float or None
        Where the last link ends: the name of a link fixed to it (through a fixed
        joint), or its length [m] along its x axis. ``None``: the one link fixed to the
        last link (an error if there is none or more than one).
    H : float or None
        Potential-energy reference level [m] (default: the sum of the lengths); see
        :class:`~ecd_opt.params.ChainParams`.
    g : float
        Gravitational acceleration [m/s^2] (along ``-y`` of the base frame).

    Returns
    -------
    ChainParams
        Masses, inertias about z, lengths and centres of mass of the links.

    Raises
    ------
    InputError
        Without yourdfpy; for a missing or unreadable file; and for every case the module
        docstring lists, naming the joint or link.
    """
    path = Path(path)
    if isinstance(joints, (str, bytes)) or not isinstance(joints, Sequence):
        raise InputError(f"arm.joints must be a list of {MIN_LINKS} to {MAX_LINKS} joint "
                         f"names, got {v.show(joints)}")
    if not MIN_LINKS <= len(joints) <= MAX_LINKS:
        raise InputError(f"arm.joints must name {MIN_LINKS} to {MAX_LINKS} joints, got "
                         f"{len(joints)}")
    if tip is not None and not isinstance(tip, str):
        tip = v.number("arm.tip", tip, *LINK_RANGES["l"])
    rd = _Reader(_load(path), path)
    chain = [rd.joint(name) for name in joints]
    if len({j.name for j in chain}) < len(chain):
        raise rd.fail(f"arm.joints names a joint twice: {list(joints)}")
    signs = [rd.axis_sign(j) for j in chain]
    rd.check_fixed_base(chain[0])
    frames = [rd.in_plane(j) for j in chain]
    for prev, j in zip(chain, chain[1:]):
        if j.parent != prev.child:
            raise rd.fail(f"joint {j.name!r} is not attached to link {prev.child!r} (the child "
                          f"of joint {prev.name!r}) but to {j.parent!r}: the joints must form "
                          "a serial chain in the order given")
    tip_joint, tip_end = _tip(rd, chain[-1], tip)
    ends = [t for t, _ in frames[1:]] + [tip_end]
    for i, j in enumerate(chain):
        carried = chain[i + 1:i + 2] or ([] if tip_joint is None else [tip_joint])
        rd.check_branches(j.child, carried, j)
    links, alphas = [], [0.0]
    for i, (j, end) in enumerate(zip(chain, ends)):
        links.append(_link(rd, j, end, i))
        alphas.append(math.atan2(end[1], end[0]))
    for i, j in enumerate(chain):
        offset = frames[i][1] + alphas[i + 1] - alphas[i]
        if signs[i] < 0 or abs(offset) > GEOMETRY_TOL:
            logger.info("%s: joint %r: model angle q_%d = %s(URDF angle) %+.12g rad", rd.where,
                        j.name, i + 1, "-" if signs[i] < 0 else "", offset)
    try:
        return ChainParams(links=tuple(links), H=H, g=g)
    except InputError as exc:
        raise rd.fail(str(exc)) from None


def _tip(rd: _Reader, last: Any, tip: str | float | None) -> tuple[Any, np.ndarray]:
    """The fixed joint that carries the tip link (``None`` for an explicit length) and the
    tip's position (xy) in the last link's frame."""
    if tip is not None and not isinstance(tip, str):
        return None, np.array([float(tip), 0.0])
    j = _tip_joint(rd, last, tip)
    return j, rd.in_plane(j)[0]


def _tip_joint(rd: _Reader, last: Any, tip: str | None) -> Any:
    """The fixed joint that carries the tip link."""
    fixed = [j for j in rd.children.get(last.child, []) if j.type == "fixed"]
    if tip is None:
        if len(fixed) != 1:
            what = "no" if not fixed else f"{len(fixed)} ({', '.join(j.child for j in fixed)})"
            raise rd.fail(f"link {last.child!r} (moved by joint {last.name!r}, the last) has "
                          f"{what} links fixed to it; give arm.tip: the link that ends the "
                          "chain, or the last link's length in metres")
        return fixed[0]
    if tip not in rd.links:
        raise rd.fail(f"arm.tip: no link {tip!r}")
    j = rd.parent_joint.get(tip)
    if j is None or j.type != "fixed" or j.parent != last.child:
        raise rd.fail(f"arm.tip: link {tip!r} is not fixed to link {last.child!r} (moved by "
                      f"joint {last.name!r}, the last) through a fixed joint")
    if not rd.massless(tip):
        raise rd.fail(f"arm.tip: link {tip!r} carries a mass or a moving joint; the chain's "
                      "mass is in its links (put a payload into the last link's inertial)")
    return j


def _link(rd: _Reader, joint: Any, end: np.ndarray, i: int) -> LinkParams:
    """Link ``i`` (0-based) moved by ``joint``, ending at ``end`` (xy in its frame)."""
    name = joint.child
    length = float(np.hypot(end[0], end[1]))
    if length == 0.0:
        raise rd.fail(f"link {name!r} (moved by joint {joint.name!r}) has length 0: the next "
                      "joint (or the tip) sits on its joint")
    mass, com, izz = rd.inertia(name, joint)
    u = end / length
    lc = float(com[0] * u[0] + com[1] * u[1])
    off = max(abs(float(com[2])), abs(float(com[1] * u[0] - com[0] * u[1])))
    if off > GEOMETRY_TOL:
        raise rd.fail(f"link {name!r} (moved by joint {joint.name!r}): its centre of mass "
                      f"{tuple(round(float(x), 12) for x in com)} is off the link axis (from "
                      f"the joint towards {tuple(float(x) for x in end)}) by {off:g} m")
    try:
        return LinkParams.from_mapping({"m": mass, "I": izz, "l": length, "lc": lc},
                                       f"arm.links[{i}]")
    except InputError as exc:
        raise rd.fail(f"link {name!r} (moved by joint {joint.name!r}): {exc}") from None

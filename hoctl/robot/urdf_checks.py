"""What a URDF may contain, checked on the parsed tree before anything else reads it: the caps
(joint counts, nesting, magnitudes), the number grammar Pinocchio's reader follows, and the
elements an ``<inertial>`` needs."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np

from hoctl.errors import HoctlWarning, URDFError

__all__ = [
    "MAX_ARMATURE",
    "MAX_DEPTH",
    "MAX_INERTIA",
    "MAX_JOINTS",
    "MAX_LENGTH",
    "MAX_MASS",
    "MAX_MOVABLE_JOINTS",
    "check_inertial",
    "check_inertial_elements",
    "check_numbers",
    "check_size",
    "floats",
    "mib",
]

#: Most joints (of any type, fixed included) a URDF may declare; links: one more.
MAX_JOINTS = 256
#: Most movable (non-fixed) joints: Pinocchio's workspace grows as the cube of the joint count
#: (128 joints: 0.14 GB per copy; 256: 1.1 GB).
MAX_MOVABLE_JOINTS = 128
#: Deepest element nesting accepted (URDF needs 5 levels: robot/link/visual/geometry/mesh).
MAX_DEPTH = 32
#: Largest link mass [kg], principal inertia [kg·m²] and rotor inertia (armature) [kg·m²]
#: accepted: beyond these, the dynamics overflow long before any arm is described.
MAX_MASS = 1.0e6
MAX_INERTIA = 1.0e6
MAX_ARMATURE = 1.0e6
#: Relative tolerance of the physical-inertia checks.
_INERTIA_TOL = 1e-9
#: Negative inertia eigenvalues smaller than this [kg·m²] are warned about, not refused
#: (rounding in published URDFs); anything more negative is a non-physical inertia.
_NEGLIGIBLE_INERTIA = 1e-6
#: Largest offset of an ``<origin xyz>`` [m].
MAX_LENGTH = 1.0e4


def mib(size: int) -> str:
    return f"{size / 2**20:.{0 if size % 2**20 == 0 else 2}f} MiB"


_INERTIA_ATTRS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_inertial_elements(root, where: str) -> None:
    """An ``<inertial>`` needs a ``<mass value>`` and an ``<inertia>`` with its six entries:
    Pinocchio's URDF reader drops an ``<inertial>`` without them (the link then has no mass),
    while a lenient reader would keep them."""
    for link in root.findall("link"):
        for inertial in link.findall("inertial"):
            name = link.get("name")
            mass = inertial.find("mass")
            if mass is None or mass.get("value") is None:
                raise URDFError(
                    f"{where}: the <inertial> of link '{name}' has no <mass value=...>; "
                    "Pinocchio would drop the whole <inertial>. Give its mass [kg]."
                )
            inertia = inertial.find("inertia")
            missing = [a for a in _INERTIA_ATTRS if inertia is None or inertia.get(a) is None]
            if missing:
                raise URDFError(
                    f"{where}: the <inertial> of link '{name}' lacks <inertia> entries "
                    f"{missing}; Pinocchio would drop the whole <inertial>. Give all six [kg·m²]."
                )


def check_size(root, where: str) -> None:
    """Caps on what a URDF may declare, checked before anything walks the tree."""
    joints, links = len(root.findall("joint")), len(root.findall("link"))
    if joints > MAX_JOINTS or links > MAX_JOINTS + 1:
        raise URDFError(
            f"{where} declares {joints} joints and {links} links; hoctl accepts at most "
            f"{MAX_JOINTS} joints (fixed ones included) and {MAX_JOINTS + 1} links."
        )
    movable = sum(el.get("type") != "fixed" for el in root.findall("joint"))
    if movable > MAX_MOVABLE_JOINTS:
        raise URDFError(
            f"{where} declares {movable} movable joints; hoctl accepts at most "
            f"{MAX_MOVABLE_JOINTS} (the dynamics workspace grows as the cube of that number)."
        )
    stack = [(root, 1)]
    while stack:
        el, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise URDFError(
                f"{where} nests elements {depth} levels deep (at <{el.tag}>); hoctl accepts "
                f"{MAX_DEPTH} (a URDF needs 5). Is this really a URDF?"
            )
        stack.extend((child, depth + 1) for child in el if isinstance(child.tag, str))


#: A number as URDF readers parse it (ASCII digits, an optional sign, point and exponent): what
#: Python's float() accepts beyond this (surrounding blanks, "1_000", "inf", full-width or other
#: Unicode digits) Pinocchio's URDF parser refuses, and it then drops the element silently.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
#: Separators of the numbers of a vector attribute (``xyz="0 0 1"``): ASCII blanks only.
_BLANKS = re.compile(r"[ \t\r\n]+")


def floats(text: str | None, n: int, what: str, where: str) -> list[float] | None:
    if text is None:
        return None
    if n == 1:
        parts = [text]  # a single number: nothing around it
    else:
        stripped = text.strip(" \t\r\n")
        parts = _BLANKS.split(stripped) if stripped else []
    if any(_NONFINITE.fullmatch(p) for p in parts):
        raise URDFError(f"{where}: {what} = '{text}' contains a non-finite number.")
    if not all(_NUMBER.fullmatch(p) for p in parts):
        raise URDFError(
            f"{where}: {what} = {text!r} is not a list of numbers as URDF writes them (ASCII "
            "digits, optional sign, point and exponent, no blanks around a single number); "
            "Pinocchio would not read it. Write it plainly."
        )
    values = [float(p) for p in parts]
    if len(values) != n:
        raise URDFError(f"{where}: {what} = '{text}' must have {n} numbers, has {len(values)}.")
    if not all(math.isfinite(v) for v in values):
        raise URDFError(f"{where}: {what} = '{text}' contains a non-finite number.")
    return values


def check_numbers(root, where: str) -> None:
    """Every numeric attribute the dynamics use must parse and be finite."""
    for el in root.iter("origin"):
        xyz = floats(el.get("xyz"), 3, "<origin xyz>", where)
        if xyz is not None and max(abs(v) for v in xyz) > MAX_LENGTH:
            raise URDFError(
                f'{where}: <origin xyz="{el.get("xyz")}"> is more than {MAX_LENGTH:g} m from '
                "its frame; hoctl accepts offsets up to that (an arm is a few metres)."
            )
        floats(el.get("rpy"), 3, "<origin rpy>", where)
    for joint in root.findall("joint"):
        el = joint.find("axis")
        if el is None:
            continue
        axis = floats(el.get("xyz"), 3, "<axis xyz>", where)
        moving = joint.get("type") in ("revolute", "continuous", "prismatic", "planar")
        if moving and axis is not None and math.hypot(*axis) < 1e-12:
            raise URDFError(
                f"{where}: joint '{joint.get('name')}' has the zero vector as <axis xyz>; "
                "give a unit direction."
            )
    for tag, attrs in (
        ("mass", ("value",)),
        ("inertia", ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
        ("limit", ("lower", "upper", "effort", "velocity")),
    ):
        for el in root.iter(tag):
            for a in attrs:
                text = el.get(a)
                if text is not None:
                    floats(text, 1, f"<{tag} {a}>", where)
    for el in root.iter("mimic"):  # urdfdom's own parse error is C++ lines, not one of ours
        for a in ("multiplier", "offset"):
            if el.get(a) is not None:
                floats(el.get(a), 1, f"<mimic {a}>", where)
    for joint in root.findall("joint"):
        for el in joint.findall("dynamics"):
            for a in ("damping", "friction"):
                text = el.get(a)
                if text is None:
                    continue
                (value,) = floats(text, 1, f"<dynamics {a}>", where)
                if value < 0:
                    raise URDFError(
                        f"{where}: joint '{joint.get('name')}' has <dynamics {a}=\"{text}\">; "
                        f"a joint's {a} is >= 0 (a negative one feeds energy into the arm)."
                    )


def _suspicious(message: str, strict: bool) -> None:
    if strict:
        raise URDFError(message + " (strict_inertia=True refuses it)")
    warnings.warn(message + " hoctl accepts it as Pinocchio does.", HoctlWarning, stacklevel=4)


def check_inertial(link, where: str, strict: bool) -> float:
    """The mass [kg] of a yourdfpy ``link`` (0 without an ``<inertial>``), its inertial checked:
    finite, within the caps, and physical (positive semi-definite, the triangle inequality) —
    a non-physical one is warned about (refused with ``strict``)."""
    inertial = link.inertial
    if inertial is None:
        return 0.0
    mass = float(inertial.mass or 0.0)
    if not math.isfinite(mass) or not 0.0 <= mass <= MAX_MASS:
        raise URDFError(
            f"{where}: link '{link.name}' has mass {mass:g} [kg]; masses must be between 0 and "
            f"{MAX_MASS:g} kg."
        )
    inertia = inertial.inertia
    if inertia is None:
        return mass
    inertia = np.asarray(inertia, dtype=float)
    if not np.all(np.isfinite(inertia)):
        raise URDFError(f"{where}: link '{link.name}' has a non-finite inertia tensor.")
    if np.max(np.abs(inertia)) > MAX_INERTIA:
        raise URDFError(
            f"{where}: link '{link.name}' has an inertia of {np.max(np.abs(inertia)):g} [kg·m²]; "
            f"hoctl accepts at most {MAX_INERTIA:g} kg·m² per entry."
        )
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    scale = max(1.0, float(np.max(np.abs(eig))))
    tol = _INERTIA_TOL * scale
    if -_NEGLIGIBLE_INERTIA <= eig[0] < -tol:
        _suspicious(
            f"{where}: link '{link.name}' has an inertia tensor with a slightly negative "
            f"eigenvalue {eig[0]:.3g} [kg·m²] (above -{_NEGLIGIBLE_INERTIA:g}).",
            strict,
        )
    elif eig[0] < -tol:
        raise URDFError(
            f"{where}: link '{link.name}' has a non-physical inertia tensor (eigenvalues "
            f"{np.round(eig, 9).tolist()} [kg·m²]; one is negative). Fix <inertia>."
        )
    a, b, c = eig
    if a + b < c - tol:
        _suspicious(
            f"{where}: link '{link.name}' has a non-physical inertia tensor: principal moments "
            f"{np.round(eig, 9).tolist()} [kg·m²] violate the triangle inequality I1 + I2 >= I3.",
            strict,
        )
    if mass == 0.0 and eig[-1] > tol:
        _suspicious(
            f"{where}: link '{link.name}' has zero mass but a non-zero inertia tensor.", strict
        )
    return mass

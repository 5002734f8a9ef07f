"""The paper's 3-joint arm in closed form (§2, typos fixed; docs/paper-mapping.md §2).

The model is written out by hand, independently of Pinocchio, so that hoctl's URDF of the arm
(``urdf/three_joint_arm.urdf``) and its Pinocchio dynamics can be checked against it: the
reproduction report and the test suite both use it.

Joint 1 turns about the vertical, joints 2 and 3 pitch; with ``c2 = cos q2``, ``c23 = cos(q2+q3)``,
``c3 = cos q3``::

    M = [[I1 + A1 c2² + A2 c23² + 2 A3 c2 c23, 0, 0],
         [0, I2 + A1 + A2 + 2 A3 c3, A2 + A3 c3],
         [0, A2 + A3 c3, I3 + A2]]
    G = [0, B1 c2 + B2 c23, B2 c23]
    (C q̇)_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k

with ``A1 = m2 r2² + m3 l2²``, ``A2 = m3 r3²``, ``A3 = m3 r3 l2``, ``B1 = (m2 r2 + m3 l2) g``,
``B2 = m3 r3 g``; I1..I3 are the rotor inertias (the URDF's armature).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "A1",
    "A2",
    "A3",
    "B1",
    "B2",
    "G0",
    "I1",
    "I2",
    "I3",
    "L2",
    "M1",
    "M2",
    "M3",
    "R2",
    "R3",
    "closed_form",
    "coriolis_times_velocity",
    "gravity",
    "mass_matrix",
    "mass_matrix_derivative",
]

#: Link masses [kg].
M1, M2, M3 = 5.022, 10.764, 10.386
#: Length of link 2 and the centres of mass of links 2 and 3 [m].
L2, R2, R3 = 0.29, 0.145, 0.0605
#: Gravity [m/s²].
G0 = 9.8
#: Rotor inertias [kg·m²].
I1, I2, I3 = 5.04, 10.99, 10.54
#: Inertial constants [kg·m²].
A1, A2, A3 = M2 * R2**2 + M3 * L2**2, M3 * R3**2, M3 * R3 * L2
#: Gravity constants [N·m].
B1, B2 = (M2 * R2 + M3 * L2) * G0, M3 * R3 * G0


def mass_matrix(q: np.ndarray) -> np.ndarray:
    """``M(q)`` ``(3, 3)`` [kg·m²] for ``q`` ``(3,)`` [rad]."""
    _, q2, q3 = q
    c2, c23, c3 = np.cos(q2), np.cos(q2 + q3), np.cos(q3)
    m11 = I1 + A1 * c2**2 + A2 * c23**2 + 2 * A3 * c2 * c23
    m22 = I2 + A1 + A2 + 2 * A3 * c3
    m23 = A2 + A3 * c3
    m33 = I3 + A2
    return np.array([[m11, 0, 0], [0, m22, m23], [0, m23, m33]])


def mass_matrix_derivative(q: np.ndarray) -> np.ndarray:
    """``∂M/∂q_k`` as ``(3, 3, 3)``: ``d[k, i, j] = ∂M_ij/∂q_k``, derived by hand."""
    _, q2, q3 = q
    s2, c2 = np.sin(q2), np.cos(q2)
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    s3 = np.sin(q3)
    d = np.zeros((3, 3, 3))
    d[1, 0, 0] = -2 * A1 * c2 * s2 - 2 * A2 * c23 * s23 - 2 * A3 * (s2 * c23 + c2 * s23)
    d[2, 0, 0] = -2 * A2 * c23 * s23 - 2 * A3 * c2 * s23
    d[2, 1, 1] = -2 * A3 * s3
    d[2, 1, 2] = d[2, 2, 1] = -A3 * s3
    return d


def coriolis_times_velocity(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``C(q, q̇) q̇`` ``(3,)`` [N·m] from the Christoffel symbols of :func:`mass_matrix`."""
    dM = mass_matrix_derivative(q)
    return np.einsum("kij,j,k->i", dM, dq, dq) - 0.5 * np.einsum("ijk,j,k->i", dM, dq, dq)


def gravity(q: np.ndarray) -> np.ndarray:
    """``G(q)`` ``(3,)`` [N·m]."""
    _, q2, q3 = q
    return np.array([0.0, B1 * np.cos(q2) + B2 * np.cos(q2 + q3), B2 * np.cos(q2 + q3)])


def closed_form(q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M(q), C(q, q̇) q̇, G(q))`` of the paper's arm."""
    return mass_matrix(q), coriolis_times_velocity(q, dq), gravity(q)

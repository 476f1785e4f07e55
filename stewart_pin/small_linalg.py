"""The small linear algebra the compiled kernels share (numba): 3-vector cross products, 3x3 and
6x6 products and inverses, symmetrisation, rotation matrices to roll-pitch-yaw and quaternions.

On 3-vectors and 6x6 matrices NumPy's calls (and numba's ``@``, which calls BLAS) cost more
than the arithmetic; these plain loops cost a few nanoseconds once compiled. Every kernel of the
library takes these from here (one copy each); the tests compare them with NumPy and Pinocchio
through the kernels that use them (``tests/test_small_linalg.py`` directly).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "cross",
    "inv3",
    "inv6",
    "matmul",
    "matmul_into",
    "quaternion_xyzw",
    "quaternions_xyzw",
    "rpy_into",
    "symmetrise",
    "transpose_times",
]


@njit(cache=True)
def cross(a0, a1, a2, b0, b1, b2):
    """``a x b`` of 3-vectors given as scalars."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def transpose_times(r, x0, x1, x2):
    """``R^T x`` of a 3-vector given as scalars."""
    return (
        r[0, 0] * x0 + r[1, 0] * x1 + r[2, 0] * x2,
        r[0, 1] * x0 + r[1, 1] * x1 + r[2, 1] * x2,
        r[0, 2] * x0 + r[1, 2] * x1 + r[2, 2] * x2,
    )


@njit(cache=True)
def matmul_into(a, b, out):
    """out = a @ b with explicit loops (BLAS calls cost more than the work on 3x6 blocks)."""
    n, m = a.shape
    p = b.shape[1]
    for i in range(n):
        for j in range(p):
            acc = 0.0
            for k in range(m):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc


@njit(cache=True)
def matmul(a, b):
    """``a @ b`` (a matrix times a matrix or a vector) into a new array, with plain loops
    (BLAS calls cost more than the work at these sizes)."""
    if b.ndim == 1:
        out = np.zeros(a.shape[0])
        for i in range(a.shape[0]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] * b[k]
            out[i] = acc
        return out
    product = np.zeros((a.shape[0], b.shape[1]))
    matmul_into(a, b, product)
    return product


@njit(cache=True)
def inv3(m):
    """``(m^-1, det m)`` of a 3x3 matrix by its cofactors (no check: test ``det``)."""
    a, b, c = m[0, 0], m[0, 1], m[0, 2]
    d, e, f = m[1, 0], m[1, 1], m[1, 2]
    g, h, i = m[2, 0], m[2, 1], m[2, 2]
    co00 = e * i - f * h
    co01 = f * g - d * i
    co02 = d * h - e * g
    det = a * co00 + b * co01 + c * co02
    out = np.empty((3, 3))
    out[0, 0] = co00 / det
    out[1, 0] = co01 / det
    out[2, 0] = co02 / det
    out[0, 1] = (c * h - b * i) / det
    out[1, 1] = (a * i - c * g) / det
    out[2, 1] = (b * g - a * h) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 2] = (c * d - a * f) / det
    out[2, 2] = (a * e - b * d) / det
    return out, det


@njit(cache=True)
def inv6(a):
    """``(a^-1, ok)`` of a 6x6 matrix by Gauss-Jordan elimination with partial pivoting
    (``ok`` False for an exactly singular pivot column)."""
    n = 6
    m = a.copy()
    inv = np.eye(n)
    for col in range(n):
        pivot = col
        best = abs(m[col, col])
        for row in range(col + 1, n):
            if abs(m[row, col]) > best:
                best = abs(m[row, col])
                pivot = row
        if best == 0.0:
            return inv, False
        if pivot != col:
            for j in range(n):
                m[col, j], m[pivot, j] = m[pivot, j], m[col, j]
                inv[col, j], inv[pivot, j] = inv[pivot, j], inv[col, j]
        d = 1.0 / m[col, col]
        for j in range(n):
            m[col, j] *= d
            inv[col, j] *= d
        for row in range(n):
            if row != col:
                f = m[row, col]
                if f != 0.0:
                    for j in range(n):
                        m[row, j] -= f * m[col, j]
                        inv[row, j] -= f * inv[col, j]
    return inv, True


@njit(cache=True)
def symmetrise(matrix):
    """In place: ``(A + A^T) / 2`` (removes the rounding asymmetry of ``G^T M G``)."""
    n = matrix.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            value = 0.5 * (matrix[i, j] + matrix[j, i])
            matrix[i, j] = value
            matrix[j, i] = value


@njit(cache=True)
def rpy_into(r, out, offset):
    """``out[offset:offset + 3] = (roll, pitch, yaw)`` of ``r = Rz(yaw) Ry(pitch) Rx(roll)``,
    pitch in [-pi/2, pi/2] (what ``pin.rpy.matrixToRpy`` returns away from pitch = +-pi/2)."""
    out[offset] = math.atan2(r[2, 1], r[2, 2])
    out[offset + 1] = math.atan2(-r[2, 0], math.sqrt(r[0, 0] * r[0, 0] + r[1, 0] * r[1, 0]))
    out[offset + 2] = math.atan2(r[1, 0], r[0, 0])


@njit(cache=True)
def quaternion_xyzw(r, out, offset):
    """``out[offset:offset + 4]``: the unit quaternion (x, y, z, w), w >= 0, of a rotation
    matrix (Shepperd's method)."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x, y, z = (
            0.25 * s,
            (r[2, 1] - r[1, 2]) / s,
            (r[0, 2] - r[2, 0]) / s,
            (r[1, 0] - r[0, 1]) / s,
        )
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        w, x, y, z = (
            (r[2, 1] - r[1, 2]) / s,
            0.25 * s,
            (r[0, 1] + r[1, 0]) / s,
            (r[0, 2] + r[2, 0]) / s,
        )
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        w, x, y, z = (
            (r[0, 2] - r[2, 0]) / s,
            (r[0, 1] + r[1, 0]) / s,
            0.25 * s,
            (r[1, 2] + r[2, 1]) / s,
        )
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        w, x, y, z = (
            (r[1, 0] - r[0, 1]) / s,
            (r[0, 2] + r[2, 0]) / s,
            (r[1, 2] + r[2, 1]) / s,
            0.25 * s,
        )
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    out[offset] = x / norm
    out[offset + 1] = y / norm
    out[offset + 2] = z / norm
    out[offset + 3] = w / norm


@njit(cache=True)
def quaternions_xyzw(rotations):
    """(n, 4) unit quaternions (x, y, z, w), w >= 0, of (n, 3, 3) rotation matrices.

    (``pin.Quaternion(matrix)`` leaks about 75 bytes a call through its Python binding in
    pin 4.1.0, which a long run notices.)
    """
    n = rotations.shape[0]
    out = np.empty(n * 4)
    for i in range(n):
        quaternion_xyzw(rotations[i], out, 4 * i)
    return out.reshape(n, 4)

r"""Structured symbolic solution of the constrained equations of motion (SX, no linear solver).

For ``M a = r_f + J^T lambda`` and ``J a = r_c`` with ``M = L L^T`` symmetric
positive definite, the Schur complement with ``W = L^-1 J^T`` and ``y = L^-1 r_f`` gives

    (W^T W) lambda = r_c - W^T y,   a = L^-T (y + W lambda),

(``W^T W = J M^-1 J^T`` and ``W^T y = J M^-1 r_f``): one forward substitution with
the closures' columns, one back substitution with a single column.

The mass matrix of a kinematic tree is block diagonal by subtrees (here: the
platform and each chain); the blocks are found from the structural sparsity of
``M`` and each is factorised by a symbolic Cholesky decomposition, as is the
(small, dense) Schur complement ``W^T W``. The result is a plain SX
expression: it compiles to C with the rest of the equations and is
differentiated exactly by CasADi, at a few tens of thousands of operations for
the Delta (a dense LU of the 63 x 63 KKT matrix would need ~170 000).

The closures must be independent (``J`` of full row rank): redundant closures
make ``W^T W`` singular and the expression evaluates to NaN, which the
simulation detects.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse
import scipy.sparse.csgraph


def diagonal_blocks(pattern: ca.Sparsity) -> list[np.ndarray]:
    """Index sets of the diagonal blocks of a symmetric sparsity pattern (connected components)."""
    n = pattern.size1()
    rows, cols = pattern.get_triplet()
    graph = scipy.sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    count, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
    return [np.flatnonzero(labels == k) for k in range(count)]


def cholesky(a: ca.SX) -> ca.SX:
    """Lower-triangular L with ``L L^T = a`` for a symmetric positive definite SX matrix."""
    n = a.size1()
    low = ca.SX.zeros(n, n)
    for j in range(n):
        diag = a[j, j] - ca.sumsqr(low[j, :j]) if j else a[j, j]
        low[j, j] = ca.sqrt(diag)
        for i in range(j + 1, n):
            off = a[i, j] - ca.dot(low[i, :j], low[j, :j]) if j else a[i, j]
            low[i, j] = off / low[j, j]
    return low


def forward_substitution(low: ca.SX, b: ca.SX) -> ca.SX:
    """``L^-1 b`` for a lower-triangular L (b may have several columns)."""
    n = low.size1()
    y = ca.SX.zeros(n, b.size2())
    for i in range(n):
        acc = b[i, :] - (low[i, :i] @ y[:i, :] if i else 0.0)
        y[i, :] = acc / low[i, i]
    return y


def back_substitution(low: ca.SX, y: ca.SX) -> ca.SX:
    """``L^-T y`` for a lower-triangular L (y may have several columns)."""
    n = low.size1()
    x = ca.SX.zeros(n, y.size2())
    for i in reversed(range(n)):
        acc = y[i, :] - (low[i + 1:, i].T @ x[i + 1:, :] if i + 1 < n else 0.0)
        x[i, :] = acc / low[i, i]
    return x


def cholesky_solve(low: ca.SX, b: ca.SX) -> ca.SX:
    """``(L L^T)^-1 b`` by forward and back substitution (b may have several columns)."""
    return back_substitution(low, forward_substitution(low, b))


def solve_constrained(mass: ca.SX, jac: ca.SX, r_f: ca.SX, r_c: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Accelerations ``a`` and multipliers ``lambda`` of ``M a = r_f + J^T lambda``, ``J a = r_c``.

    Args:
        mass: M (n, n), symmetric positive definite, structurally block diagonal.
        jac: J (m, n) of full row rank.
        r_f: applied minus bias forces (n).
        r_c: constraint right-hand side (m).
    """
    mass, jac = ca.sparsify(mass), ca.sparsify(jac)  # constant zeros are not structural
    n, m = mass.size1(), jac.size1()
    jac_t = jac.T
    schur = ca.SX.zeros(m, m)
    rhs_c = ca.SX(r_c)
    blocks = []
    for block in diagonal_blocks(mass.sparsity()):
        idx = block.tolist()
        low = cholesky(mass[idx, idx])
        cols = sorted(set(jac[:, idx].sparsity().row()))
        rhs = ca.horzcat(r_f[idx], jac_t[idx, cols]) if cols else r_f[idx]
        sol = forward_substitution(low, rhs)  # [y, W] of this block
        y, w = sol[:, 0], sol[:, 1:]
        if cols:
            for a, i in enumerate(cols):  # the lower triangle: all the Cholesky reads
                for b, j in enumerate(cols[:a + 1]):
                    schur[i, j] += ca.dot(w[:, a], w[:, b])
            rhs_c[cols] = rhs_c[cols] - w.T @ y
        blocks.append((idx, low, y, w, cols))
    lam = cholesky_solve(cholesky(schur), rhs_c) if m else ca.SX(0, 1)
    acc = ca.SX.zeros(n)
    for idx, low, y, w, cols in blocks:
        acc[idx] = back_substitution(low, y + w @ lam[cols] if cols else y)
    return acc, lam


__all__ = ["back_substitution", "cholesky", "cholesky_solve", "diagonal_blocks",
           "forward_substitution", "solve_constrained"]

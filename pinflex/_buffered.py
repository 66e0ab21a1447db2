"""Numeric evaluation of CasADi Functions through one preallocated buffer (no DM allocation)."""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray


class BufferedFunction:
    """Numeric evaluation of a CasADi Function through one preallocated buffer.

    The inputs are concatenated into one vector and the (dense, column-major)
    outputs into another; calling costs a few microseconds plus the VM time.
    """

    def __init__(self, fun: ca.Function) -> None:
        sizes = [fun.size_in(i) for i in range(fun.n_in())]
        self._splits = np.cumsum([r * c for r, c in sizes])[:-1]
        x = ca.SX.sym("x", int(sum(r * c for r, c in sizes)))
        parts = ca.vertsplit(x, [0, *self._splits.tolist(), x.numel()])
        args = [ca.reshape(p, r, c) for p, (r, c) in zip(parts, sizes, strict=True)]
        outs = fun.call(args)
        flat = ca.Function(
            fun.name() + "_flat", [x], [ca.vertcat(*[ca.vec(ca.densify(o)) for o in outs])]
        )
        self._in = np.zeros(x.numel())
        self._out = np.zeros(flat.nnz_out(0))
        self._buf, self._eval = flat.buffer()
        self._buf.set_arg(0, self._in.data)
        self._buf.set_res(0, self._out.data)
        self._bounds = [0, *self._splits.tolist(), x.numel()]
        self._out_shapes = [fun.size_out(i) for i in range(fun.n_out())]

    def __call__(self, *args: ArrayLike) -> NDArray[np.float64]:
        """Evaluate; returns the internal output buffer (copy it to keep it)."""
        for a, lo, hi in zip(args, self._bounds[:-1], self._bounds[1:], strict=True):
            self._in[lo:hi] = np.asarray(a, dtype=float).ravel(order="F")
        self._eval()
        return self._out

    def outputs(self, *args: ArrayLike) -> list[NDArray[np.float64]]:
        """Evaluate; returns fresh arrays, one per output, in their (rows, cols) shapes."""
        flat = self(*args)
        parts, start = [], 0
        for rows, cols in self._out_shapes:
            parts.append(flat[start : start + rows * cols].reshape(cols, rows).T.copy())
            start += rows * cols
        return parts


class ColumnsFunction:
    """A Function of dense matrix inputs and outputs, called on numpy arrays of its columns.

    Each input and output (rows, cols) is held as a C-ordered numpy array (cols, rows)
    (row ``k`` = column ``k``, the memory layout of CasADi's column-major data), bound to
    the Function's evaluation buffer once: a call copies the arguments in and returns
    views of the preallocated outputs, with no DM conversion. Works for any Function,
    compiled (``external``) ones included.
    """

    def __init__(self, fun: ca.Function) -> None:
        for kind, count, sparsity in (("input", fun.n_in(), fun.sparsity_in),
                                      ("output", fun.n_out(), fun.sparsity_out)):
            for i in range(count):
                if not sparsity(i).is_dense():
                    raise ValueError(f"{fun.name()}: {kind} {i} is not dense")
        self._args = [np.zeros(fun.size_in(i)[::-1]) for i in range(fun.n_in())]
        self._results = [np.zeros(fun.size_out(i)[::-1]) for i in range(fun.n_out())]
        self._buf, self._eval = fun.buffer()
        for i, a in enumerate(self._args):
            self._buf.set_arg(i, a.data)
        for i, r in enumerate(self._results):
            self._buf.set_res(i, r.data)

    def __call__(self, *columns: ArrayLike) -> list[NDArray[np.float64]]:
        """Evaluate on the inputs' columns (each (cols, rows)); returns the outputs' columns.

        The returned arrays are the internal buffers: copy them to keep them.
        """
        for buffer, value in zip(self._args, columns, strict=True):
            buffer[...] = np.asarray(value, dtype=float).reshape(buffer.shape)
        self._eval()
        return self._results


__all__ = ["BufferedFunction", "ColumnsFunction"]

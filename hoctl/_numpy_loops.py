"""NumPy's own element loops (``exp``, ``power``, ...) called from inside a compiled kernel.

A kernel that must give a NumPy law's numbers to the last bit cannot use Numba's ``math.exp`` or
``**``: those are the C library's functions, and NumPy's SIMD ones (AVX-512 ``exp``, ``power``)
differ from them in the last bit for a few percent of the arguments — which sliding-mode
switching then amplifies. Calling the NumPy ufunc from Python between two kernels is exact but
costs ≈ 1 µs per call. This module takes the very machine code NumPy runs for a float64 ufunc —
the inner loop ``loop(char **args, npy_intp *dimensions, npy_intp *steps, void *data)`` that
NumPy selected for this CPU when it was imported — and calls it from a kernel, with the strides
NumPy itself passes for the same arrays. The values are therefore NumPy's, bit for bit, on every
CPU.

The loop is read from the ufunc's C structure (``PyUFuncObject``, NumPy's public C API). Nothing
is trusted blindly: the structure's fields must match what the ufunc says of itself from Python
(its name, numbers of arguments and loops, the loops' type codes), and the loop must reproduce
the ufunc bit for bit on a set of test arguments (special values included). When either check
fails — another NumPy, another layout — :func:`plan` returns ``None`` and the caller keeps
calling the ufunc from Python (exact, slower).

Importing this module imports Numba.
"""

from __future__ import annotations

import ctypes
from functools import cache

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from hoctl._jit import njit

__all__ = ["FN", "NIN", "WIDTH", "float64_loop", "plan", "run_loops"]

#: Columns of one planned call in :func:`plan`'s ``(calls, WIDTH)`` int64 array: the loop's
#: address and its ``data``, the number of inputs, the operands' addresses (inputs, then the
#: output), the element count and the operands' strides [bytes] of one loop call, the number of
#: loop calls and the operands' address increments between calls [bytes].
FN, DATA, NIN, A0, COUNT, S0, REPS, O0 = 0, 1, 2, 3, 6, 7, 10, 11
WIDTH = 14
_MAX_OPERANDS = 3  # at most two inputs and one output


class _UFuncHead(ctypes.Structure):
    """The leading fields of NumPy's ``PyUFuncObject`` (numpy/ufuncobject.h)."""

    _fields_ = (
        ("ob_refcnt", ctypes.c_ssize_t),
        ("ob_type", ctypes.c_void_p),
        ("nin", ctypes.c_int),
        ("nout", ctypes.c_int),
        ("nargs", ctypes.c_int),
        ("identity", ctypes.c_int),
        ("functions", ctypes.POINTER(ctypes.c_void_p)),
        ("data", ctypes.POINTER(ctypes.c_void_p)),
        ("ntypes", ctypes.c_int),
        ("reserved1", ctypes.c_int),
        ("name", ctypes.c_char_p),
        ("types", ctypes.POINTER(ctypes.c_char)),
    )


@intrinsic
def _call_loop(typingctx, fn, args, dimensions, steps, data):
    """Call the ufunc loop at address ``fn`` with the addresses of its four arguments."""
    signature = types.void(fn, args, dimensions, steps, data)

    def codegen(context, builder, sig, llargs):
        ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr, ptr, ptr])
        target = builder.inttoptr(llargs[0], fnty.as_pointer())
        builder.call(target, [builder.inttoptr(a, ptr) for a in llargs[1:]])
        return context.get_dummy_value()

    return signature, codegen


@njit
def run_loops(F, X):
    """Make the planned loop calls ``F`` (:func:`plan`), in order; ``X``: an int64 scratch
    array of at least 7 entries (the loop's argument, dimension and stride arrays)."""
    base = X.ctypes.data
    for c in range(F.shape[0]):
        nargs = F[c, NIN] + 1
        X[3] = F[c, COUNT]
        for a in range(nargs):
            X[4 + a] = F[c, S0 + a]
        for r in range(F[c, REPS]):
            for a in range(nargs):
                X[a] = F[c, A0 + a] + r * F[c, O0 + a]
            _call_loop(F[c, FN], base, base + 24, base + 32, F[c, DATA])


@cache
def float64_loop(ufunc: np.ufunc) -> tuple[int, int] | None:
    """The address and ``data`` of the inner loop NumPy runs for ``ufunc`` on float64 operands
    (the first loop of that signature, the one NumPy's type resolution picks), or ``None`` if
    the ufunc's C structure does not read as expected or the loop does not reproduce the ufunc
    bit for bit on test arguments."""
    if not isinstance(ufunc, np.ufunc) or ufunc.nout != 1 or ufunc.nin > _MAX_OPERANDS - 1:
        return None
    signature = "d" * ufunc.nin + "->d"
    if signature not in ufunc.types:
        return None
    head = _UFuncHead.from_address(id(ufunc))
    nargs = ufunc.nin + ufunc.nout
    if (head.nin, head.nout, head.nargs, head.ntypes) != (ufunc.nin, ufunc.nout, nargs,
                                                         ufunc.ntypes):  # fmt: skip
        return None
    if head.name is None or head.name.decode() != ufunc.__name__:
        return None
    for k, text in enumerate(ufunc.types):  # the C type numbers agree with the type codes
        chars = text.replace("->", "")
        stored = [ord(head.types[k * nargs + j]) for j in range(nargs)]
        if len(chars) != nargs or any(
            stored[j] != np.dtype(chars[j]).num for j in range(nargs) if chars[j] != "O"
        ):
            return None
    k = ufunc.types.index(signature)
    fn, data = head.functions[k], head.data[k]
    if not fn:
        return None
    loop = (int(fn), int(data or 0))
    return loop if _reproduces(ufunc, loop) else None


def plan(calls) -> tuple[np.ndarray, np.ndarray] | None:
    """Plan ufunc calls for :func:`run_loops`: ``calls`` holds ``(ufunc, (*inputs, out))``
    pairs (float64 arrays: ``out`` C-contiguous, each input of ``out``'s shape and
    C-contiguous, a single value, or a C-contiguous row broadcast along ``out``'s first axis).

    Returns:
        ``(F, X)``: the ``(len(calls), WIDTH)`` plan and its scratch array — or ``None`` when a
        call cannot be planned (then call the ufuncs themselves). The plan holds the arrays'
        addresses: keep them alive, and in place, while it is used.
    """
    F = np.zeros((len(calls), WIDTH), dtype=np.int64)
    for c, (ufunc, operands) in enumerate(calls):
        loop = float64_loop(ufunc)
        *inputs, out = operands
        if loop is None or len(inputs) != ufunc.nin:
            return None
        layout = _layout(inputs, out)
        if layout is None:
            return None
        _fill(F[c], loop, len(inputs), layout)
    return F, np.zeros(8, dtype=np.int64)


def _fill(row, loop, nin, layout) -> None:
    """Write one planned call into ``row`` (a row of the plan)."""
    addresses, count, steps, reps, jumps = layout
    row[FN], row[DATA], row[NIN] = loop[0], loop[1], nin
    row[A0 : A0 + len(addresses)] = addresses
    row[COUNT], row[REPS] = count, reps
    row[S0 : S0 + len(steps)] = steps
    row[O0 : O0 + len(jumps)] = jumps


def _layout(inputs, out):
    """Addresses, count, strides, number of calls and address increments of one ufunc call
    with NumPy's own strides (``None``: a layout this module does not plan)."""
    arrays = [*inputs, out]
    if not all(isinstance(a, np.ndarray) and a.dtype == np.float64 for a in arrays):
        return None
    if not out.flags.c_contiguous or not out.flags.writeable or out.size == 0:
        return None
    item = out.itemsize
    whole = [a.flags.c_contiguous and a.shape == out.shape for a in inputs]
    for a, w in zip(inputs, whole, strict=True):  # NumPy copies a partly overlapping input
        if np.may_share_memory(a, out) and not (w and a.ctypes.data == out.ctypes.data):
            return None
    single = [a.size == 1 and a.ndim <= out.ndim for a in inputs]
    addresses = [a.ctypes.data for a in arrays]
    if all(w or s for w, s in zip(whole, single, strict=True)):
        # one call over every element; a single value has stride 0 (NumPy's broadcast)
        steps = [item if w else 0 for w in whole] + [item]
        return addresses, out.size, steps, 1, [0] * len(arrays)
    if out.ndim != 2:
        return None
    rows, n = out.shape
    per_row = [a.ndim == 1 and a.shape == (n,) and a.flags.c_contiguous for a in inputs]
    if not all(w or r for w, r in zip(whole, per_row, strict=True)):
        return None
    # a row broadcast along the first axis: one call per row, as NumPy's iterator makes them
    jumps = [0 if r else n * item for r in per_row] + [n * item]
    return addresses, n, [item] * len(arrays), rows, jumps


def _reproduces(ufunc: np.ufunc, loop: tuple[int, int]) -> bool:
    """Whether the loop gives the ufunc's values bit for bit on test arguments: random values
    over many magnitudes and the special values, contiguous and with a broadcast operand."""
    rng = np.random.default_rng(20221216)
    size = 257  # a SIMD loop's body and its tail
    special = np.array([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, np.inf, -np.inf, np.nan, 1e-310, 700.0,
                        -745.5, 1e300, -1e300])  # fmt: skip
    values = rng.standard_normal(size) * 10.0 ** rng.integers(-8, 4, size)
    values[: special.size] = special
    if ufunc.nin == 1:
        cases = [(values,), (values[:252].reshape(12, 21),)]
    else:
        exponents = np.array(rng.uniform(-3.0, 3.0))
        rows = np.abs(values[:252]).reshape(84, 3)
        cases = [
            (np.abs(values), exponents),
            (values, rng.permutation(values)),
            (np.abs(values), np.array(2.0 / 3.0)),
            (rows, np.array([0.5, 2.0 / 3.0, 1.7])),
        ]
    with np.errstate(all="ignore"):
        for inputs in cases:
            inputs = tuple(np.ascontiguousarray(a, dtype=float) for a in inputs)
            expected = ufunc(*inputs)
            got = np.empty_like(expected)
            layout = _layout(inputs, got)
            if layout is None:  # pragma: no cover - the test layouts are planned ones
                return False
            F = np.zeros((1, WIDTH), dtype=np.int64)
            _fill(F[0], loop, ufunc.nin, layout)
            run_loops(F, np.zeros(8, dtype=np.int64))
            if not np.array_equal(got.view(np.int64), expected.view(np.int64)):
                return False
    return True

"""Zero-filled work arrays on the stack of a numba function (no heap, no reference counts).

The integration kernel is compiled without numba's reference counting (``_nrt=False``),
so it cannot allocate with ``np.empty``; its work arrays are ``stack_array(rows, cols,
dtype)`` instead. A size is an integer literal or a tuple standing for its length
(compile-time constants: numba types a tuple with its length, so a kernel gets a
specialisation per model shape whose loops LLVM unrolls), or a run-time integer (one
kernel for every shape). Either way the arrays are distinct from each other and from the
arguments, which LLVM sees (heap arrays passed in might alias).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload
from numba.np.arrayobj import make_array, populate_array

#: Alignment of each stack array (bytes): a cache line, as numba's heap arrays.
ALIGN = 64
#: Largest number of elements of one stack array (a guard against overflowing the stack
#: of a worker thread, 8 MiB by default on Linux).
MAX_ELEMENTS = 65_536


def _extent(ty) -> int | None:
    """The compile-time size an argument stands for: an integer literal, or a tuple's length;
    None for a run-time integer."""
    if isinstance(ty, types.IntegerLiteral):
        return int(ty.literal_value)
    if isinstance(ty, types.BaseTuple):
        return len(ty)
    return None


def _size_value(context, builder, ty, value):
    """A size argument as an ``intp`` LLVM value (a constant where it is one)."""
    intp = context.get_value_type(types.intp)
    static = _extent(ty)
    if static is not None:
        return intp(static)
    return context.cast(builder, value, ty, types.intp)


@intrinsic
def stack_array(typingctx, rows, cols, dtype):
    """A C-contiguous (rows, cols) array of ``dtype`` on the caller's stack, zero-filled.

    Parameters
    ----------
    rows, cols : int literal, tuple or int
        Shape: an integer literal or a tuple (its length) for a compile-time size, or a
        run-time integer (then call it outside loops: each call takes stack space).
    dtype : numba dtype
        Element type, e.g. ``np.float64``.

    The array lives as long as the calling function's frame (do not return it); it has no
    meminfo, so nothing reference-counts it.
    """
    shapes = (rows, cols)
    if not all(_extent(s) is not None or isinstance(s, types.Integer) for s in shapes):
        return None
    static = [_extent(s) for s in shapes]
    if None not in static and static[0] * static[1] > MAX_ELEMENTS:
        raise ValueError(f"stack_array({static[0]}, {static[1]}): more than {MAX_ELEMENTS} "
                         "elements")
    element = dtype.dtype
    array_type = types.Array(element, 2, "C")

    def codegen(context, builder, signature, args):
        data_type = context.get_data_type(element)
        itemsize = context.get_abi_sizeof(data_type)
        intp = context.get_value_type(types.intp)
        n_rows = _size_value(context, builder, rows, args[0])
        n_cols = _size_value(context, builder, cols, args[1])
        if None not in static:
            count = max(static[0] * static[1], 1)
            ptr = cgutils.alloca_once(builder, data_type, size=count)
            nbytes = intp(count * itemsize)
        else:  # run-time size: allocated where the call is, at least one element
            count = builder.mul(n_rows, n_cols)
            one = intp(1)
            count = builder.select(builder.icmp_signed("<", count, one), one, count)
            ptr = builder.alloca(data_type, size=count)
            nbytes = builder.mul(count, intp(itemsize))
        ptr.align = ALIGN
        cgutils.memset(builder, ptr, nbytes, 0)
        ary = make_array(array_type)(context, builder)
        populate_array(ary, data=ptr,
                       shape=cgutils.pack_array(builder, [n_rows, n_cols]),
                       strides=cgutils.pack_array(builder, [builder.mul(n_cols, intp(itemsize)),
                                                            intp(itemsize)]),
                       itemsize=intp(itemsize), meminfo=None)
        return ary._getvalue()

    return array_type(rows, cols, dtype), codegen


def extent(size):
    """The number a size argument of :func:`stack_array` stands for (numba only)."""
    raise NotImplementedError("extent is for numba-compiled code")


@overload(extent, inline="always")
def _extent_overload(size):
    static = _extent(size)
    if static is not None:
        return lambda size: static
    if isinstance(size, types.Integer):
        return lambda size: size
    return None

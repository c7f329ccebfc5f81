"""Zero-filled work arrays on the stack of a numba function (no heap, no reference counts).

The integration kernel is compiled without numba's reference counting (``_nrt=False``),
so it cannot allocate with ``np.empty``; its work arrays are ``stack_array(rows, cols,
dtype)`` instead. The sizes must be compile-time constants: integer literals, or tuples
standing for their length (numba types a tuple with its length, so a kernel gets a
specialisation per model shape), which also lets LLVM see that the arrays are distinct
from each other and from the arguments, and unroll the loops over them.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

#: Alignment of each stack array (bytes): a cache line, as numba's heap arrays.
ALIGN = 64
#: Largest number of elements of one stack array (a guard against overflowing the stack
#: of a worker thread, 8 MiB by default on Linux).
MAX_ELEMENTS = 65_536


def _extent(ty) -> int | None:
    """The compile-time size an argument stands for: an integer literal, or a tuple's length."""
    if isinstance(ty, types.IntegerLiteral):
        return int(ty.literal_value)
    if isinstance(ty, types.BaseTuple):
        return len(ty)
    return None


@intrinsic
def stack_array(typingctx, rows, cols, dtype):
    """A C-contiguous (rows, cols) array of ``dtype`` on the caller's stack, zero-filled.

    Parameters
    ----------
    rows, cols : int literal or tuple
        Shape: compile-time constants, an integer literal or a tuple (its length).
    dtype : numba dtype
        Element type, e.g. ``np.float64``.

    The array lives as long as the calling function's frame (do not return it); it has no
    meminfo, so nothing reference-counts it.
    """
    n_rows, n_cols = _extent(rows), _extent(cols)
    if n_rows is None or n_cols is None:
        return None
    if n_rows * n_cols > MAX_ELEMENTS:
        raise ValueError(f"stack_array({n_rows}, {n_cols}): more than {MAX_ELEMENTS} elements")
    element = dtype.dtype
    array_type = types.Array(element, 2, "C")

    def codegen(context, builder, signature, args):
        data_type = context.get_data_type(element)
        itemsize = context.get_abi_sizeof(data_type)
        count = max(n_rows * n_cols, 1)
        intp = context.get_value_type(types.intp)
        ptr = cgutils.alloca_once(builder, data_type, size=count)
        ptr.align = ALIGN
        cgutils.memset(builder, ptr, intp(count * itemsize), 0)
        ary = make_array(array_type)(context, builder)
        populate_array(ary, data=ptr,
                       shape=cgutils.pack_array(builder, [intp(n_rows), intp(n_cols)]),
                       strides=cgutils.pack_array(builder, [intp(n_cols * itemsize),
                                                            intp(itemsize)]),
                       itemsize=intp(itemsize), meminfo=None)
        return ary._getvalue()

    return array_type(rows, cols, dtype), codegen

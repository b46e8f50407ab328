"""MuJoCo's C API for compiled code: mj_step1 and mj_step2 by symbol name, and MjData's arrays
by address (float_array).

numba calls them as external functions of libmujoco, loaded by llvmlite under the versioned file
name the mujoco wheel ships (libmujoco.so.X.Y.Z). Symbols, unlike ctypes globals, keep numba's
on-disk cache valid across processes."""

import os

import llvmlite.binding
import mujoco
import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic

llvmlite.binding.load_library_permanently(
    os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
mj_step1 = types.ExternalFunction("mj_step1", types.void(types.uint64, types.uint64))
mj_step2 = types.ExternalFunction("mj_step2", types.void(types.uint64, types.uint64))


@intrinsic
def _as_float_pointer(typingctx, address):
    """An integer address as a float64 pointer (compiled code only)."""
    ptr = types.CPointer(types.float64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(ptr))

    return ptr(types.uint64), codegen


@njit(cache=True, inline="always")
def float_array(address, n):
    """The n float64 values at `address` (a MuJoCo buffer the caller keeps alive) as an array."""
    return carray(_as_float_pointer(address), n)


def addresses(arrays) -> tuple[np.ndarray, np.ndarray]:
    """(addresses uint64, lengths int64) of C-contiguous float64 arrays, for float_array."""
    for a in arrays:
        if a.dtype != np.float64 or not a.flags.c_contiguous:
            raise TypeError("float_array needs C-contiguous float64 arrays")
    return (np.array([a.ctypes.data for a in arrays], np.uint64),
            np.array([a.size for a in arrays], np.int64))

"""MuJoCo's C API for compiled code: mj_step1 and mj_step2 by symbol name.

numba calls them as external functions of libmujoco, loaded by llvmlite under the versioned file
name the mujoco wheel ships (libmujoco.so.X.Y.Z). Symbols, unlike ctypes globals, keep numba's
on-disk cache valid across processes."""

import os

import llvmlite.binding
import mujoco
from numba import types

llvmlite.binding.load_library_permanently(
    os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
mj_step1 = types.ExternalFunction("mj_step1", types.void(types.uint64, types.uint64))
mj_step2 = types.ExternalFunction("mj_step2", types.void(types.uint64, types.uint64))

"""Choose MuJoCo's headless OpenGL backend before mujoco is imported.

MuJoCo (and dm_control) read MUJOCO_GL once, at import. When it is unset and there is no X
display, we pick EGL if its library loads, else OSMesa, else leave it unset so that rendering
fails with RenderUnavailable naming the missing system library. A user's MUJOCO_GL is respected.
"""

from __future__ import annotations

import ctypes
import os

LIBRARIES = {
    "egl": ("libEGL.so.1", "Debian/Ubuntu packages libegl1 and libegl-mesa0 (or a GPU driver's EGL)"),
    "osmesa": ("libOSMesa.so.8", "Debian/Ubuntu package libosmesa6"),
}


def loads(lib: str) -> bool:
    try:
        ctypes.CDLL(lib)
        return True
    except OSError:
        return False


def choose() -> str | None:
    """The backend in use after this call (None: none found, MuJoCo's default applies)."""
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    if os.environ.get("DISPLAY"):
        return None  # a display: MuJoCo's default (GLFW) works
    for backend, (lib, _) in LIBRARIES.items():
        if loads(lib):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return None


def missing_message() -> str:
    lines = ["no headless OpenGL backend works: set MUJOCO_GL=egl or MUJOCO_GL=osmesa and install"]
    for backend, (lib, pkg) in LIBRARIES.items():
        state = "found" if loads(lib) else "MISSING"
        lines.append(f"  {backend}: {lib} ({state}) from {pkg}")
    return "\n".join(lines)

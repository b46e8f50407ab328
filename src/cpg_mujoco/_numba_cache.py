"""numba's compile cache for cpg_mujoco: where it lives, and one line while the loop compiles.

numba caches what it compiles (cache=True) in __pycache__ beside each source file when that
folder is writable: a source checkout, a wheel installed into a user's own environment. Where
the installed package is read-only (a system or shared site-packages, a container image),
`setup()` (run by cpg_mujoco/__init__.py, before the package imports numba) points
NUMBA_CACHE_DIR at a user cache folder, $XDG_CACHE_HOME/cpg-mujoco/numba (default
~/.cache/...), so the compile persists there and the next process loads it. A NUMBA_CACHE_DIR
set by the user is left alone.

numba invalidates a cached function only when its own source file changes: the step loop
(loop.step._steps) inlines every block's kernels from their own files, so an edit of a block
(adaptation.py, stability.py, ...) or an upgrade that changes one would otherwise leave the old
compiled loop in use, silently ("Cache invalidation fails to recognize changes in symbols
defined in a different file", numba's Notes on Caching, Caching limitations). `refresh()` (run by
setup()) keeps a digest of every compiled source file of the package in the cache; when it
differs, it removes the package's cached index and object files (*.nbi, *.nbc), so the next run
compiles afresh (and says so).

`announce()` (run by _kernel, which every compiled module of the loop imports) prints one line
to stderr when cpg_mujoco's code starts compiling in a process: the first run after an install or
a source change compiles for 10-30 s, which is otherwise silence. A warm cache prints nothing.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
ENV = "NUMBA_CACHE_DIR"
STAMP = "cpg_mujoco-sources.sha256"  # the digest of the compiled sources the cache was made from


def user_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cpg-mujoco" / "numba"


def _writable(folder: Path) -> bool:
    """numba's own test: can a file be made in folder/__pycache__ (made if missing)?"""
    try:
        cache = folder / "__pycache__"
        cache.mkdir(exist_ok=True)
        tempfile.TemporaryFile(dir=cache).close()
        return True
    except OSError:
        return False


def package_writable() -> bool:
    """Can numba cache beside every source folder of the package?"""
    folders = [PACKAGE] + [p for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()]
    return all(_writable(f) for f in folders)


def setup() -> str | None:
    """Point numba at the user cache folder if the package cannot hold its cache, and drop a
    cache made from other sources (`refresh`); returns the folder set, None where the package's
    own __pycache__ (or the user's setting) serves."""
    if os.environ.get(ENV) or package_writable():
        refresh()
        return None
    path = user_cache_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # numba then falls back to its own user-wide folder, or does not cache
    os.environ[ENV] = str(path)
    numba_config = sys.modules.get("numba.core.config")
    if numba_config is not None:  # numba was imported first: it has read its settings already
        numba_config.CACHE_DIR = str(path)
    refresh()
    return str(path)


def source_folders() -> list[Path]:
    return [PACKAGE] + sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())


def sources_digest(folders: list[Path] | None = None) -> str:
    """sha256 over the package's files with compiled code (numba's njit or the loop's kernel)."""
    h = hashlib.sha256()
    for folder in folders or source_folders():
        for f in sorted(folder.glob("*.py")):
            text = f.read_bytes()
            if b"njit" in text or b"@kernel" in text:
                h.update(f.relative_to(PACKAGE).as_posix().encode() + b"\0" + text + b"\0")
    return h.hexdigest()


def cache_folders(folders: list[Path] | None = None) -> list[Path]:
    """Where numba keeps the cache of each source folder: its __pycache__, or under the
    NUMBA_CACHE_DIR the folder numba's locator names for it."""
    folders = folders or source_folders()
    root = os.environ.get(ENV)
    if not root:
        return [f / "__pycache__" for f in folders]
    from numba.core.caching import _CacheLocator  # numba's own naming of the subfolders

    return [Path(root) / _CacheLocator.get_suitable_cache_subpath(str(f / "x.py"))
            for f in folders]


def refresh(folders: list[Path] | None = None, caches: list[Path] | None = None) -> bool:
    """Remove the package's cached compiled code if it was made from other sources than these;
    True when it did. Never raises: a cache that cannot be read or cleared is numba's to handle."""
    try:
        digest = sources_digest(folders)
        caches = caches or cache_folders(folders)
        stamp = caches[0] / STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        for c in caches:
            for f in list(c.glob("*.nbi")) + list(c.glob("*.nbc")):
                f.unlink(missing_ok=True)
        caches[0].mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_name(f"{STAMP}.{os.getpid()}")
        tmp.write_text(digest + "\n")
        tmp.replace(stamp)
        return True
    except (OSError, ImportError, AttributeError):
        return False


def where() -> str:
    return os.environ.get(ENV) or str(PACKAGE / "**" / "__pycache__")


_announced = False


def announce() -> None:
    """Print one line when cpg_mujoco's compiled code starts compiling in this process."""
    from numba.core import event

    class _Line(event.Listener):
        def on_start(self, ev):
            global _announced
            if _announced:
                return
            py_func = getattr(ev.data.get("dispatcher"), "py_func", None)
            if not getattr(py_func, "__module__", "").startswith("cpg_mujoco"):
                return
            _announced = True
            print(f"cpg-mujoco: compiling the step loop (first run after an install or a "
                  f"change; 10-30 s, then cached in {where()})", file=sys.stderr, flush=True)

        def on_end(self, ev):
            pass

    if not getattr(announce, "done", False):
        event.register("numba:compile", _Line())
        announce.done = True

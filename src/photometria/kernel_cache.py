"""Where numba keeps photometria's compiled kernels: in the installed package when the wheel
was built with them (docs/compilation.md).

``pip install .`` builds a wheel, and the build renders a few small scenes (photometria.warmup)
so that every kernel is compiled once, into ``photometria/_kernels/``, which ships in the wheel.
For that cache to be found again after installing, numba needs a locator of its own: numba's
locators key a module's cache folder on the absolute path of its source (the build folder is
not the install folder), and older numbas judge a cache fresh by the source file's modification
time, which installing a wheel does not keep. This one keys the folder on the module's path
inside the package and stamps it with a hash of the source file's content.

Where the package folder cannot be written (a system-wide install), the prebuilt files are
copied once into the user's numba cache and used from there. Without a prebuilt cache (an
editable install, a wheel whose build could not compile), numba's own locators apply as before.
Each entry in a cache index is keyed on the numba version, the CPU and the kernel's argument
types, so a wheel moved to another machine or numba just compiles again.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.abc
import os
import shutil
import sys
import tempfile
from pathlib import Path

PACKAGE = Path(os.path.realpath(__file__)).parent
CACHE_DIR_NAME = "_kernels"
MARKER = "BUILT"  # written into the cache folder by the build: what it was built with
# "0" ignores a prebuilt cache (numba's own locators then apply), e.g. to time a cold start.
DISABLE_ENV = "PHOTOMETRIA_PREBUILT_KERNELS"


def prebuilt_dir() -> Path | None:
    """The package's prebuilt kernel cache, or None if there is none (or it is switched off)."""
    if os.environ.get(DISABLE_ENV, "").strip() == "0":
        return None
    folder = PACKAGE / CACHE_DIR_NAME
    return folder if (folder / MARKER).is_file() else None


@functools.lru_cache(maxsize=None)
def _content_hash(path: str, mtime_ns: int, size: int) -> str:
    # mtime and size are part of the memo key only, so that a file edited while the process
    # runs is hashed again; the stamp itself is the content's.
    with open(path, "rb") as fh:
        return "sha256:" + hashlib.sha256(fh.read()).hexdigest()


def file_hash(path) -> str:
    """A hash of a file's bytes (not its modification time)."""
    st = os.stat(path)
    return _content_hash(os.fspath(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=None)
def package_hash(package: Path) -> str:
    """A hash of every Python source of the package (names and bytes), once per process."""
    h = hashlib.sha256()
    for f in sorted(package.rglob("*.py")):
        h.update(f.relative_to(package).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return "sha256:" + h.hexdigest()


def source_stamp(path) -> tuple:
    """The freshness stamp of a kernel's module: its own file's hash, and the whole package's.
    numba checks only the stamp of the module that defines a kernel, but a kernel includes the
    code of the functions it inlines from other modules: in an installed package any edit of
    its sources therefore invalidates every prebuilt kernel."""
    return file_hash(path), package_hash(PACKAGE)


def relative_folder(py_file) -> Path | None:
    """The folder of ``py_file`` relative to the package (``raster``, ``.``); None if outside it."""
    try:
        return Path(os.path.realpath(py_file)).parent.relative_to(PACKAGE)
    except ValueError:
        return None


def user_dir() -> Path:
    """Where the kernels go when the package folder is read-only: numba's cache folder
    (``NUMBA_CACHE_DIR``, else the user's cache), one subfolder per installed package and
    version of its sources (so that an upgraded package is seeded from its own prebuilt files)."""
    from numba.core import config
    if config.CACHE_DIR:
        base = Path(config.CACHE_DIR)
    else:
        from numba.misc.appdirs import AppDirs
        base = Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)
    from .version import __version__
    tag = hashlib.sha1(f"{PACKAGE}\0{package_hash(PACKAGE)}".encode()).hexdigest()[:12]
    return base / f"photometria-{__version__}-{tag}"


def writable(folder: Path) -> bool:
    """True if ``folder`` exists or can be made, and a file can be written in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _seed(source: Path, target: Path) -> None:
    """Copy the prebuilt cache files of one module folder that ``target`` lacks (each through
    a temporary name, so that a process reading ``target`` meanwhile never sees half a file)."""
    try:
        names = [p for p in source.iterdir() if p.suffix in (".nbi", ".nbc")]
    except OSError:
        return
    for src in names:
        dst = target / src.name
        if dst.exists():
            continue
        tmp = target / f".{src.name}.{os.getpid()}.tmp"
        try:
            shutil.copyfile(src, tmp)
            os.replace(tmp, dst)
        except OSError:
            try:
                tmp.unlink()
            except OSError:
                pass


@functools.lru_cache(maxsize=None)
def cache_folder(rel: Path, root: Path) -> Path | None:
    """The folder for the kernels of the modules in ``rel``: the prebuilt one if writable, else a
    copy of it in the user's cache; None if neither can be written."""
    prebuilt = root / rel
    if writable(prebuilt):
        return prebuilt
    fallback = user_dir() / rel
    if not writable(fallback):
        return None
    _seed(prebuilt, fallback)
    return fallback


@functools.lru_cache(maxsize=None)
def locator_class():
    """The numba cache locator for photometria's modules (a class; built on first use, since
    it derives from numba's and ``import photometria`` does not import numba)."""
    from numba.core.caching import _CacheLocator

    class PackageCacheLocator(_CacheLocator):
        """numba cache locator: photometria's prebuilt kernel cache, stamped by source content."""

        def __init__(self, py_func, py_file, cache_path):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.fspath(cache_path)

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return source_stamp(self._py_file)

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            root = prebuilt_dir()
            if root is None or not os.path.isfile(py_file):
                return None
            rel = relative_folder(py_file)
            if rel is None:
                return None
            folder = cache_folder(rel, root)
            return None if folder is None else cls(py_func, py_file, folder)

    return PackageCacheLocator


def register() -> None:
    """Put the locator first in numba's list (idempotent). It must run before any kernel module
    is imported: numba picks a function's cache folder when ``@njit(cache=True)`` decorates it."""
    from numba.core import caching
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    cls = locator_class()
    if cls not in impl._locator_classes:
        impl._locator_classes.insert(0, cls)


class _RegisterAfterImport(importlib.abc.MetaPathFinder):
    """Runs :func:`register` right after ``numba.core.caching`` is imported, so that
    ``import photometria`` need not import numba itself (about 0.25 s)."""

    NAME = "numba.core.caching"

    def find_spec(self, fullname, path=None, target=None):
        if fullname != self.NAME:
            return None
        _remove_hook()
        from importlib.util import find_spec
        spec = find_spec(fullname)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            register()

        loader.exec_module = exec_and_register
        return spec


_HOOK = _RegisterAfterImport()


def _remove_hook() -> None:
    try:
        sys.meta_path.remove(_HOOK)
    except ValueError:
        pass


def install() -> None:
    """Register the locator now if numba is loaded, else as soon as it is (called by
    ``import photometria``). Does nothing without a prebuilt cache."""
    if prebuilt_dir() is None:
        return
    if _RegisterAfterImport.NAME in sys.modules:
        register()
    elif _HOOK not in sys.meta_path:
        sys.meta_path.insert(0, _HOOK)

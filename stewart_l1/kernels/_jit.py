"""The one compile-and-cache discipline of every numba kernel of stewart-l1.

Every compiled function of :mod:`stewart_l1.kernels` is declared with
:func:`kernel` (never with ``numba.njit`` directly), which gives them one
on-disk cache with three properties numba's default cache lacks:

* **One stamp for all kernels.** Numba keys a cached function on the source
  of *its own* file only, so a kernel that inlines a helper of another file
  keeps its stale machine code after that helper changes. Here the stamp of
  every kernel is a hash of the sources of *all* kernel files (and of the
  numba version), so any change to any kernel file recompiles them all.
* **A private cache or none.** Numba loads its cache files with pickle, so
  whoever can write into the cache directory can run code as the user. The
  cache directory ``<base>/kernels-<stamp>`` is therefore used only when it
  is private (:func:`private_directory`): created by this user with mode
  0700 (or found so), checked with ``os.lstat`` (a symbolic link is never
  followed), owned by this user, no access for group or others, and every
  directory above it owned by this user or root and writable by nobody else
  unless it is sticky (``/tmp``). The bases are tried in order:
  ``$STEWART_L1_CACHE_DIR``; numba's ``$NUMBA_CACHE_DIR``; the package's
  ``kernels/__pycache__``; ``$XDG_CACHE_HOME/stewart-l1`` (default
  ``~/.cache/stewart-l1``); ``<system temporary directory>/stewart-l1-<uid>``.
  A base that cannot be written is skipped silently (a read-only install); a
  directory that exists but fails the checks (another owner, open
  permissions, a link) is never used, and one :class:`CacheWarning` says so.
  When no base qualifies, the kernels are compiled in memory on first use.
  ``STEWART_L1_CACHE_DIR=off`` disables the cache; so does numba's
  ``NUMBA_CACHE_LOCATOR_CLASSES`` (its locators would bypass these checks).
* **A cache that never breaks the program.** A truncated or garbled cache
  file (index ``.nbi`` or data ``.nbc``) is ignored and the kernel compiled
  and written again; a cache that cannot be written is skipped.

Compiling all kernels takes a few seconds on first use; cached, loading them
takes well under a second.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
import types
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numba import njit

__all__ = [
    "CACHE_DIR",
    "CacheWarning",
    "CompiledCall",
    "before_preload",
    "cache_enabled",
    "cache_lists",
    "entry_point",
    "forget_before_preload",
    "kernel",
    "preload",
    "private_directory",
    "record_compilations",
    "threading_info",
    "variant",
]

_KERNEL_DIR = Path(__file__).resolve().parent
_OFF = ("", "0", "off", "none", "false", "no")


class CacheWarning(UserWarning):
    """A kernel cache directory was refused (it is not private to this user)."""


def _fingerprint() -> str:
    """Hash of every kernel source file and of the numba version."""
    h = hashlib.sha256(numba.__version__.encode())
    for path in sorted(_KERNEL_DIR.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _uid() -> int:
    return os.getuid() if hasattr(os, "getuid") else 0


def _trusted_ancestors(directory: Path) -> str | None:
    """Why a directory whose ancestors include one another user could swap
    (owned by someone else, or writable by others without the sticky bit)
    is unsafe, or ``None``. ``directory`` is resolved (no links left)."""
    uid = _uid()
    for path in (directory, *directory.parents):
        st = os.lstat(path)
        if st.st_uid not in (uid, 0):
            return f"{path} is owned by uid {st.st_uid}"
        if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and not st.st_mode & stat.S_ISVTX:
            return f"{path} is writable by other users (mode {stat.S_IMODE(st.st_mode):o}, not sticky)"
    return None


def _mkdir_private(path: Path) -> None:
    """Create ``path`` and its missing parents with mode 0700 (existing ones are kept)."""
    missing = []
    while not os.path.lexists(path):
        missing.append(path)
        path = path.parent
    for p in reversed(missing):
        try:
            os.mkdir(p, 0o700)
        except FileExistsError:
            pass


def private_directory(path: str | Path) -> tuple[bool, str | None]:
    """Make ``path`` a private directory of this user, or say why it is not one.

    Returns ``(ok, refusal)``: ``(True, None)`` when ``path`` now exists as a
    directory (not a link) owned by this user with no group or other
    permission bits, below ancestors no other user can change (module
    docstring); ``(False, None)`` when it cannot be created or written (no
    warning: a read-only install); ``(False, reason)`` when it exists but is
    not private (never to be used).
    """
    path = Path(os.path.abspath(path))
    try:
        parent = Path(os.path.realpath(path.parent))
        _mkdir_private(parent)
        target = parent / path.name
        try:
            os.mkdir(target, 0o700)
        except FileExistsError:
            pass
        st = os.lstat(target)
        why = _trusted_ancestors(parent)
    except OSError:
        return False, None
    if os.name != "posix":  # (no POSIX owner and mode bits: ACLs guard a profile's directories)
        why = None
    if why is not None:
        return False, why
    if stat.S_ISLNK(st.st_mode):
        return False, f"{target} is a symbolic link"
    if not stat.S_ISDIR(st.st_mode):
        return False, f"{target} is not a directory"
    if os.name == "posix" and st.st_uid != _uid():
        return False, f"{target} is owned by uid {st.st_uid}, not by this user ({_uid()})"
    if os.name == "posix" and st.st_mode & 0o077:
        return False, f"{target} has mode {stat.S_IMODE(st.st_mode):o}: other users may read or write it"
    if not os.access(target, os.W_OK | os.X_OK):
        return False, None
    try:
        with tempfile.TemporaryFile(dir=target):
            pass
    except OSError:
        return False, None
    return True, None


def _bases() -> list[str]:
    """The candidate bases of the cache, in order (module docstring)."""
    explicit = os.environ.get("STEWART_L1_CACHE_DIR")
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    bases = [explicit, os.environ.get("NUMBA_CACHE_DIR"), str(_KERNEL_DIR / "__pycache__")]
    bases.append(os.path.join(xdg, "stewart-l1") if os.path.isabs(xdg) else None)
    bases.append(os.path.join(tempfile.gettempdir(), f"stewart-l1-{_uid()}"))
    return [b for b in bases if b]


def select_cache_dir(bases: Iterable[str], stamp: str) -> Path | None:
    """The first ``<base>/kernels-<stamp>`` that is a private directory
    (:func:`private_directory`), or ``None``; at most one :class:`CacheWarning`
    names the directories refused on the way."""
    refused = []
    chosen = None
    for base in bases:
        candidate = Path(base) / f"kernels-{stamp}"
        ok, why = private_directory(candidate)
        if why is not None:
            refused.append(why)
        if ok:
            chosen = candidate
            break
    if refused:
        where = f"using {chosen}" if chosen is not None else "compiling the kernels without a cache"
        # (warn_explicit at "stewart-l1", line 0: no source line to print, so the warning is one line)
        warnings.warn_explicit(f"kernel cache refused ({'; '.join(refused)}): {where}", CacheWarning, "stewart-l1", 0)
    return chosen


def _cache_dir() -> Path | None:
    explicit = os.environ.get("STEWART_L1_CACHE_DIR")
    if explicit is not None and explicit.strip().lower() in _OFF:
        return None
    if os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES"):
        return None
    return select_cache_dir(_bases(), _fingerprint())


#: Directory of the compiled kernels, or ``None`` when they are not cached.
CACHE_DIR: Path | None = _cache_dir()


def _install_locator() -> bool:
    """Register a numba cache locator for the files of this package; False
    when this numba has no locator API or there is no private cache directory
    (then the kernels are not cached)."""
    try:
        from numba.core.caching import CacheImpl, _CacheLocator
    except ImportError:  # pragma: no cover - another numba layout
        return False
    if CACHE_DIR is None:
        return False
    stamp = CACHE_DIR.name

    class _KernelLocator(_CacheLocator):
        """Cache of one kernel: :data:`CACHE_DIR`, stamped by all kernel sources."""

        def __init__(self, py_func: Callable[..., Any], py_file: str):
            self._lineno = py_func.__code__.co_firstlineno
            self._path = str(CACHE_DIR)

        def ensure_cache_path(self) -> None:
            if not private_directory(self._path)[0]:  # (removed or changed since the start: do not save)
                raise OSError(f"the kernel cache {self._path} is no longer a private directory")

        def get_cache_path(self) -> str:
            return self._path

        def get_source_stamp(self) -> str:
            return stamp

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Callable[..., Any], py_file: str) -> _KernelLocator | None:
            try:
                inside = Path(py_file).resolve().parent == _KERNEL_DIR
            except OSError:
                return None
            return cls(py_func, py_file) if inside else None

    if not any(getattr(c, "__name__", "") == "_KernelLocator" for c in CacheImpl._locator_classes):
        CacheImpl._locator_classes.insert(0, _KernelLocator)
    return True


_CACHED = _install_locator()


def _safe_cache_class(base: type) -> type:
    """``base`` (numba's per-function cache) whose load and save never raise:
    a truncated or garbled index or data file reads as a cache miss (the
    kernel is compiled, and the files written again), a failed write is skipped."""

    class SafeFunctionCache(base):
        def load_overload(self, sig: Any, target_context: Any) -> Any:
            try:
                return super().load_overload(sig, target_context)
            except Exception:  # noqa: BLE001 - any damage of a cache file is a miss
                try:  # the index goes: the save after the compilation writes a fresh one
                    os.unlink(os.path.join(self.cache_path, self._impl.filename_base + ".nbi"))
                except OSError:
                    pass
                return None

        def save_overload(self, sig: Any, data: Any) -> None:
            try:
                super().save_overload(sig, data)
            except Exception:  # noqa: BLE001 - a cache that cannot be written is no cache
                pass

    SafeFunctionCache.__name__ = SafeFunctionCache.__qualname__ = f"Safe{base.__name__}"
    return SafeFunctionCache


_SAFE_CACHES: dict[type, type] = {}


def _compile_once(dispatcher: Any) -> None:
    """After its first compilation (or cache load), ``dispatcher`` compiles no
    other specialisation: a call with other argument types raises
    ``TypeError`` (the caller converts and retries), so its Python caller
    need not test the types of its arguments before every call."""
    compile_for_args = dispatcher._compile_for_args  # (called by numba's C dispatcher by name)

    def compile_once(*args: Any, **kws: Any) -> Any:
        out = compile_for_args(*args, **kws)
        dispatcher.disable_compile()
        return out

    dispatcher._compile_for_args = compile_once
    dispatcher._compiles_once = True


def _compile(fn: Callable[..., Any], options: dict[str, Any]) -> Any:
    signature = options.pop("signature", None)
    once = options.pop("compile_once", False)
    dispatcher = njit(**options)(fn) if signature is None else njit(signature, **options)(fn)
    if once:
        _compile_once(dispatcher)
    if not options.get("cache"):
        return dispatcher
    cache = dispatcher._cache  # (numba has no public hook for a cache's loading)
    kind = type(cache)
    if kind.__name__ != "NullCache" and hasattr(kind, "load_overload"):
        if kind not in _SAFE_CACHES:
            _SAFE_CACHES[kind] = _safe_cache_class(kind)
        cache.__class__ = _SAFE_CACHES[kind]
    return dispatcher


def kernel(fn: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``numba.njit`` with the cache discipline of this module (use as
    ``@kernel`` or ``@kernel(parallel=True)``).

    ``signature=`` (a numba signature) compiles the kernel once, for those
    types, when it is defined (loaded from the cache when cached); callers'
    arguments are converted to them (a constant ``int`` is no
    ``Literal[int]`` specialisation, a writable array fits a read-only
    parameter). For a helper called with many constant offsets or with
    arrays of both kinds, that is one compilation instead of one per call
    site (:func:`record_compilations` counts them). ``compile_once=True``:
    compiled lazily for the types of the first call, then for no others (a
    call with other types raises ``TypeError``: the hot path of a Python
    caller that converts its inputs only then, :func:`_compile_once`)."""
    options.setdefault("cache", _CACHED)
    options.setdefault("nogil", True)
    if fn is None:
        return lambda f: _compile(f, options)
    return _compile(fn, options)


def variant(fn: Callable[..., Any], suffix: str) -> Callable[..., Any]:
    """A copy of the plain function ``fn`` under the name ``fn.__name__ +
    suffix``: compile it with other options (``kernel(variant(f, "_parallel"),
    parallel=True)``) as a separately cached kernel of the same source."""
    out = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + suffix, fn.__defaults__, fn.__closure__)
    out.__qualname__ = fn.__qualname__ + suffix
    return out


def threading_info() -> dict[str, Any]:
    """numba's version, thread count and threading layer (``None`` before a
    parallel kernel has run), for the benchmark's machine record."""
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        layer = None
    return {"numba_threads": numba.config.NUMBA_NUM_THREADS, "numba_threading_layer": layer}


class CompileRecord:
    """The kernel compilations seen by :func:`record_compilations`: one entry
    per function and signature, ``(name, signature, inclusive s, exclusive s)``
    (exclusive: without the callees compiled inside it). The seconds are CPU
    seconds of the compiling thread (``time.thread_time``: numba compiles in
    the calling thread), so that on a shared machine they are what the
    compilation costs, not how long it waited for a core."""

    def __init__(self) -> None:
        self.entries: list[tuple[str, str, float, float]] = []
        self._stack: list[list[float]] = []

    def on_start(self, event: Any) -> None:
        import time  # noqa: PLC0415 - only when recording

        self._stack.append([time.thread_time(), 0.0])

    def on_end(self, event: Any) -> None:
        import time  # noqa: PLC0415 - only when recording

        start, nested = self._stack.pop()
        total = time.thread_time() - start
        if self._stack:
            self._stack[-1][1] += total
        data = event.data or {}
        dispatcher = data.get("dispatcher")
        name = getattr(getattr(dispatcher, "py_func", None), "__qualname__", str(dispatcher))
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "")
        args = ", ".join(str(a) for a in data.get("args", ()))
        self.entries.append((f"{module}.{name}", f"({args})", total, total - nested))


def record_compilations() -> Any:
    """A context manager yielding a :class:`CompileRecord` of every numba
    compilation (not cache load) inside it, with its CPU time in seconds."""
    import contextlib  # noqa: PLC0415 - only when recording

    from numba.core import event  # noqa: PLC0415 - only when recording

    record = CompileRecord()

    class _Listener(event.Listener):
        def on_start(self, ev: Any) -> None:
            record.on_start(ev)

        def on_end(self, ev: Any) -> None:
            record.on_end(ev)

    @contextlib.contextmanager
    def _scope() -> Any:
        with event.install_listener("numba:compile", _Listener()):
            yield record

    return _scope()


def _preload_dispatcher(dispatcher: Any) -> int:
    """Load every specialisation of ``dispatcher`` its cache index lists (for
    this machine and this source); the number loaded."""
    cache = getattr(dispatcher, "_cache", None)
    index_file = getattr(cache, "_cache_file", None)
    if index_file is None or not hasattr(cache, "_index_key"):
        return 0
    codegen = dispatcher.targetctx.codegen()
    loaded = 0
    for key in list(index_file._load_index()):
        sig = key[0]
        if tuple(sig) in dispatcher.overloads or key[1:] != cache._index_key(sig, codegen)[1:]:
            continue
        if dispatcher._can_compile:
            dispatcher.compile(sig)  # (a cache hit: a load, not a compilation)
            loaded += 1
    if loaded and getattr(dispatcher, "_compiles_once", False):
        dispatcher.disable_compile()
    return loaded


_PRELOADED: set[str] = set()
_BEFORE_PRELOAD: list[Callable[[], None]] = []


def before_preload(callback: Callable[[], None]) -> None:
    """Call ``callback()`` once, at the start of the next :func:`preload`
    (before anything is loaded): the join of a background compilation into
    the cache (``stewart_l1.cli._background``), so that the closed loop loads
    what the background process compiled instead of compiling it again."""
    _BEFORE_PRELOAD.append(callback)


def forget_before_preload(callback: Callable[[], None]) -> None:
    """Undo :func:`before_preload` (the background compilation ended first)."""
    while callback in _BEFORE_PRELOAD:
        _BEFORE_PRELOAD.remove(callback)


def cache_enabled() -> bool:
    """Whether the kernels are cached (in the private :data:`CACHE_DIR`)."""
    return CACHE_DIR is not None and _CACHED


def cache_lists(*names: str) -> bool:
    """Whether the cache holds an index for any of the kernels ``names``
    (``"closed_loop.pinocchio_tick"``: the module below ``stewart_l1.kernels``
    and the function), without importing them: a directory listing, well under
    a millisecond. ``False`` when there is no cache. (An index may list other
    specialisations than a caller needs: a hint that the cache is warm.)"""
    if not cache_enabled():
        return False
    try:
        files = os.listdir(CACHE_DIR)
    except OSError:
        return False
    prefixes = tuple(f"{name}-" for name in names)
    return any(f.endswith(".nbi") and f.startswith(prefixes) for f in files)


def preload(*modules: str) -> int:
    """Load from the cache, now, the compiled specialisations of the kernels
    of ``modules`` (``"stewart_l1.kernels.plant"``, ...) that earlier runs
    saved, so that their first call in a timed loop does not pay for the
    loading (tens of milliseconds each): the closed loop of a first run is
    then as fast as the benchmark's (docs/performance.md). Nothing is
    compiled; a kernel with no cache entry is left alone; any failure is a
    no-op; a module is preloaded once per process (the index files are not
    read again by every run). Returns the number of specialisations loaded."""
    import importlib  # noqa: PLC0415 - only when preloading

    from numba.core.registry import CPUDispatcher  # noqa: PLC0415 - only when preloading

    while _BEFORE_PRELOAD:
        _BEFORE_PRELOAD.pop(0)()
    if not _CACHED:
        return 0
    loaded = 0
    for name in modules:
        if name in _PRELOADED:  # (once per process: what a run compiles or loads stays loaded)
            continue
        _PRELOADED.add(name)
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        for obj in list(vars(module).values()):
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == name:
                try:
                    loaded += _preload_dispatcher(obj)
                except Exception:  # noqa: BLE001 - a cache that does not load is loaded at the first call
                    pass
    return loaded


# ------------------------------------------------------------ entry points
def _type_key(a: Any) -> tuple:
    """What numba's type of the argument ``a`` depends on (cheap to find)."""
    if isinstance(a, np.ndarray):
        f = a.flags
        return (a.dtype, a.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    return (type(a),)


_ENTRY_POINTS: dict[tuple, Callable[..., Any]] = {}


def entry_point(dispatcher: Any, *args: Any) -> Callable[..., Any]:
    """The compiled entry point of the kernel ``dispatcher`` for the types of
    ``args`` (compiled, or loaded from the cache, now if need be), cached per
    argument types. A call through it skips numba's type dispatch (about
    0.3 us of the ~0.6 us a call with record arguments costs from Python;
    ``numba.typeof`` of a record array alone takes milliseconds, paid once
    here): for a hot path that passes arguments of exactly those types every
    time (the same arrays and records, Python ints and floats). The entry
    point checks dtypes, not shapes, layouts or flags: the caller must."""
    key = (id(dispatcher), *(_type_key(a) for a in args))
    call = _ENTRY_POINTS.get(key)
    if call is None:
        sig = tuple(numba.typeof(a) for a in args)
        if sig not in dispatcher.overloads:
            dispatcher.compile(sig)
        call = _ENTRY_POINTS[key] = dispatcher.overloads[sig].entry_point
    return call


class CompiledCall:
    """A kernel called from a Python hot path through its compiled entry point
    (:func:`entry_point` of the first call's argument types).

    The first call goes through numba's dispatcher (compiling or loading the
    specialisation); every later ``call`` is that specialisation's entry
    point, without type resolution (``stewart-l1 bench``'s ``tsd`` and ``fd``
    rows). The caller passes exactly the types of the first call (arrays of
    the same dtypes, dimensions and layouts, tested before the call)."""

    __slots__ = ("_dispatcher", "call")

    def __init__(self, dispatcher: Any):
        self._dispatcher = dispatcher
        self.call: Callable[..., Any] = self._first

    def _first(self, *args: Any) -> Any:
        out = self._dispatcher(*args)
        self.call = entry_point(self._dispatcher, *args)
        return out

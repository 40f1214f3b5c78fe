"""numba, when it is installed: the one place that asks.

:func:`jitable` marks a scalar helper written in plain Python (loops over small arrays,
``math`` only). Called from Python it stays the plain function, so the readable engine
and the compiled kernels run the same code. :func:`njit` compiles a kernel; every
:func:`jitable` helper the kernel (or a helper) calls by its global name is compiled
with it and inlined at the numba IR level (a call with many array arguments otherwise
costs ~200 ns in reference counting, more than the arithmetic).
"""

from __future__ import annotations

import ast
import contextlib
import functools
import hashlib
import importlib.util
import math
import os
import types
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "HAVE_NUMBA",
    "MATHS",
    "CompileTime",
    "available",
    "compile_timer",
    "jitable",
    "jitted",
    "njit",
    "vector_alternative",
    "vector_function",
    "with_globals",
]

F = TypeVar("F", bound=Callable[..., Any])

#: numba is a core dependency, but the package stays importable without it. It is imported
#: when the first kernel is compiled (:func:`njit`, :func:`jitted`), not with this module:
#: the declarations and the command line's help load no numba.
HAVE_NUMBA = importlib.util.find_spec("numba") is not None

_JITABLE: dict[int, Callable[..., Any]] = {}  # id -> helper (the reference keeps the id)
_INLINED: dict[tuple[int, str], Any] = {}  # (id, maths) -> its inlined dispatcher
#: The special functions a kernel may be compiled with: the IEEE library ("ieee", the
#: default and the reference) or the inline, vectorisable ones of :mod:`rpfc._vecmath`
#: ("vector", at most 1 ulp from the library).
MATHS = ("ieee", "vector")


class CompileTime:
    """Seconds numba spent compiling inside a :func:`compile_timer` block (outermost
    compilations only, so a kernel and the helpers compiled within it count once; a
    kernel loaded from numba's on-disk cache does not compile).

    Examples
    --------
    >>> with compile_timer() as compiling:
    ...     pass
    >>> compiling.seconds
    0.0
    """

    def __init__(self) -> None:
        self.seconds = 0.0
        self._depth = 0
        self._since = 0.0

    def start(self) -> None:
        """A compilation starts (numba's ``numba:compile`` event)."""
        import time

        if self._depth == 0:
            self._since = time.perf_counter()
        self._depth += 1

    def end(self) -> None:
        """A compilation ends."""
        import time

        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._since


@contextlib.contextmanager
def compile_timer() -> Iterator[CompileTime]:
    """Time numba's compilations inside the block (:class:`CompileTime`; 0 without
    numba), e.g. to report a first flight's compilation apart from the flight."""
    timer = CompileTime()
    if not HAVE_NUMBA:  # pragma: no cover - without numba
        yield timer
        return
    from numba.core import event

    with event.install_listener("numba:compile", _compile_listener()(timer)):
        yield timer


@functools.cache
def _compile_listener() -> type:
    """The class of the numba event listener that tells a :class:`CompileTime` when a
    compilation starts and ends (made once: a class made per flight cost about 0.1 ms
    of a warm ``simulate()`` after the kernel had run)."""
    from numba.core import event

    class _Listener(event.Listener):
        def __init__(self, timer: CompileTime) -> None:
            self.timer = timer

        def on_start(self, ev: Any) -> None:
            self.timer.start()

        def on_end(self, ev: Any) -> None:
            self.timer.end()

    return _Listener


def available() -> bool:
    """True if numba can be imported and is not disabled by ``RPFC_DISABLE_NUMBA=1``."""
    return HAVE_NUMBA and os.environ.get("RPFC_DISABLE_NUMBA", "") != "1"


def jitable(fn: F) -> F:
    """Mark ``fn`` as a helper that compiled kernels inline; return it unchanged."""
    _JITABLE[id(fn)] = fn
    return fn


_VECTOR_ALTERNATIVE: dict[int, str] = {}  # id of a helper -> its rpfc._vecmath stand-in


def vector_alternative(name: str) -> Callable[[F], F]:
    """Mark a :func:`jitable` helper whose compiled ``maths="vector"`` version is the
    function ``name`` of :mod:`rpfc._vecmath` (same results within its stated ulp, e.g.
    sin and cos from one reduction); the IEEE version and plain Python run ``fn``."""

    def mark(fn: F) -> F:
        _VECTOR_ALTERNATIVE[id(fn)] = name
        return jitable(fn)

    return mark


def _rebound(fn: Callable[..., Any], maths: str = "ieee") -> Callable[..., Any]:
    """A copy of ``fn`` whose global names of :func:`jitable` helpers refer to their
    compiled, inlined versions (the plain module keeps the plain functions); with
    ``maths="vector"`` its global ``math`` is :func:`rpfc._vecmath.VECTOR_MATH`."""
    code = fn.__code__
    names = {
        n
        for n in code.co_names
        if id(fn.__globals__.get(n)) in _JITABLE and fn.__globals__.get(n) is not fn
    }
    swap = maths == "vector" and "math" in code.co_names and fn.__globals__.get("math") is math
    if not names and not swap:
        return fn
    g = dict(fn.__globals__)
    for n in names:
        alternative = _VECTOR_ALTERNATIVE.get(id(g[n])) if maths == "vector" else None
        if alternative is None:
            g[n] = jitted(g[n], maths)
        else:
            _vector_math()  # its helpers are jitable
            from rpfc import _vecmath

            g[n] = jitted(getattr(_vecmath, alternative))
    if swap:
        g["math"] = _vector_math()
    copy = types.FunctionType(code, g, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__, copy.__doc__ = fn.__qualname__, fn.__doc__
    copy.__module__ = fn.__module__
    return copy


_VECTOR_MATH: list[types.ModuleType] = []


def _vector_math() -> types.ModuleType:
    """A stand-in for the ``math`` module: the library's functions, with the compiled,
    inlined ones of :mod:`rpfc._vecmath` in place of sin, cos, atan and asin (made once)."""
    if not _VECTOR_MATH:
        from rpfc import _vecmath

        for helper in _vecmath.HELPERS:
            jitable(helper)
        mod = types.ModuleType("rpfc_vector_math")
        for name in dir(math):
            if not name.startswith("_"):
                setattr(mod, name, getattr(math, name))
        for fn in _vecmath.FUNCTIONS:  # compiled once each, called (not inlined in IR)
            setattr(mod, fn.__name__, _called(fn))
        _VECTOR_MATH.append(mod)
    return _VECTOR_MATH[0]


def _called(fn: Callable[..., Any]) -> Any:
    """``fn`` compiled on its own (its helpers inlined into it), for kernels to call: a
    function inlined at every call site of a large kernel multiplies its compile time."""
    if not HAVE_NUMBA:
        return fn
    key = (id(fn), "called")
    if key not in _INLINED:
        import numba

        _INLINED[key] = numba.njit(cache=True, nogil=True, error_model="numpy")(_rebound(fn))
    return _INLINED[key]


def vector_function(name: str) -> Any:
    """The compiled vector special function ``name`` ("sin", "cos", "atan", "asin")."""
    return getattr(_vector_math(), name)


def jitted(fn: Callable[..., Any], maths: str = "ieee") -> Any:
    """The compiled version of a helper, inlined into its callers (``fn`` without numba),
    with the special functions ``maths`` (:data:`MATHS`).

    One dispatcher per function and maths, and a rebound copy is cached under
    ``<qualname>__<maths>``, so the IEEE and vector builds of a helper never share an
    on-disk cache entry (numba names its cache files by qualname and line).
    """
    if not HAVE_NUMBA:
        return fn
    key = (id(fn), maths)
    if key not in _INLINED:
        _JITABLE.setdefault(id(fn), fn)
        import numba

        target = _rebound(fn, maths)
        if target is not fn:  # its own on-disk cache entry (numba names it by qualname)
            target.__qualname__ = f"{fn.__qualname__}__{maths}"
        _INLINED[key] = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(
            target
        )
    return _INLINED[key]


def njit(
    fn: Callable[..., Any],
    *,
    inline: bool = False,
    parallel: bool = False,
    variant: str = "",
    constants: dict[str, Any] | None = None,
    refcounts: bool | None = None,
    maths: str = "ieee",
    noalias: bool = False,
) -> Any:
    """``numba.njit`` with the package's options (cached on disk), or ``fn`` itself
    without numba. Only module-level functions are passed here, never closures built by
    a factory (their cache entries could collide).

    ``variant`` names a second compiled version of ``fn`` whose module-level names in
    ``constants`` take the given values: numba reads them as compile-time constants and
    drops the branches they switch off. The variant is cached under
    ``<qualname>__<variant>``, so it never shares a cache entry with ``fn``.
    ``refcounts=False`` compiles without numba's reference counting (no array may be
    allocated in the function or the helpers it inlines; every array is passed in):
    numba otherwise counts references to every array view it creates, an atomic
    operation each (measured: a third of a flight kernel's time). Left at None, a
    function called from such a kernel inherits the caller's setting; ``True`` keeps the
    counting (and allocation) in a function called from one. ``maths="vector"`` compiles
    ``fn`` and the helpers it inlines with the special functions of :mod:`rpfc._vecmath`
    (a variant: it needs a variant name). ``noalias=True`` tells LLVM that no two array
    arguments of ``fn`` overlap (C's ``restrict``; numba's own parallel loops do the same):
    without it LLVM cannot vectorise a loop that writes one array and reads another. Only
    for kernels whose callers never pass views of one buffer that is written.
    """
    if bool(variant) != bool(constants or maths != "ieee"):
        raise ValueError("a variant needs its constants or maths, and those a variant name")
    if maths not in MATHS:
        raise ValueError(f"maths must be one of {MATHS}, got {maths!r}")
    if not HAVE_NUMBA:
        return _with_constants(fn, fn, variant, constants) if variant else fn
    if inline:
        return jitted(fn, maths)
    target = _rebound(fn, maths)
    if variant:
        target = _with_constants(fn, target, variant, constants)
    options: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}
    if parallel:
        options["parallel"] = True
    if refcounts is not None:
        options["_nrt"] = refcounts
    if noalias:
        options["pipeline_class"] = _noalias_compiler()
    import numba

    return _stamp_helpers(numba.njit(**options)(target), target)


_NOALIAS: list[Any] = []


def _noalias_compiler() -> Any:
    """numba's compiler with its ``noalias`` flag set (every array argument ``restrict``)."""
    if not _NOALIAS:
        from numba.core.compiler import Compiler

        class NoAliasCompiler(Compiler):
            def define_pipelines(self) -> Any:
                self.state.flags.noalias = True
                return super().define_pipelines()

        _NOALIAS.append(NoAliasCompiler)
    return _NOALIAS[0]


def _with_constants(
    fn: Callable[..., Any], target: Callable[..., Any], variant: str, constants: Any
) -> Callable[..., Any]:
    """A copy of ``target`` (``fn`` or its rebound copy) whose module-level names in
    ``constants`` take the given values, named ``<qualname>__<variant>``."""
    g = dict(target.__globals__)
    g.update(constants or {})
    copy = types.FunctionType(target.__code__, g, fn.__name__, fn.__defaults__)
    copy.__qualname__ = f"{fn.__qualname__}__{variant}"
    copy.__module__, copy.__doc__ = fn.__module__, fn.__doc__
    return copy


def with_globals(fn: F, names: dict[str, Any]) -> F:
    """A plain-Python copy of ``fn`` whose module-level ``names`` take the given values
    (the Python engine runs a compiled schedule with some of its parts replaced)."""
    g = dict(fn.__globals__)
    g.update(names)
    copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__, copy.__doc__, copy.__module__ = fn.__qualname__, fn.__doc__, fn.__module__
    return copy  # type: ignore[return-value]


def _helper_sources(fn: Callable[..., Any]) -> str:
    """SHA-256 of the source files of the :func:`jitable` helpers ``fn`` reaches (calls by
    their global names, and those they call, ...) and of the rpfc modules they import
    from (:func:`helper_files`): the same set in every process."""
    digest = hashlib.sha256()
    for name in sorted(helper_files(fn)):
        digest.update(name.encode())
        with contextlib.suppress(OSError):  # a source that went away: stamp its name only
            digest.update(Path(name).read_bytes())
    return digest.hexdigest()


def helper_files(fn: Callable[..., Any]) -> set[str]:
    """The source files a compiled ``fn``'s machine code depends on: its helpers' (the
    :func:`jitable` functions and kernels it reaches) and those of the rpfc modules they
    import from (the homes of the constants numba freezes into it, e.g. a layout)."""
    files: set[str] = set()
    seen: set[int] = set()
    todo: list[Any] = [fn]
    while todo:
        f = todo.pop()
        for name in f.__code__.co_names:
            h: Any = f.__globals__.get(name)
            if _VECTOR_MATH and h is _VECTOR_MATH[0]:  # the vector special functions
                files.add(str(Path(__file__).with_name("_vecmath.py")))
                continue
            if hasattr(h, "py_func") and hasattr(h, "signatures"):
                h = h.py_func  # another compiled kernel: its code is linked into this one
            elif id(h) not in _JITABLE:
                continue
            if id(h) not in seen and hasattr(h, "__code__") and hasattr(h, "__globals__"):
                seen.add(id(h))
                files.add(h.__code__.co_filename)
                todo.append(h)
    return files | {f for name in list(files) for f in _rpfc_imports(name)}


_PACKAGE = Path(__file__).resolve().parent


# (path, mtime_ns, size) -> _rpfc_imports(path): every kernel decorated at import walks
# the same few modules, and parsing them again for each one cost ~0.5 s per process
_IMPORTS_SEEN: dict[tuple[str, int, int], frozenset[str]] = {}


def _rpfc_imports(path: str) -> set[str]:
    """The source files of the rpfc modules that the module at ``path`` imports from: the
    homes of the constants (layouts, sizes, codes) numba freezes into a kernel, which the
    helpers' own files do not show. Parsed once per version of the file (its time stamp
    and size) in a process."""
    try:
        stat = os.stat(path)
    except OSError:
        return set()
    key = (path, stat.st_mtime_ns, stat.st_size)
    if key not in _IMPORTS_SEEN:
        _IMPORTS_SEEN[key] = frozenset(_parse_rpfc_imports(path))
    return set(_IMPORTS_SEEN[key])


def _parse_rpfc_imports(path: str) -> set[str]:
    """:func:`_rpfc_imports` read from the source at ``path`` (empty if unreadable)."""
    try:
        tree = ast.parse(Path(path).read_bytes())
    except (OSError, SyntaxError, ValueError):
        return set()
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] != "rpfc":
                continue
            base = _PACKAGE.joinpath(*parts[1:])  # resolved by path: no import, same set always
            for origin in (base.with_suffix(".py"), base / "__init__.py"):
                if origin.is_file():
                    found.add(str(origin))
    return found


def _stamp_helpers(dispatcher: Any, fn: Callable[..., Any]) -> Any:
    """Make the kernel's on-disk cache depend on its inlined helpers too.

    numba keys a cached kernel on the kernel's own source file (its time stamp and size)
    and bytecode, not on the helpers inlined into it from other modules: after a change
    to a helper alone the cache would silently return the old machine code. The index's
    source stamp is extended with a digest of the helpers' source files, so such a change
    recompiles. (numba's private cache attributes; left as numba made it if they move.)
    """
    try:
        cache_file = dispatcher._cache._cache_file
        stamp = cache_file._source_stamp
    except AttributeError:  # pragma: no cover - another numba version's layout
        return dispatcher
    cache_file._source_stamp = (stamp, _helper_sources(fn))
    return dispatcher

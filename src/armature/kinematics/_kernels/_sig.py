"""Argument types and compile options shared by every kernel, and their compile on first use."""

import contextlib
import functools
import os
import threading
from collections.abc import Callable, Iterator
from typing import Any

from numba import float64, int64, njit, types

__all__ = [
    "F1_T",
    "F2_T",
    "F3_T",
    "I1_T",
    "MODEL_T",
    "OPTS",
    "Q_T",
    "QQ_T",
    "beside",
    "cached",
    "compiling",
    "entry",
    "spawn",
    "Extern",
    "extern_by",
    "lazy",
    "nested",
    "notice",
    "ready",
]

# inputs are typed read-only so that the Robot's frozen arrays (and a caller's read-only q)
# pass without copies; writable arrays convert implicitly
MODEL_T = types.Array(float64, 1, "C", readonly=True)  # a packed chain
Q_T = types.Array(float64, 1, "A", readonly=True)
QQ_T = types.Array(float64, 2, "A", readonly=True)
I1_T = types.Array(int64, 1, "C", readonly=True)
F1_T = types.Array(float64, 1, "C", readonly=True)
F2_T = types.Array(float64, 2, "C", readonly=True)
F3_T = types.Array(float64, 3, "C", readonly=True)

# IEEE semantics (no fastmath): single and batch results are compared bit for bit
OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}

# Helpers (sincos, the frame algebra, the IK subproblems) are compiled once per signature and
# inlined by LLVM (``forceinline``: its alwaysinline attribute), not by numba: numba's own
# inlining (``inline="always"``) copies and retypes a helper's IR at every call site, and
# that was most of a cold start (the Jacobian kernel: 4.6 s of inlining and 7 s typing and
# lowering the copies, against 1 s in LLVM). The machine code is the same: LLVM inlines
# before it vectorises or allocates registers. Not cached (only the kernels that inline them
# are). Helpers that take arrays stay inlined by numba (``inline="always"``): a call with an
# array argument adds reference counting.
INLINE = {"forceinline": True, "boundscheck": False, "error_model": "numpy"}


def helper(fn: Callable[..., Any]) -> Any:
    """``fn`` as a helper: typed and lowered once per signature, inlined by LLVM.

    A helper compiled as an ``njit`` dispatcher is also optimised and turned into machine
    code on its own (with a CPython wrapper), and so is every helper above it, each time
    with all the helpers it inlines: the lane code of the closed form went through LLVM's
    full pipeline once per level of its helper tree. Here a call from a kernel compiles
    ``fn`` as numba compiles its own Python-written builtins (no wrappers, no machine code)
    and links its IR, unoptimised, into the caller: LLVM optimises it once, in the entry
    kernel (the closed form's block solver: 6.2-6.8 s -> 4.4-5.2 s to compile). Called
    from Python (tests), ``fn`` runs as an ordinary ``njit`` function.
    """
    return _Helper(fn)


def _helper_class() -> Any:
    from numba.core.extending import _Intrinsic

    class _Helper(_Intrinsic):  # type: ignore[misc]
        def __init__(self, fn: Callable[..., Any]) -> None:
            import inspect

            self._fn = fn
            self._py = njit(**INLINE)(fn)  # calls from Python
            self._cres: dict[tuple[Any, ...], Any] = {}
            n = len(inspect.signature(fn).parameters)
            super().__init__(fn.__name__, _typer(n, self._typing))
            self._register()

        def __call__(self, *args: Any) -> Any:
            return self._py(*args)

        def __repr__(self) -> str:
            return f"<helper {self._fn.__module__}.{self._fn.__qualname__}>"

        def _typing(self, tys: tuple[Any, ...]) -> Any:
            cres = self._cres.get(tys)
            if cres is None:
                cres = self._cres[tys] = _compile_helper(self._fn, tys)
            lib = cres.library

            def codegen(context: Any, builder: Any, sig: Any, argv: Any) -> Any:
                # not add_linking_library: that would first finalise (optimise, generate
                # machine code for) the helper's library on its own
                context.active_code_library._linking_libraries.append(lib)
                return context.call_internal(builder, cres.fndesc, sig, argv)

            return cres.signature, codegen

    return _Helper


def _compile_helper(fn: Callable[..., Any], tys: tuple[Any, ...]) -> Any:
    """``fn`` typed and lowered for ``tys``; its library is never finalised on its own.

    Its module for linking is its IR (after numba's per-function passes) with the IR of
    the helpers it calls, exported functions made ``linkonce_odr`` as numba makes them for
    a finalised library (numba internals, checked with numba 0.60-0.68).
    """
    import llvmlite.binding as ll
    from numba.core import compiler
    from numba.core.registry import cpu_target

    flags = compiler.Flags()
    flags.nrt = True
    flags.no_compile = True
    flags.no_cpython_wrapper = True
    flags.no_cfunc_wrapper = True
    flags.forceinline = True
    flags.boundscheck = False
    flags.error_model = "numpy"
    tctx = cpu_target.target_context
    lib = tctx.codegen().create_library(fn.__qualname__)
    cres = compiler.compile_internal(cpu_target.typing_context, tctx, lib, fn, tys, None, flags, {})

    def for_linking() -> Any:
        if lib._shared_module is None:
            mod = lib._final_module.clone()
            for child in lib._linking_libraries:
                mod.link_in(child._get_module_for_linking(), preserve=True)
            for f in mod.functions:
                if not f.is_declaration and f.linkage == ll.Linkage.external:
                    f.linkage = "linkonce_odr"
            lib._shared_module = mod
        return lib._shared_module

    lib._get_module_for_linking = for_linking
    return cres


_Helper = _helper_class()

# the one signature of each entry-point kernel, compiled by ready() on first use
_SIGNATURES: dict[int, Any] = {}


def lazy(
    sig: Any, *, calls: tuple[Any, ...] = (), **options: Any
) -> Callable[[Callable[..., Any]], Any]:
    """``njit(sig, **OPTS, **options)``, but compiled (or loaded from the cache) on first use.

    An entry point typed in its decorator compiles when its module is imported: importing
    the FK kernels then compiled every batch and tree kernel too (a minute on a cold cache
    for the first FK). Here the signature is kept and :func:`ready` compiles it, exactly
    once, when a caller first asks for the kernel; a kernel no call needs never compiles.

    ``calls``: the :class:`Extern` kernels it calls; :func:`ready` makes them ready (and
    their symbols known) before this one compiles or loads.
    """

    def wrap(fn: Callable[..., Any]) -> Any:
        d = njit(**{**OPTS, **options})(fn)
        _SIGNATURES[id(d)] = sig
        if calls:
            _CALLS[id(d)] = tuple(calls)
            # a direct call from Python compiles (or loads cached code) without ready():
            # its callees' symbols must be known first, or LLVM aborts the process
            compile_for_args = d._compile_for_args

            def _compile_for_args(*args: Any, **kws: Any) -> Any:
                for ext in calls:
                    ext.register()
                return compile_for_args(*args, **kws)

            d._compile_for_args = _compile_for_args
        return d

    return wrap


def nested(sig: Any, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``njit(**OPTS, **options)`` for a function other kernels call, compiled for ``sig`` only.

    numba compiles a called dispatcher anew for every distinct set of argument types, each
    time through the whole pipeline (typing, lowering, LLVM, machine code, the disk cache):
    ``jac_into`` was compiled once for the Jacobian's read-only ``q`` and once more for the
    numeric solver's writable scratch ``q``, ``fk_into`` likewise, and the pose error once
    for a read-only mask and once for a writable one (about 5 s of a cold start). Here the
    first call, from a kernel being compiled or from Python, compiles ``sig`` (or loads it
    from numba's cache) through :func:`ready`, and the dispatcher is then frozen: every
    caller's arguments convert to ``sig`` (a C-contiguous array to layout ``A``, writable
    to read-only; no copy, and inlined by LLVM into the caller as before). A caller whose
    types do not convert fails to compile, loudly.
    """

    def wrap(fn: Callable[..., Any]) -> Any:
        d = njit(**{**OPTS, **options})(fn)
        _SIGNATURES[id(d)] = sig
        get_call_template = d.get_call_template

        def _get_call_template(args: Any, kws: Any) -> Any:
            ready(d)  # before numba picks (or compiles) an overload for ``args``
            return get_call_template(args, kws)

        d.get_call_template = _get_call_template
        compile_for_args = d._compile_for_args

        def _compile_for_args(*args: Any, **kws: Any) -> Any:
            ready(d)
            return compile_for_args(*args, **kws)

        d._compile_for_args = _compile_for_args
        return d

    return wrap


_CALLS: dict[int, tuple[Any, ...]] = {}  # a kernel's Extern callees, by id of the kernel
_SYMBOLS: dict[str, int] = {}  # extern symbols registered in this process: their addresses


class Extern:
    """A :func:`lazy` kernel called from other kernels by a fixed symbol, not compiled in.

    A kernel that calls another one (a dispatcher) links the callee's whole LLVM module
    into its own and optimises and generates machine code for all of it again: every entry
    point of the closed form paid once more for the lane solver it calls (1-2 s each on a
    cold cache). A call through :meth:`call` (an intrinsic) instead calls ``kernel``'s
    compiled code through the external ``symbol`` (numba's native calling convention, the
    signature of ``kernel``), which this process maps to the callee's address
    (``llvmlite.binding.add_symbol``) before any caller compiles or loads. The symbol is
    the same in every process, so a caller's cached machine code stays valid; armature's
    cache keys (:mod:`armature._jit_cache`) drop a caller whose callee's module changed.
    A caller names its Externs in its :func:`lazy` ``calls``; the intrinsics must be
    module globals of the caller, not closure cells (numba's cache keys pickle those).
    """

    def __init__(self, kernel: Any, symbol: str) -> None:
        from numba.core import sigutils

        self.kernel = kernel
        self.symbol = symbol
        args, restype = sigutils.normalize_signature(_SIGNATURES[id(kernel)])
        self.args = tuple(args)
        self.sig = restype(*args)

    def codegen(self, context: Any, builder: Any, argv: Any) -> Any:
        """The call, in a caller's code (its arguments already cast to the signature)."""
        from numba.core import cgutils

        conv = context.call_conv
        fnty = conv.get_function_type(self.sig.return_type, self.sig.args)
        fn = cgutils.get_or_insert_function(builder.module, fnty, self.symbol)
        status, res = conv.call_function(builder, fn, self.sig.return_type, self.sig.args, argv)
        with cgutils.if_unlikely(builder, status.is_error):
            conv.return_status_propagate(builder, status)
        return res

    def register(self) -> None:
        """The kernel ready, and the symbol mapped to its compiled code in this process."""
        if self.symbol in _SYMBOLS:
            return
        import llvmlite.binding as ll

        with _locks():
            ready(self.kernel)
            cres = self.kernel.overloads[self.args]
            addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
            ll.add_symbol(self.symbol, addr)
            _SYMBOLS[self.symbol] = addr

    @functools.cached_property
    def call(self) -> Any:
        """The intrinsic ``call(*args)`` that calls the kernel from compiled code."""
        from numba.extending import intrinsic

        def typing(tys: tuple[Any, ...]) -> Any:
            self.register()  # a caller compiles now: the callee must be known
            return self.sig, lambda context, builder, sig, argv: self.codegen(
                context, builder, argv
            )

        return intrinsic(_typer(len(self.args), typing))


def extern_by(table: dict[int, Extern]) -> Any:
    """The intrinsic ``call(key, *args)``: the Extern ``table[key]``, ``key`` a constant.

    ``key`` must be a compile-time constant of the caller (a global, or a closure cell of
    a per-key kernel): only that Extern is called, registered or needed.
    """
    from numba.core import types
    from numba.extending import intrinsic

    (n,) = {len(e.args) for e in table.values()}

    def typing(tys: tuple[Any, ...]) -> Any:
        key = tys[0]
        if not isinstance(key, types.IntegerLiteral) or key.literal_value not in table:
            return None
        ext = table[key.literal_value]
        ext.register()

        def codegen(context: Any, builder: Any, sig: Any, argv: Any) -> Any:
            return ext.codegen(context, builder, argv[1:])

        return ext.sig.return_type(key, *ext.sig.args), codegen

    return intrinsic(prefer_literal=True)(_typer(n + 1, typing))


def _typer(n: int, typing: Callable[[tuple[Any, ...]], Any]) -> Any:
    """An intrinsic's typer of ``n`` arguments (numba folds no star arguments into one)."""
    names = ", ".join(f"a{i}" for i in range(n))
    ns: dict[str, Any] = {"typing": typing}
    exec(f"def typer(typingctx, {names}):\n    return typing(({names},))\n", ns)  # noqa: S102
    return ns["typer"]


_READY: set[int] = set()


def ready(kernel: Any) -> Any:
    """The kernel compiled (or loaded from the cache) for its one signature, then frozen.

    Returns the dispatcher; calls with other argument types convert to that signature or
    fail, as for a kernel typed in its decorator. While it compiles, other processes that
    ask for the same kernel wait for it and then load it from the cache (see
    :func:`compiling`), and a compile that lasts says so once on stderr.
    """
    if id(kernel) not in _READY:
        for ext in _CALLS.get(id(kernel), ()):  # before this kernel compiles or loads
            ext.register()
        # one thread of this process at a time (numba compiles one at a time anyway), and
        # checked again inside: a second thread must not compile a frozen kernel
        with _locks(), compiling(kernel):
            if id(kernel) not in _READY:
                kernel.compile(_SIGNATURES[id(kernel)])
                kernel.disable_compile()
                _READY.add(id(kernel))
    return kernel


_THREADS = threading.RLock()


@contextlib.contextmanager
def _locks() -> Iterator[None]:
    """The compiler lock of numba, then :data:`_THREADS`: always in this order.

    :func:`ready` also runs inside a compile that holds numba's lock (a :func:`nested`
    function or an :class:`Extern` met while typing a caller): a thread that took
    ``_THREADS`` first and then waited for numba's lock would deadlock with it.
    """
    from numba.core.compiler_lock import global_compiler_lock

    with global_compiler_lock, _THREADS:
        yield


# what a kernel module compiles, in the words of the notice
_WHAT = {
    "armature.kinematics": "forward kinematics and Jacobian",
    "armature.ik._kernels": "numeric IK",
    "armature.ik._cf_kernels": "closed-form IK",
    "armature.ik._lanes": "closed-form IK",
    "armature.collision": "collision checking and planning",
}
NOTICE_AFTER = 2.0  # [s] a compile still running then is announced on stderr
_noticed = False


def _notice(what: str) -> None:
    """Say that kernels compile, once per process.

    Not from a second process of the same program (the control loop, a helper) within
    :data:`_NOTICE_QUIET` of the first notice.
    """
    global _noticed
    if _noticed:
        return
    _noticed = True
    import sys
    import time

    mark = _notice_mark()
    try:
        if mark is not None and time.time() - os.path.getmtime(mark) < _NOTICE_QUIET:
            return
    except OSError:
        pass
    print(
        f"armature: compiling the {what} kernels for this machine (numba; once per machine "
        "and armature version, cached afterwards; `armature warmup` does it ahead)...",
        file=sys.stderr,
        flush=True,
    )
    try:
        if mark is not None:
            with open(mark, "w"):
                pass
    except OSError:
        pass


_NOTICE_QUIET = 600.0  # [s] after a notice, other processes compiling stay quiet


def notice(what: str) -> None:
    """Say now, once per process, that the ``what`` kernels compile (see :class:`compiling`).

    For a program that knows before its first kernel that it will compile for a while (the
    demo on a cold cache, whose control and trajectory kernels compile at import, outside
    any :func:`ready`).
    """
    _notice(what)


def _notice_mark() -> str | None:
    """The file whose age says a notice was just shown: numba's cache root, else ours."""
    from numba.core import config

    root = config.CACHE_DIR or os.path.join(os.path.dirname(__file__), "__pycache__")
    return os.path.join(root, "armature-compile-notice") if os.path.isdir(root) else None


class compiling:  # noqa: N801 - a context manager read as a verb
    """Around the compile of ``kernel``: an inter-process lock and the once-only notice.

    The lock (an ``flock`` beside the kernel in numba's cache folder) makes a second
    process that needs the same kernel at the same time (``armature warmup``'s helper, a
    pytest-xdist worker, the control loop) wait and then load the first one's result from
    the cache instead of compiling it again on the same cores. A kernel loaded from the
    cache holds it for microseconds. The notice is a timer: nothing is printed when the
    kernel is loaded, or compiles in less than :data:`NOTICE_AFTER`.
    """

    def __init__(self, kernel: Any) -> None:
        self.kernel = kernel
        self._fd: int | None = None
        self._token: object | None = None

    def __enter__(self) -> "compiling":
        mod = getattr(getattr(self.kernel, "py_func", None), "__module__", "") or ""
        what = next((w for m, w in _WHAT.items() if mod.startswith(m)), "armature")
        if not _noticed:
            self._token = _watch().enter(what)
        self._fd = _lock(self.kernel)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._token is not None:
            _watch().leave(self._token)
        if self._fd is not None:
            os.close(self._fd)  # closing the file releases the flock


class _Watch:
    """One thread per process that tells a compile lasting :data:`NOTICE_AFTER` [s].

    Not a timer per :class:`compiling`: a cached start readies some 25 kernels, and each
    thread's start waits for the new thread to run (1-1.5 ms apiece on a loaded core, on a
    cached demo's critical path). The thread starts with the first compile or load and
    then sleeps on its condition while nothing is open or the notice has been given.
    """

    def __init__(self) -> None:
        self._cv = threading.Condition()
        self._open: dict[object, tuple[float, str]] = {}  # token -> (start [s], what)
        self._thread: threading.Thread | None = None

    def enter(self, what: str) -> object:
        """Mark a compile (or a load) of the ``what`` kernels as started; returns its token."""
        import time

        token = object()
        with self._cv:
            self._open[token] = (time.monotonic(), what)
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(
                    target=self._run, name="armature-compile-notice", daemon=True
                )
                self._thread.start()
            self._cv.notify()
        return token

    def leave(self, token: object) -> None:
        """Mark the compile of ``token`` as finished."""
        with self._cv:
            self._open.pop(token, None)

    def _run(self) -> None:
        import time

        with self._cv:
            while True:
                if _noticed or not self._open:
                    self._cv.wait()
                    continue
                start, what = min(self._open.values())
                left = start + NOTICE_AFTER - time.monotonic()
                if left > 0:
                    self._cv.wait(left)
                else:
                    _notice(what)


_WATCHER: list[_Watch] = []


def _watch() -> _Watch:
    """This process's :class:`_Watch` (a fresh one in a forked child: threads do not fork)."""
    if not _WATCHER:
        _WATCHER.append(_Watch())
        if hasattr(os, "register_at_fork"):
            os.register_at_fork(after_in_child=lambda: _WATCHER.__setitem__(0, _Watch()))
    return _WATCHER[0]


def _lock(kernel: Any) -> int | None:
    """An exclusive ``flock`` on the kernel's lock file (None where none can be had)."""
    try:
        import fcntl

        cache = kernel._cache
        folder = cache._cache_path
        fn = kernel.py_func
        # a closure per family (armature.ik._cf_kernels) shares its qualname: add the family
        cells = [c.cell_contents for c in fn.__closure__ or () if type(c.cell_contents) is int]
        tag = "".join(f"-{c}" for c in cells)
        name = f"{fn.__module__}.{fn.__qualname__}{tag}.armature-lock"
        os.makedirs(folder, exist_ok=True)
        fd = os.open(os.path.join(folder, name), os.O_RDWR | os.O_CREAT, 0o644)
    except (ImportError, AttributeError, OSError):  # no fcntl, no cache, numba moved
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError:
        os.close(fd)
        return None
    return fd


# a helper process's program: ready the kernels named (module, then attribute names)
_BESIDE = (
    "import importlib, sys\n"
    "from armature.kinematics._kernels._sig import ready\n"
    "mod = importlib.import_module(sys.argv[1])\n"
    "for name in sys.argv[2:]:\n"
    "    ready(getattr(mod, name))\n"
)
_beside: set[tuple[str, ...]] = set()


def beside(module: str, *names: str) -> bool:
    """Compile the :func:`lazy` kernels ``module.names`` in a helper process, now.

    For a first call on a cold cache that knows what comes next (the first FK: the
    Jacobian), on the second core while this process compiles its own kernel; when this
    process then asks for one of them it waits for the helper's compile on the kernel's
    lock and loads it from the cache (:class:`compiling`). Once per process and set of
    names; never with one CPU, inside a helper, with ``ARMATURE_JIT_BACKGROUND=0``, while
    another of armature's compile helpers (:mod:`armature.ik._warmup`) was started by this
    process (a third process on two cores slowed both others), or when the machine's load
    leaves no core free (:func:`_busy`). Returns whether a helper started. A helper
    outlives a short program and leaves its kernels cached.
    """
    import sys

    key = (module, *names)
    warmup = sys.modules.get("armature.ik._warmup")
    if (
        key in _beside
        or os.environ.get("ARMATURE_JIT_BACKGROUND", "1") == "0"
        or (os.cpu_count() or 1) < 2
        or (warmup is not None and getattr(warmup, "_started", None))
        or _busy()
    ):
        return False
    _beside.add(key)
    return spawn(["-c", _BESIDE, module, *names])


def spawn(args: list[str]) -> bool:
    """Start ``python *args`` as a silent compile helper; whether it started.

    The same interpreter, with this armature first on its path and
    ``ARMATURE_JIT_BACKGROUND=0`` (no helper of a helper); it outlives a short program.
    """
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[3])  # the folder that holds ``armature``
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    env["ARMATURE_JIT_BACKGROUND"] = "0"
    try:
        subprocess.Popen(  # noqa: S603 - our own program, our own interpreter
            [sys.executable, *args],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:  # no interpreter to start: this process compiles them when asked
        return False
    return True


def _busy() -> bool:
    """Whether no CPU is free for a helper: the 1-minute load leaves less than half of one.

    A helper compiles beside this process only on a core nothing else wants: on a busy
    machine it only adds its start-up (numba's import) to the work the cores share
    (measured at load 6 on two cores: the first URDF FK + Jacobian 12.6 s alone, 15.3 s
    with the helper).
    """
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # pragma: no cover - not Unix
        return False
    return load > (os.cpu_count() or 1) - 0.5


def entry(kernel: Any) -> Any:
    """The compiled entry point of a :func:`lazy` kernel: no type dispatch (~0.1 µs less)."""
    from numba.core import sigutils

    ready(kernel)
    args, _ = sigutils.normalize_signature(_SIGNATURES[id(kernel)])
    try:
        return kernel.overloads[tuple(args)].entry_point
    except (AttributeError, KeyError):  # pragma: no cover - numba internals moved
        return kernel


def cached(kernel: Any) -> bool:
    """Whether a :func:`lazy` kernel is compiled here or in numba's on-disk cache (an index)."""
    if id(kernel) in _READY:
        return True
    try:
        return os.path.exists(kernel._cache._cache_file._index_path)
    except AttributeError:  # pragma: no cover - numba internals moved: assume it is
        return True

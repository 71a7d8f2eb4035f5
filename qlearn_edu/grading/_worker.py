"""The sandbox worker: the only code that ever runs next to a student's file.

Each job is one fresh process: ``python -I -S -B _worker.py LIB`` inside the OS sandbox (see
:mod:`.isolation`; ``LIB`` is the folder that holds NumPy, so ``qlearn_edu`` is not on its
``sys.path`` and, under bubblewrap, not even in its file system). This module is also imported by
the trusted parent for the wire format (:func:`encode`, :func:`decode`, :func:`frame`), so it
must stay free of package imports.

The protocol, on private copies of stdin and stdout (the student's prints go to stderr's pipe):

1. the worker imports NumPy and says ``ready``;
2. the parent sends the job (the source text and the limits), the worker sets resource limits,
   runs the static scan on the source (``_scan.py``, under a CPU limit of its own; with findings
   it says ``static`` and stops, so none of the file runs and the grader never parses it),
   installs an audit hook (PEP 578) that ends the process with :data:`VIOLATION_EXIT` if the code
   opens a file outside the standard library and NumPy, imports a forbidden module, starts a
   process or thread, sends a signal or loads a C library, then runs the file as a module;
3. the parent sends one case at a time (the next only after the previous result came back), and
   the worker answers each with plain data (JSON plus base64 arrays of three dtypes, no pickle).

The interpreter-level checks are a second layer, which a determined student can get around
(``typing.sys``, frames, unaudited system calls); the barrier is the OS sandbox around the process.
The parent trusts nothing the worker says beyond "these are the outputs of the student's function",
and since the student's code can write frames of its own, it reads every frame as hostile: its
size, its number of values and containers are bounded before it is parsed (:func:`parse_frame`),
and every array's rank, extents and size before anything is computed from them (:func:`decode`).
"""

from __future__ import annotations

import base64
import json
import math
import os
import struct
import sys

__all__ = ["VIOLATION_EXIT", "decode", "encode", "frame", "parse_frame", "read_frames"]

VIOLATION_EXIT = 86
FATAL_EXIT = 87  # sys.exit / KeyboardInterrupt raised by student code
_DTYPES = {"f8": "<f8", "i8": "<i8", "b1": "|b1"}
_ITEMSIZE = {"f8": 8, "i8": 8, "b1": 1}
_MAX_DEPTH = 8
_MAX_ITEMS = 1_000_000  # entries of one array, items of one list
_MAX_RANK = 32  # dimensions of one array (NumPy allows 64)
# Bounds on one frame from the child, checked on the raw bytes before it is parsed. The largest
# reply of the package's reference solutions is 161 kB with 371 containers and 423 commas
# (measured over the public and two hidden seeds); these leave room for unusual correct answers.
REPLY_CAP = 4 * 2**20  # bytes of one frame: one case's reply
MAX_CONTAINERS = 20_000  # "[" and "{" bytes: an upper bound on lists and objects (so on depth)
MAX_VALUES = 200_000  # "," bytes plus containers: an upper bound on values
_MAX_NUMBER = 40  # characters of one JSON number where Python does not bound int() itself
# Grader-defined error types a reply may carry instead of outputs: the grader's own words.
BAD_REPLY = "BadReply"  # the parent could not read the reply (malformed, too large, too deep)
TOO_LARGE = "ReplyTooLarge"  # the worker refused to send a reply larger than REPLY_CAP
SCAN_CPU = 2.0  # CPU seconds the static scan of one file may take in its job (the kernel stops it)
GENERATOR_SET = "GeneratorSet"  # a replayed case's generator changed in a way no draw changes it
MAX_FINDINGS = 20  # findings of the static scan sent back (the report lists five)


# ---------------------------------------------------------------------------------------------
# Wire format (shared with the parent): JSON with tagged arrays; no pickle anywhere
# ---------------------------------------------------------------------------------------------


def encode(x, _depth=0):
    """A JSON-able form of ``x``: numbers, bools, None, strings, lists, dicts and numeric arrays.

    Arrays become ``{"__nd__": [kind, shape, base64]}`` with kind f8/i8/b1; anything else that is
    not plain data becomes ``{"__obj__": type name, "repr": short repr}`` so the parent can say
    what it got.
    """
    import numpy as np

    if _depth > _MAX_DEPTH:
        return {"__obj__": "nested too deeply", "repr": ""}
    if x is None or isinstance(x, bool | str):
        return x if not isinstance(x, str) else x[:10_000]
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        v = int(x)
        return v if abs(v) < 2**62 else float(v)
    if isinstance(x, float | np.floating):
        return _float(float(x))
    if isinstance(x, np.ndarray):
        # The base class's own view: a subclass may override shape, size, dtype or astype.
        x = np.ndarray.view(x, np.ndarray)
        if x.size > _MAX_ITEMS:
            return {"__obj__": "ndarray", "repr": f"array of {x.size} entries (too large)"}
        kind = x.dtype.kind
        if kind == "b":
            key, arr = "b1", x.astype(bool)
        elif kind in "iu":
            key, arr = "i8", x.astype(np.int64)
        elif kind == "f":
            key, arr = "f8", x.astype(np.float64)
        else:
            return {"__obj__": f"ndarray of dtype {x.dtype}", "repr": _repr(x)}
        data = base64.b64encode(np.ascontiguousarray(arr, dtype=_DTYPES[key]).tobytes()).decode()
        return {"__nd__": [key, list(arr.shape), data]}
    if isinstance(x, list | tuple):
        if len(x) > _MAX_ITEMS:
            return {"__obj__": type(x).__name__, "repr": f"{len(x)} items (too many)"}
        return {"__seq__": type(x).__name__, "items": [encode(v, _depth + 1) for v in x]}
    if isinstance(x, dict) and all(isinstance(k, str) for k in x) and len(x) < 10_000:
        return {"__map__": {k: encode(v, _depth + 1) for k, v in x.items()}}
    return {"__obj__": _type_name(x), "repr": _repr(x)}


def _float(v):
    if math.isfinite(v):
        return v
    return {"__float__": "nan" if v != v else ("inf" if v > 0 else "-inf")}


def _type_name(x):
    try:
        return str(type(x).__name__)[:80]
    except Exception:
        return "object"


def _repr(x):
    try:
        text = repr(x)
    except Exception:
        return "<unprintable>"
    text = str(text) if isinstance(text, str) else "<unprintable>"
    return text if len(text) <= 200 else text[:197] + "..."


class Opaque:
    """A value the child could not send as plain data (the parent shows ``kind`` and ``text``)."""

    def __init__(self, kind, text):
        self.kind = str(kind)[:80]
        self.text = str(text)[:200]

    def __repr__(self):
        return f"<{self.kind}: {self.text}>" if self.text else f"<{self.kind}>"


_SCALARS = frozenset({int, float, str, bool, type(None)})  # decoded as they are (JSON's own types)


def _array_shape(shape):
    """``shape`` checked before anything is computed from it: a list of at most ``_MAX_RANK``
    non-negative ints whose product (built up one extent at a time) stays within ``_MAX_ITEMS``."""
    if not isinstance(shape, list) or len(shape) > _MAX_RANK:
        raise ValueError("malformed array shape")
    size = 1
    for n in shape:
        if type(n) is not int or not 0 <= n <= _MAX_ITEMS:
            raise ValueError("malformed array shape")
        size *= n
        if size > _MAX_ITEMS:
            raise ValueError("array too large")
    return size


def decode(x, _depth=0):
    """Inverse of :func:`encode`, strict: anything malformed raises ``ValueError``.

    Tuples come back as tuples, lists as lists, opaque objects as :class:`Opaque`. An array's
    rank, extents and size, and its data's length, are checked before the data is decoded; the
    work is linear in the size of ``x``.
    """
    import numpy as np

    if _depth > _MAX_DEPTH + 2:
        raise ValueError("nested too deeply")
    if x is None or isinstance(x, bool | int | float | str):
        return x
    if isinstance(x, list):  # only the parent's own inputs use bare lists
        if len(x) > _MAX_ITEMS:
            raise ValueError("too many items")
        return [v if type(v) in _SCALARS else decode(v, _depth + 1) for v in x]
    if not isinstance(x, dict) or len(x) not in (1, 2):
        raise ValueError("malformed value")
    if "__nd__" in x:
        spec = x["__nd__"]
        if not isinstance(spec, list) or len(spec) != 3 or spec[0] not in _DTYPES:
            raise ValueError("malformed array")
        key, shape, data = spec
        size = _array_shape(shape)
        if not isinstance(data, str) or len(data) != 4 * ((size * _ITEMSIZE[key] + 2) // 3):
            raise ValueError("array data does not match its shape")
        arr = np.frombuffer(base64.b64decode(data, validate=True), dtype=_DTYPES[key])
        if arr.size != size:
            raise ValueError("array data does not match its shape")
        return arr.reshape(shape).copy()
    if "__float__" in x:
        kind = x["__float__"]
        if kind not in ("nan", "inf", "-inf"):
            raise ValueError("malformed float")
        return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}[kind]
    if "__seq__" in x:
        items = x.get("items")
        if not isinstance(items, list) or len(items) > _MAX_ITEMS:
            raise ValueError("malformed sequence")
        items = [v if type(v) in _SCALARS else decode(v, _depth + 1) for v in items]
        return tuple(items) if x["__seq__"] == "tuple" else items
    if "__map__" in x:
        entries = x["__map__"]
        if not isinstance(entries, dict):
            raise ValueError("malformed mapping")
        return {str(k): decode(v, _depth + 1) for k, v in entries.items()}
    if "__obj__" in x:
        kind, text = x["__obj__"], x.get("repr", "")
        if not isinstance(kind, str) or not isinstance(text, str):
            raise ValueError("malformed object")
        return Opaque(kind, text)
    raise ValueError("malformed value")


def frame(message):
    """A length-prefixed JSON frame (the child's result channel)."""
    body = json.dumps(message, allow_nan=False).encode()
    return struct.pack(">I", len(body)) + body


def _bounded_number(kind):
    def parse(text):
        if len(text) > _MAX_NUMBER:
            raise ValueError("number too long")
        return kind(text)

    return parse


def _no_constant(name):
    raise ValueError(f"{name} is not a value of the wire format")


_DECODER = []


def parse_frame(body, cap=REPLY_CAP):
    """The message in one frame's body, parsed under bounds checked first on the raw bytes.

    At most ``cap`` bytes, ``MAX_CONTAINERS`` opening brackets and ``MAX_VALUES`` values (commas
    and brackets overcount them, so string contents can only make the check stricter), and no
    integer whose conversion is quadratic (Python 3.11 and 3.10.7+ refuse more than 4300 digits
    themselves; elsewhere numbers are limited to ``_MAX_NUMBER`` characters, at the cost of a
    call per number): parsing is then linear, tens of milliseconds for a full frame. Anything
    malformed raises ``ValueError``; a caller must treat *any* exception (a ``RecursionError``
    from deep nesting, a ``MemoryError``) the same way.
    """
    if len(body) > cap:
        raise ValueError("frame too large")
    containers = body.count(b"[") + body.count(b"{")
    if containers > MAX_CONTAINERS or containers + body.count(b",") > MAX_VALUES:
        raise ValueError("frame holds too many values")
    if not _DECODER:  # built once: json.loads with options builds a decoder on every call
        limited = 0 < getattr(sys, "get_int_max_str_digits", lambda: 0)() <= 10_000
        _DECODER.append(
            json.JSONDecoder(parse_int=None if limited else _bounded_number(int), parse_constant=_no_constant)
        )
    msg = _DECODER[0].decode(body.decode("utf-8") if isinstance(body, bytes | bytearray) else body)
    if not isinstance(msg, dict):
        raise ValueError("a frame holds a JSON object")
    return msg


def read_frames(data):
    """Parse frames from bytes; a truncated or malformed tail is dropped (returned as False)."""
    out, i, clean = [], 0, True
    while i + 4 <= len(data):
        (n,) = struct.unpack(">I", data[i : i + 4])
        if i + 4 + n > len(data):
            clean = False
            break
        try:
            msg = parse_frame(data[i + 4 : i + 4 + n])
        except Exception:
            clean = False
            break
        out.append(msg)
        i += 4 + n
    if i != len(data):
        clean = False
    return out, clean


# ---------------------------------------------------------------------------------------------
# The child: limits, audit hook, running the cases
# ---------------------------------------------------------------------------------------------

# Top-level modules a submission may import. Anything else is refused with an ImportError; the
# modules below are refused as a violation (they reach outside the process or into the grader).
ALLOWED_IMPORTS = frozenset(
    """numpy math cmath random typing __future__ collections itertools functools dataclasses
    numbers operator heapq bisect statistics copy abc enum warnings fractions decimal string
    textwrap array""".split()
)
FORBIDDEN_IMPORTS = frozenset(
    """qlearn_edu gymnasium subprocess _posixsubprocess multiprocessing _multiprocessing socket
    _socket ssl ctypes _ctypes mmap pty fcntl resource signal _signal threading _thread gc
    importlib pickle _pickle marshal shutil tempfile pathlib glob io _io os posix sys builtins
    inspect code codeop runpy pdb faulthandler tracemalloc urllib http ftplib smtplib asyncio
    selectors select zipimport sysconfig site _posixshmem _xxsubinterpreters _interpreters
    _xxinterpchannels _interpchannels _interpqueues _testcapi _testinternalcapi _testbuffer
    _testmultiphase _testsinglephase _testimportmultiple _testclinic _xxtestfuzz _lsprof
    _tracemalloc _ctypes_test""".split()
)
_DENIED_EVENTS = frozenset(
    """sys._current_frames sys._current_exceptions os.system os.exec os.posix_spawn os.spawn os.fork os.forkpty os.kill os.killpg
    signal.pthread_kill subprocess.Popen _posixsubprocess.fork_exec os.remove os.rename os.rmdir
    os.mkdir os.chmod os.chown os.chflags os.link os.symlink os.truncate os.utime os.chdir
    os.putenv os.unsetenv os.setxattr os.removexattr shutil.rmtree shutil.move shutil.copyfile
    shutil.copytree shutil.chown gc.get_objects gc.get_referrers gc.get_referents resource.setrlimit
    resource.prlimit sys.addaudithook sys.settrace sys.setprofile _thread.start_new_thread
    mmap.__new__ socket.__new__ socket.connect socket.bind socket.getaddrinfo pty.spawn
    fcntl.fcntl fcntl.ioctl fcntl.flock fcntl.lockf os.startfile webbrowser.open
    sqlite3.connect ftplib.connect smtplib.connect urllib.Request""".split()
)


def _make_hook(read_prefixes, deny_prefixes, result_fd, realpath):
    """The audit hook, built with its policy as code constants so no student code can edit it.

    ``realpath`` comes from a private copy of ``posixpath``: patching ``posixpath.abspath`` (or
    anything else a student can reach) does not change what the hook sees.
    """
    src = f"""
def _hook(event, args, _exit=os._exit, _write=os.write, _frame=frame, _real=realpath,
          _str=str, _isinstance=isinstance, _int=int, _bytes=bytes, _fspath=os.fspath, _trust=trust,
          _type=type, _function=type(frame)):
    # Frames are refused with the exception the standard library expects when it asks for one
    # (namedtuple, TypeVar and enum then fall back): without a frame, code cannot read the
    # grader's cases or its locals, nor tell the runs of a case apart.
    if event == "sys._getframe" and not _trust[0]:
        raise ValueError("frames are not available to graded code")
    if event == "object.__getattr__" and not _trust[0] and len(args) > 1 and _str(args[1]) in FRAMES:
        raise AttributeError("frames and code objects are not available to graded code")
    READ = {tuple(read_prefixes)!r}
    OWN = {_own_code()!r}
    NOREAD = {tuple(deny_prefixes)!r}
    DENIED = {tuple(sorted(_DENIED_EVENTS))!r}
    FORBIDDEN = {tuple(sorted(FORBIDDEN_IMPORTS))!r}
    WRITE_FLAGS = {_WRITE_FLAGS}
    bad = None
    if event == "open":
        path, mode = args[0], args[1]
        if _isinstance(path, _int):
            return
        try:
            p = _real(_fspath(path))
            if _isinstance(p, _bytes):
                p = p.decode("utf-8", "replace")
        except Exception:
            p = "?"
        writing = mode is not None and any(c in _str(mode) for c in "wax+")
        flags = args[2] if len(args) > 2 else 0
        if _isinstance(flags, _int) and flags & WRITE_FLAGS:
            writing = True
        inside = any(p == r or p.startswith(r + "/") for r in READ)
        if any(p == r or p.startswith(r + "/") for r in NOREAD):
            inside = False
        if writing or not inside:
            bad = ("writes" if writing else "reads") + " a file"
    elif event in ("os.listdir", "os.scandir"):
        p = args[0]
        try:
            p = _real(_fspath(p)) if p is not None else "."
            if _isinstance(p, _bytes):
                p = p.decode("utf-8", "replace")
        except Exception:
            p = "?"
        if not any(p == r or p.startswith(r + "/") for r in READ):
            bad = "lists a folder"
    elif event == "import":
        top = _str(args[0]).split(".")[0]
        if top in FORBIDDEN:
            bad = "imports " + top
    elif event == "object.__setattr__" and len(args) > 1 and _str(args[1]) in ("__code__", "__globals__"):
        bad = "rewrites " + _str(args[1]) + " of a function"
    elif (  # namedtuple sets __new__.__defaults__ itself: refused only for the grader's functions
        event == "object.__setattr__" and len(args) > 1 and _str(args[1]) in ("__defaults__", "__kwdefaults__")
        and _type(args[0]) is _function and _str(args[0].__code__.co_filename).startswith(OWN)
    ):
        bad = "rewrites " + _str(args[1]) + " of a function the grader may run"
    elif event in DENIED or event.startswith(("ctypes.", "socket.", "subprocess.", "os.exec", "os.spawn")):
        bad = "calls " + event
    if bad is not None:
        try:
            _write({result_fd}, _frame({{"t": "violation", "what": bad}}))
        finally:
            _exit({VIOLATION_EXIT})


def _refuse(*args, _h=_hook, **kwargs):
    _h("_thread.start_new_thread", ())
"""
    trust = [False]  # set by the worker's own code while it reads a traceback (see _error)
    namespace = {"os": os, "frame": frame, "realpath": realpath, "trust": trust, "FRAMES": _FRAME_ATTRS}
    exec(compile(src, "<grader audit hook>", "exec"), namespace)
    return namespace.pop("_hook"), namespace.pop("_refuse"), trust


def _own_code():
    """Where the code lives whose functions' defaults the file may not rewrite: every file on
    disk (the worker, the standard library, NumPy: code the worker may run after the file, such
    as ``json.dumps``, whose ``cls=`` default would encode its replies) and the hook. What is
    left is code made at run time: the file's own and what ``namedtuple`` builds for it."""
    return ("/", "<grader audit hook>", __file__)


# Attributes whose reading fires "object.__getattr__" (Python 3.10+): the ways to a frame or code.
_FRAME_ATTRS = frozenset("tb_frame f_code gi_frame gi_code cr_frame cr_code ag_frame ag_code".split())


# os.open flags that create, truncate or write (O_RDONLY | O_CREAT is not a read).
_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND | getattr(os, "O_TMPFILE", 0)


def _private_realpath():
    """``os.path.realpath`` from a fresh, unreachable copy of ``posixpath``."""
    import posixpath

    namespace = {"__name__": "_grader_posixpath"}
    with open(posixpath.__file__, encoding="utf-8") as f:
        exec(compile(f.read(), posixpath.__file__, "exec"), namespace)
    return namespace["realpath"]


def _no_threads(refuse):
    """Python 3.11 raises no audit event for starting a thread: replace every way to start one
    (the sandbox's seccomp filter refuses the system call as well)."""
    import _thread
    import threading

    for mod, names in (
        (_thread, ("start_new_thread", "start_new", "start_joinable_thread")),
        (threading, ("_start_new_thread", "_start_joinable_thread")),
    ):
        for name in names:
            if hasattr(mod, name):
                setattr(mod, name, refuse)


class _RefusingFinder:
    """Meta-path finder that refuses imports outside the allowed list with a plain ImportError.

    It only sees modules not imported yet, and code can remove it: it gives a readable message
    for honest mistakes; the audit hook and, above all, the OS sandbox are the barriers.
    """

    def __init__(self, allowed):
        self.allowed = allowed

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.allowed:
            return None
        raise ImportError(
            f"module {name!r} is not available to exercises; use only numpy and "
            f"the standard library's math tools ({', '.join(sorted(self.allowed - {'numpy'}))})"
        )


def _fingerprint(modules, _vars=vars, _id=id, _getattr=getattr, _list=list, _dict=dict, _type=type):
    """ids of every attribute of some modules (and classes), and which are modules: a cheap
    check that nothing was monkeypatched. Builtins are bound at definition: a patched
    ``builtins.vars`` cannot hide a patch."""
    out = _dict()
    for mod in modules:
        name = _getattr(mod, "__name__", "?")
        for k, v in _list(_vars(mod).items()):
            out[(name, k)] = (_id(v), _type(v) is _MODULE)
    return out


def _tampered(before, modules, _fingerprint=_fingerprint, _set=set, _sorted=sorted, _str=str):
    after = _fingerprint(modules)
    # NumPy 2 imports some submodules on first use (np.typing, np.polynomial, np.fft...): a new
    # submodule of numpy's own is not a patch.
    lazy = {(m, k) for (m, k), (_, is_module) in after.items() if (m, k) not in before and is_module}
    lazy = {(m, k) for (m, k) in lazy if _str(m).startswith("numpy")}
    changed = _sorted({f"{m}.{k}" for (m, k) in (_set(before) ^ _set(after)) - lazy})
    changed += _sorted(f"{m}.{k}" for (m, k), v in before.items() if after.get((m, k), v) != v)
    return changed


def _set_limits(job):
    import resource

    def setlim(which, soft, hard=None):
        hard = soft if hard is None else hard
        try:
            resource.setrlimit(which, (soft, hard))
        except (ValueError, OSError):
            pass

    vm = 0
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    vm = int(line.split()[1]) * 1024
    except OSError:
        vm = 1 << 30
    # One memory budget: the address space beyond what the interpreter and NumPy map already,
    # less what the scratch tmpfs (the only writable file system) may hold.
    setlim(resource.RLIMIT_AS, vm + max(int(job["memory_mb"]) * 2**20 - int(job.get("scratch", 0)), 2**24))
    # The parent stops the job at `timeout` CPU seconds; the kernel's limits are the backstop
    # that holds even if the parent is slow (SIGXCPU, then SIGKILL a second later).
    cpu = math.ceil(float(job["timeout"])) + 1
    setlim(resource.RLIMIT_CPU, cpu, cpu + 1)
    setlim(resource.RLIMIT_FSIZE, 1 << 20)  # the scratch tmpfs is small anyway
    setlim(resource.RLIMIT_CORE, 0)
    setlim(resource.RLIMIT_NOFILE, 32)
    setlim(resource.RLIMIT_NPROC, 0)  # no effect for root; the seccomp filter refuses forks anyway
    setlim(resource.RLIMIT_MSGQUEUE, 0)  # no POSIX message queues (kernel memory)
    setlim(resource.RLIMIT_MEMLOCK, 0)


def _read_prefixes(np):
    """What the hook lets the code read: the standard library and NumPy, nothing installed."""
    import sysconfig

    stdlib = os.path.dirname(os.path.realpath(os.__file__))
    numpy_dir = os.path.dirname(os.path.realpath(np.__file__))
    read = [stdlib, numpy_dir, os.path.realpath(numpy_dir + ".libs"), os.devnull]
    read += [os.path.realpath(p) for p in sys.path if p.endswith(".zip")]
    deny = [os.path.join(stdlib, "site-packages"), os.path.join(stdlib, "dist-packages")]
    deny.append(os.path.realpath(sysconfig.get_paths()["purelib"]))
    return read, [d for d in deny if not numpy_dir.startswith(d + "/")]


class _Channel:
    """The protocol: JSON lines in (the job, then one case at a time), length-prefixed frames out."""

    def __init__(self, fd_in, fd_out):
        self.fd_in, self.fd_out, self.buf = fd_in, fd_out, b""

    def send(self, msg):
        self.send_bytes(frame(msg))

    def send_bytes(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self.fd_out, view)
            view = view[n:]

    def receive(self):
        while b"\n" not in self.buf:
            chunk = os.read(self.fd_in, 1 << 20)
            if not chunk:
                os._exit(0)  # the grader hung up
            self.buf += chunk
        line, _, self.buf = self.buf.partition(b"\n")
        return json.loads(line)


def main(lib_dir):
    """Serve one job and exit: never returns."""
    import linecache
    import random
    import types
    import warnings

    sys.path.append(lib_dir)
    import numpy as np
    import numpy.linalg
    import numpy.random

    # The protocol keeps private copies of stdin/stdout; the code's prints go to stderr's pipe.
    chan = _Channel(os.dup(0), os.dup(1))
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(2, 1)
    os.close(devnull)
    sys.stdin = None
    sys.stdout = os.fdopen(1, "w", buffering=1, encoding="utf-8", errors="replace", closefd=False)
    sys.stderr = sys.stdout
    chan.send({"t": "ready"})
    job = chan.receive()
    read, deny = _read_prefixes(np)
    realpath = _private_realpath()
    import posixpath
    import signal

    _set_limits(job)
    # A wall-clock backstop, should the grader itself die or stall: the parent stops the job
    # long before (and retries it if the alarm fired while the parent was stalled).
    signal.alarm(max(1, math.ceil(float(job.get("alarm", 3 * float(job["timeout"]) + 10)))))
    reply_cap = int(job.get("reply_cap", REPLY_CAP))
    np.seterr(all="ignore")
    warnings.simplefilter("ignore")
    source, filename, modname = job["source"], job["filename"], job["module"]
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    if job.get("scan"):  # before any of the file's code runs, so its replies are still ours
        chan.send({"t": "scanning"})
        found = _scan(source, filename, float(job.get("scan_cpu", SCAN_CPU)), float(job["timeout"]))
        if found:
            chan.send({"t": "static", "findings": found[:MAX_FINDINGS], "more": len(found) > MAX_FINDINGS})
            chan.receive()  # exits when the grader hangs up, after it has read this process's CPU time
            os._exit(0)
        chan.send({"t": "scanned"})
    # What the worker itself uses once the file has run (the wire format, the channel, the checks).
    watched = [np, np.random, np.linalg, sys.modules["builtins"], sys.modules[__name__], os, posixpath]
    watched += [json, base64, struct, math, types, _Channel]
    fingerprint = _fingerprint(watched)
    tampered = _tampered  # looked up before the file runs: a patched global cannot switch it off
    second_layer = bool(job.get("second_layer", True))
    # The modules exercises may import, imported now: some import private modules of their own
    # (string: _string; decimal: _pydecimal where _decimal is missing), which the finder refuses.
    # unicodedata: the parser imports it to normalise identifiers that are not ASCII (a file with
    # a variable named θ compiles only if it is there).
    # Only those the file names (an import names its module; a name built at run time is refused
    # by the scan): each costs its import, and a job that imports none saves about 8 ms.
    # unicodedata always: an ASCII file needs it too for a "\N{...}" escape (red team 12).
    import unicodedata

    names = unicodedata.normalize("NFKC", source)  # as the parser reads identifiers (red team 13)
    wanted = [m for m in sorted(ALLOWED_IMPORTS - {"__future__"}) if m in names]
    for name in wanted:
        try:
            __import__(name)
        except ImportError:
            pass
    if second_layer:  # off only in tests that show what the OS sandbox stops on its own
        sys.meta_path.insert(0, _RefusingFinder(ALLOWED_IMPORTS))
        hook, refuse, trust = _make_hook(read, deny, chan.fd_out, realpath)
        _no_threads(refuse)
        sys.addaudithook(hook)
    else:
        watched, fingerprint, trust = [], {}, [False]
    del job

    compiled = []

    def load():
        if not compiled:  # compiled once; every load runs it in a new module
            compiled.append(
                compile(source, filename, "exec", dont_inherit=True)
            )  # not this file's __future__
        module = types.ModuleType(modname)
        module.__file__ = filename
        sys.modules[modname] = module
        exec(compiled[0], module.__dict__)
        return module

    try:
        module = load()
    except (SystemExit, KeyboardInterrupt):
        chan.send({"t": "fatal", "kind": "exit", "during": "import"})
        os._exit(FATAL_EXIT)
    except MemoryError:
        chan.send({"t": "fatal", "kind": "memory", "during": "import"})
        os._exit(FATAL_EXIT)
    except BaseException as exc:
        try:
            error = _error(exc, filename, trust)
        except BaseException:
            error = {"type": "Exception", "message": "<unprintable>", "where": ""}
        chan.send({"t": "import_error", "error": error})
        chan.receive()  # exits when the grader hangs up, after it has read this process's CPU time
        os._exit(0)
    chan.send({"t": "loaded"})
    i = 0
    while True:
        msg = chan.receive()
        if not isinstance(msg, dict) or "case" not in msg:
            break
        case = decode(msg["case"])
        del msg
        chan.send({"t": "start", "i": i})
        try:
            out = {"ok": run_any(load, module, case, np, random)}
        except GeneratorSet:  # raised by the worker itself, after the file's call returned
            out = {"error": _grader_error(GENERATOR_SET)}
        except (SystemExit, KeyboardInterrupt):
            chan.send({"t": "fatal", "kind": "exit", "during": i})
            os._exit(FATAL_EXIT)
        except MemoryError:
            chan.send({"t": "fatal", "kind": "memory", "during": i})
            os._exit(FATAL_EXIT)
        except BaseException as exc:
            try:
                out = {"error": _error(exc, filename, trust)}
            except BaseException:
                out = {"error": {"type": "Exception", "message": "<unprintable>", "where": ""}}
        del case
        try:
            data = frame({"t": "case", "i": i, "out": encode(out)})
        except BaseException as exc:  # a hostile __repr__ or the like
            data = frame({"t": "case", "i": i, "out": encode({"error": _grader_error("EncodeError", exc)})})
        del out
        if len(data) - 4 > reply_cap:  # the case scores 0; the job goes on
            data = frame({"t": "case", "i": i, "out": encode({"error": _grader_error(TOO_LARGE)})})
        # After the encoding, which may run the file's code (a __repr__): only a finalizer of the
        # file's, run by the collector, can still run code of its before the next case.
        changed = tampered(fingerprint, watched)
        if changed:
            chan.send({"t": "tamper", "what": changed[:5], "during": i})
            os._exit(VIOLATION_EXIT)
        chan.send_bytes(data)
        del data
        i += 1
    sys.stdout.flush()
    chan.send({"t": "done"})
    chan.receive()  # exits when the grader hangs up, after it has read this process's CPU time
    os._exit(0)


def _scan(source, filename, scan_cpu, timeout):
    """The static scan's findings on ``source`` as ``[line, message, name]`` lists (empty when
    clean), run here under a CPU limit of its own: a file built to be slow to parse or compile
    (an f-string of 66 000 fields, hundreds of nested lambdas) is stopped by the kernel
    (SIGXCPU) after ``scan_cpu`` seconds, and its memory is the job's. The rules are in
    ``_scan.py``, beside this file (bound there in the OS sandbox)."""
    import resource
    import types

    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_scan.py")
    scanner = types.ModuleType("_qlearn_edu_scan")  # run as a module, without importlib's machinery
    scanner.__file__ = path
    with open(path, encoding="utf-8") as f:
        exec(compile(f.read(), path, "exec", dont_inherit=True), scanner.__dict__)
    used = resource.getrusage(resource.RUSAGE_SELF)
    soft = math.ceil(used.ru_utime + used.ru_stime + scan_cpu)
    cpu = math.ceil(timeout) + 1
    try:
        resource.setrlimit(resource.RLIMIT_CPU, (min(soft, cpu), cpu + 1))
    except (ValueError, OSError):
        pass
    found, _code = scanner.findings(source, filename, ALLOWED_IMPORTS)
    try:
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    except (ValueError, OSError):
        pass
    return [[int(line), str(message)[:300], str(name)[:200]] for line, message, name in found]


def _grader_error(kind, exc=None):
    return {"type": kind, "message": "" if exc is None else _repr(exc), "where": ""}


def run_any(load, module, case, np, random):
    """The output of one case: run in ``module`` (:func:`_run_case`), each call in a fresh
    instance (``fresh_module``: :func:`_run_fresh`), or, with ``replay_only`` (in a second
    process, see ``Sandbox._replay``), only the replay after an unrelated history
    (:func:`_run_replay`). ``load()`` makes a fresh instance."""
    if case.get("fresh_module"):
        return _run_fresh(load, case, np, random)
    if case.get("replay_only"):
        return {"snaps": {}, "replay": _run_replay(load, case, np, random)}
    return _run_case(module, case, np)


def _run_fresh(load, case, np, random):
    """Run each call of ``case`` in a new instance of the student's module, with the global
    generators (``np.random``, ``random``) seeded before call ``k`` with ``global_seeds[k]``
    (the check chooses them: equal global states for different ``rng`` seeds show a function
    that draws from global state, or repeats a memo kept anywhere in the interpreter).

    With ``warmup`` w > 0, each instance first makes w calls with generators seeded from ``g``
    (so a history shared by calls 1 and 2, another for calls 3 and 4): a function that keeps
    state across calls (uses ``rng`` on its first call only, then a generator of its own)
    answers after that history, and calls seeded alike differ. The global generators are
    seeded again after it, so that they are in the state the check chose."""
    n = int(case["n"])
    base = int(case.get("global_seed", 0))
    seeds = case.get("global_seeds")
    warm = int(case.get("warmup", 0))
    rngcols = {t["rngcol"] for t in case.get("template", []) if "rngcol" in t}
    outs = []
    for k in range(n):
        one = dict(case, n=1, record=[0], fresh_module=False)
        one["columns"] = {key: col[k : k + 1] for key, col in case.get("columns", {}).items()}
        g = int(seeds[k]) if seeds is not None else (base + 7919 * (k + 1)) % 2**32
        np.random.seed(g % 2**32)
        random.seed(g)
        module = load()
        if warm:
            history = dict(one, n=warm, record=[], returns=False)
            history["state"] = {key: _copy(v) for key, v in one.get("state", {}).items()}  # in-place args
            history["columns"] = {
                key: (g + 7919 * np.arange(1, warm + 1)) % 2**31
                if key in rngcols
                else col * warm
                if isinstance(col, list)
                else np.repeat(col, warm, axis=0)
                for key, col in one["columns"].items()
            }
            _run_case(module, history, np)
            np.random.seed(g % 2**32)
            random.seed(g)
        outs.append(_run_case(module, one, np))
    out = {"snaps": {key: [s for o in outs for s in o["snaps"][key]] for key in outs[0]["snaps"]}}
    if case.get("returns"):
        out["returns"] = _pack_returns([r for o in outs for r in o["returns"]], np)
    return out


def _copy(value):
    return value.copy() if hasattr(value, "copy") else value


def _traceback_type():
    try:
        raise ValueError
    except ValueError as exc:
        return type(exc.__traceback__)


_TRACEBACK = _traceback_type()
_MODULE = type(sys)
_TB_SLOT = BaseException.__traceback__  # the real traceback of an exception, whatever its class says
_type, _str, _int = type, str, int


def _error(exc, filename, trust):
    """Type, message and the innermost line of the student's own file where it happened.

    The frames of the traceback are read with ``trust`` set (the audit hook refuses them to
    the student's code); nothing of the student's runs meanwhile: ``str(exc)`` comes after."""
    where = ""
    # The real traceback, from BaseException's own slot: a class of the student's can make
    # ``__traceback__`` a property that runs its code, which must never happen with trust set.
    # Only objects of built-in types are touched while it is set, through builtins captured
    # before the file ran (a patched ``builtins.type`` would otherwise run with trust).
    tb = _TB_SLOT.__get__(exc)
    trust[0] = True
    try:
        while _type(tb) is _TRACEBACK:
            code = tb.tb_frame.f_code
            name = code.co_name if _type(code.co_name) is _str else "?"
            if _type(code.co_filename) is _str and _str.__eq__(code.co_filename, filename):
                where = "line " + _str(_int(tb.tb_lineno)) + ", in " + name
            tb = tb.tb_next
    finally:
        trust[0] = False
    text = str(exc)
    return {"type": _type_name(exc), "message": text[:300], "where": where}


def _caller(module, case, np):
    """``call(k)``: makes call ``k`` of ``case`` (see :func:`_run_case`) and returns its value; the
    state (in-place arguments, ``assign``) and the shared generators persist across calls and are
    returned too, as ``(call, state, rngs)``."""
    fn = getattr(module, case["fn"], None)
    if not callable(fn):
        raise NameError(f"your file does not define the function {case['fn']}()")
    state = {k: v for k, v in case.get("state", {}).items()}
    columns = case.get("columns", {})
    rngs = {}
    template = case["template"]
    assign = case.get("assign")

    # One getter per argument, chosen once: the calls of a case are most of what a job costs.
    def _state(name):
        return lambda k: state[name]

    def _column(col):
        if isinstance(col, np.ndarray) and col.ndim == 1 and col.dtype.kind in "biuf":
            return col.tolist().__getitem__  # the entries as Python scalars, converted once

        def get(k):
            v = col[k]
            return v.copy() if isinstance(v, np.ndarray) else v.item() if hasattr(v, "item") else v

        return get

    def _fresh_rng(col):
        return lambda k: np.random.Generator(np.random.PCG64(int(col[k])))

    def _shared_rng(seed):
        def get(k):
            if seed not in rngs:
                rngs[seed] = np.random.Generator(np.random.PCG64(int(seed)))
            return rngs[seed]

        return get

    def _value(v):
        return (lambda k: v.copy()) if isinstance(v, np.ndarray) else (lambda k: v)

    def _getter(t):
        if "state" in t:
            return _state(t["state"])
        if "col" in t:
            return _column(columns[t["col"]])
        if "rngcol" in t:
            return _fresh_rng(columns[t["rngcol"]])
        if "rng" in t:
            return _shared_rng(t["rng"])
        return _value(t["val"])

    getters = [_getter(t) for t in template]

    if assign:

        def call(k):
            ret = state[assign] = fn(*[get(k) for get in getters])
            return ret

    else:

        def call(k):
            return fn(*[get(k) for get in getters])

    return call, state, rngs


def _run_case(module, case, np):
    """Run one case: a sequence of calls of one student function on plain inputs.

    ``case`` holds ``fn`` (the function's name), ``state`` (arrays shared by every call: the
    in-place arguments), ``columns`` (per-step values: an array, whose entries are passed as
    Python scalars, or a list), ``template`` (how to build each call's arguments: a state, a
    column, an ``rng`` seed shared by every call, a column ``rngcol`` of seeds for a fresh
    generator on each call, or a constant ``val``), ``n`` (number of calls),
    ``assign`` (a state name that receives each return value, for iterated maps), ``record``
    (step indices after which to snapshot the state; -1 means the last) and ``returns`` (keep
    every return value).
    """
    call, state, rngs = _caller(module, case, np)
    n = int(case["n"])
    record = {int(r) if r >= 0 else n - 1 for r in case.get("record", [])}
    snaps = {k: [] for k in state}
    returns = []
    keep = bool(case.get("returns"))
    start = int(case["replay"].get("start", 0)) if case.get("replay") else 0
    resume = None
    drawn = _Drawn(np) if start > 0 else None
    checks = {int(j) for j in case["replay"].get("checks", ())} if drawn is not None else set()
    copy_nd, nd = np.ndarray.copy, np.ndarray
    for k in range(n):
        if k == start > 0 or k in checks:
            drawn.at(rngs, k)
        if k == start > 0:
            resume = _resume_point(state, rngs, np)  # None: no replay, which then fails
        ret = call(k)
        if k == 0 and drawn is not None:
            drawn.after_first_call(rngs)
        if keep:  # a copy: a function that returns one array, updated in place, is right too
            returns.append(copy_nd(ret) if isinstance(ret, nd) else ret)
        if k in record:
            for name, arr in state.items():
                snaps[name].append(arr.copy() if isinstance(arr, np.ndarray) else arr)
    if n in checks:
        drawn.at(rngs, n)
    out = {"snaps": snaps}
    if keep:
        out["returns"] = _pack_returns(returns, np)
    if resume is not None:
        out["resume"] = resume
    return out


def _resume_point(state, rngs, np, _format=format, _int=int, _str=str, _type=type):
    """Where the replay starts instead of call 0 (``replay["start"]``): the in-place arguments
    and, for each shared generator, its bit generator's state and the number of children its
    seed sequence has spawned, read by the worker before that call. A replay from there sees
    the generator as the first run's call saw it, but none of the calls before: a function of
    its arguments and generator answers as it did; one that counts its calls does not.

    The arguments are taken as plain values (NumPy's own copy of an array, whatever its class;
    a number of a built-in or NumPy type), so no method of the file's runs here and nothing but
    their values reaches the replay (red team 9 returned an array whose ``copy()`` carried a
    count). Anything else: None (the case fails)."""
    plain = {}
    for k, v in state.items():
        if isinstance(v, np.ndarray):
            plain[k] = np.ndarray.copy(np.ndarray.view(v, np.ndarray))
        elif _type(v) in (int, float, bool):
            plain[k] = v
        elif _type(v) in (np.float64, np.float32, np.int64, np.int32, np.bool_):
            plain[k] = v.item()
        else:
            return None
    out = {"state": plain, "rngs": {}}
    for seed, g in rngs.items():
        state, inc, has, uint = _Drawn.fields(g)
        spawned = _Drawn._spawned(g)
        out["rngs"][_str(seed)] = [_format(state, "x"), _format(inc, "x"), _int(has), _int(uint), spawned]
    return out


def _seed_seq(bits, _getattr=getattr):
    """A bit generator's seed sequence (``_seed_seq`` before NumPy 1.25; read-only in both)."""
    return _getattr(bits, "seed_seq", None) or _getattr(bits, "_seed_seq", None)


_PCG_MULT = 0x2360ED051FC65DA44385DF649FCCF645  # PCG64's multiplier: state <- state * MULT + inc
_M128, _M64 = (1 << 128) - 1, (1 << 64) - 1
MAX_DRAW_STEPS = 1 << 22  # PCG64 steps between two checks of a generator (honest files: a few per call)
_FORWARD = 64  # steps tried one by one before the exact distance is computed


class GeneratorSet(Exception):
    """A replayed case's generator was changed between two calls in a way that no draw changes
    it (its state written: ``rng.bit_generator.state = ...``)."""


def _pcg_output(s):
    """PCG64's 64-bit output (XSL-RR) from the state after its step."""
    hi, lo = s >> 64, s & _M64
    x, r = hi ^ lo, hi >> 58
    return ((x >> r) | (x << ((-r) & 63))) & _M64


def _lcg_distance(cur, target, mult, plus):
    """Steps of the LCG ``s <- s * mult + plus (mod 2^128)`` from ``cur`` to ``target`` (Brown's
    jump-ahead run bit by bit, as in PCG's ``distance``); None when ``target`` is not on the
    stream (another increment)."""
    dist, bit = 0, 1
    while cur != target:
        if bit > _M128:
            return None
        if (cur ^ target) & bit:
            cur = (cur * mult + plus) & _M128
            dist |= bit
        plus = ((mult + 1) * plus) & _M128
        mult = (mult * mult) & _M128
        bit <<= 1
    return dist


class _Drawn:
    """Checks, where a replayed case's replay will start, that every shared generator is where
    draws alone could have taken it from its seed: its state a bounded number of PCG64 steps on
    from the seed's, on the same stream; its 32-bit buffer empty or the upper half of one of
    those steps' outputs; its seed sequence's count of spawned children the count after the
    first call times the number of calls (an honest file spawns alike on every call). The
    replay restores that generator, so whatever else a file wrote into it would reach the
    replay: red team 9 kept a count of calls, and a43's signs, in the buffer (which draws of
    doubles never touch), red team 11 earlier signs and actions in a spawn count it varied.
    Checked there and then, against the last check, at calls after it drawn from the case's
    seed (``replay["checks"]``; the file cannot know which): red team 12 wrote its memory into
    the generator only after the first half of the calls, where the replay's run writes it
    alike. What a file can still do is advance its generator by draws it chooses, or compute
    from its state: a function of its ``rng``, as the replay expects."""

    def __init__(self, np):
        self.np = np
        self.first_spawn = {}  # seed -> children spawned by the first call
        self.last = {}  # seed -> its fields at the last check

    @staticmethod
    def fields(g):
        st = g.bit_generator.state
        if st.get("bit_generator") != "PCG64":
            raise GeneratorSet()
        return st["state"]["state"], st["state"]["inc"], st["has_uint32"], st["uinteger"]

    @staticmethod
    def _spawned(g):
        return int(_seed_seq(g.bit_generator).n_children_spawned)

    def after_first_call(self, rngs):
        for seed, g in rngs.items():
            self.first_spawn[seed] = self._spawned(g)

    def at(self, rngs, calls):
        """Raises :class:`GeneratorSet` unless every generator of ``rngs`` is, after ``calls``
        calls, where draws could have taken it."""
        for seed, g in rngs.items():
            before = self.last.get(seed)
            if before is None:
                before = self.fields(self.np.random.Generator(self.np.random.PCG64(int(seed))))
            now = self.fields(g)
            if not self.drawn(before, now, MAX_DRAW_STEPS):
                raise GeneratorSet()
            if self._spawned(g) != self.first_spawn.get(seed, 0) * calls:
                raise GeneratorSet()
            self.last[seed] = now

    @staticmethod
    def drawn(before, now, limit=MAX_DRAW_STEPS):
        """Whether PCG64 fields ``now`` (state, increment, buffer flag, buffer) can follow
        ``before`` by at most ``limit`` steps of draws."""
        (s0, inc, h0, u0), (s1, inc1, h1, u1) = before, now
        if inc1 != inc:
            return False
        s, steps = s0, None
        for j in range(_FORWARD):
            if s == s1:
                steps = j
                break
            s = (s * _PCG_MULT + inc) & _M128
        if steps is None:
            steps = _lcg_distance(s0, s1, _PCG_MULT, inc)
            if steps is None or steps > limit:
                return False
        if (u1 == u0 and not (h1 and not h0)) or (h1, u1) == (0, 0):
            return True  # the buffer as it was, consumed, or emptied (advance() empties it)
        s = s0  # refilled: its value is the upper half of one of these steps' outputs
        for _ in range(steps):
            s = (s * _PCG_MULT + inc) & _M128
            if _pcg_output(s) >> 32 == u1:
                return True
        return False


def replay_case(case, resume):
    """The case the replay's process runs (``replay_only``), or None when the replay starts
    after call 0 and the first run's ``resume`` point (raw, from its reply) is not fit for it:
    that replay is not run, and the case fails. Used by the sandbox and by ``run_trusted``."""
    if not int(case["replay"].get("start", 0)):
        return dict(case, replay_only=True)
    checked = resume_checked(resume, case)
    return None if checked is None else dict(case, replay_only=True, resume=checked)


def resume_checked(resume, case):
    """The first run's resume point (:func:`_resume_point`) as plain data fit for the replay,
    or None: it comes from the student's process, so the parent checks it is exactly what the
    worker sends (one entry per shared generator, hexadecimal states of at most 128 bits,
    counters in range, the case's in-place arguments by name). A file that forges it can only
    spoil its own replay."""
    seeds = {str(t["rng"]) for t in case.get("template", []) if "rng" in t}
    if not isinstance(resume, dict) or set(resume) != {"state", "rngs"}:
        return None
    rngs, state = resume["rngs"], resume["state"]
    if not isinstance(rngs, dict) or set(rngs) != seeds or not isinstance(state, dict):
        return None
    allowed = set(case.get("state", {})) | ({case["assign"]} if case.get("assign") else set())
    if not set(state) <= allowed:
        return None
    import numpy as np

    for name, v in state.items():
        first = case.get("state", {}).get(name)
        if isinstance(v, np.ndarray):
            want = np.shape(first) if first is not None else v.shape
            if type(v) is not np.ndarray or (v.shape != want and not (v.ndim == 0 and want == ())):
                return None
        elif type(v) not in (int, float, bool) or (isinstance(first, np.ndarray) and np.ndim(first)):
            return None
    out = {}
    for seed, entry in rngs.items():
        if not isinstance(entry, list) or len(entry) != 5:
            return None
        st, inc, has, uint, spawned = entry
        for h in (st, inc):
            if not isinstance(h, str) or not 0 < len(h) <= 32 or h.strip("0123456789abcdef"):
                return None
        for v, top in ((has, 2), (uint, 2**32), (spawned, 2**31)):
            if type(v) is not int or not 0 <= v < top:
                return None
        out[seed] = [st, inc, has, uint, spawned]
    return {"state": state, "rngs": out}


def _twin(g, np):
    """A new generator in the state of ``g`` with its seed sequence, so that spawn() agrees too;
    built from NumPy's C types alone (``copy.deepcopy`` runs Python code, and dispatch tables,
    that the file can change)."""
    bits = g.bit_generator
    seq = _seed_seq(bits)
    twin = np.random.Generator(np.random.PCG64(seq))
    twin.bit_generator.state = bits.state
    return twin


def _run_replay(load, case, np, random):
    """The return values of ``case``'s calls ``start`` to ``n - 1`` made again in a new instance
    of the module, after ``history`` calls with another generator (seeded ``other``), one such
    call before each call that a draw of rate ``between`` picks, and the generator replaced by a
    copy in the same state before each call that a draw of rate ``swap`` picks (draws from
    ``PCG64(seed)``). The generator and the in-place arguments start as the first run had them
    before call ``start`` (``resume``, read there by the worker: :func:`_resume_point`); with
    ``start`` 0, as the case gives them (this process never ran the case). A function of its
    arguments and its ``rng`` alone answers exactly as in the first run; one that keeps anything
    from call to call (a counter, even one keyed on the generator's seed sequence, a copy of its
    last answer, a generator of its own, a memo keyed on the generator object) does not."""
    rp = case["replay"]
    start = int(rp.get("start", 0))
    resume = case.get("resume") if start else None
    if start and resume is None:
        raise ValueError("the first run did not reach the call the replay starts from")
    np.random.seed(int(rp["global"]) % 2**32)
    random.seed(int(rp["global"]))
    module = load()
    begin = resume["state"] if start else case.get("state", {})
    first = dict(case, state={k: _copy(v) for k, v in begin.items()})
    other = dict(
        case,
        state={k: _copy(v) for k, v in case.get("state", {}).items()},
        template=[{"rng": int(rp["other"])} if "rng" in t else t for t in case["template"]],
    )
    call, _state, rngs = _caller(module, first, np)
    call_other, _, _ = _caller(module, other, np)
    for seed, (st, inc, has, uint, spawned) in resume["rngs"].items() if start else ():
        # The seed sequence is the case's only where the file spawned from it (it then needs it);
        # else another, from the grader's secret draws: the same draws, but a file that reads its
        # seed to count its calls from the state (red team 13) counts wrong here.
        seq = (
            np.random.SeedSequence(int(seed), n_children_spawned=spawned)
            if spawned
            else np.random.SeedSequence(int(rp.get("entropy", seed)))
        )
        g = np.random.Generator(np.random.PCG64(seq))
        g.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": int(st, 16), "inc": int(inc, 16)},
            "has_uint32": has,
            "uinteger": uint,
        }
        rngs[int(seed)] = g
    n, history = int(case["n"]), int(rp["history"])
    draws = np.random.Generator(np.random.PCG64(int(rp["seed"]))).random((2, n))
    for j in range(history):
        call_other(j % n)
    returns = []
    for k in range(start, n):
        if draws[0, k] < float(rp["between"]):
            call_other((history + k) % n)
        if draws[1, k] < float(rp["swap"]):
            for key, g in list(rngs.items()):
                rngs[key] = _twin(g, np)
        ret = call(k)
        returns.append(np.ndarray.copy(ret) if isinstance(ret, np.ndarray) else ret)
    return _pack_returns(returns, np)


def _pack_returns(returns, np):
    """Many numeric returns travel as one array (a reply of bounded size, whatever the calls
    return): numbers, NumPy scalars and 0-d arrays as a vector, numeric arrays of one shape
    stacked; anything else as a list."""
    if not returns:
        return returns
    floats, shapes = False, set()
    for r in returns:
        if isinstance(r, bool | np.bool_):
            return returns
        if isinstance(r, int | np.integer):
            shapes.add(())
        elif isinstance(r, float | np.floating):
            floats = True
            shapes.add(())
        elif isinstance(r, np.ndarray) and r.dtype.kind in "iuf":
            floats = floats or r.dtype.kind == "f"
            shapes.add(np.ndarray.view(r, np.ndarray).shape)
        else:
            return returns
        if len(shapes) > 1:
            return returns
    plain = [np.ndarray.view(r, np.ndarray) if isinstance(r, np.ndarray) else r for r in returns]
    return np.array(plain, dtype=np.float64 if floats else np.int64)


if __name__ == "__main__":
    main(sys.argv[1])

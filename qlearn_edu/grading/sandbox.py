"""The trusted side of the sandbox: one fresh, confined process per job, supervised to the end.

:class:`Sandbox` runs jobs (one student file and its cases) in parallel threads. Each job gets a
new process (``_worker.py`` run as a script), confined by bubblewrap when the OS sandbox is
available (:mod:`.isolation`), and talks to it over pipes: the job first, then one case at a time,
the next case only after the previous result came back, so the process never holds more hidden
input than the case it is running. The parent holds the job to its limits on every read *and*
write, kills the process by its pid (under bubblewrap this ends the whole PID namespace) and
reaps it before it returns.

A job is charged for what *its own* processes did, never for the grader's delays: its CPU time
(read from ``/proc`` for the whole process tree, so nothing the job says about itself counts)
against ``timeout``, and the wall-clock time the grader spent waiting for it, less the time the
job sat in the kernel's run queue (at most its CPU time), against ``wall_limit`` (a job that waits instead of
computing). A wait loop that did not come round for more than :data:`STALL_TICK` seconds means
the grader itself was stalled: that time is not charged, and a job that still timed out on the
wall clock after such a stall is run again, like a process that died before it could take its
job. Every frame the job sends is bounded before it is parsed (see :func:`._worker.parse_frame`);
a frame that cannot be read costs the case it answers, never the grader.

What comes back becomes an :class:`Outcome`: for every case either the student's outputs (decoded
from plain data) or the error their code raised, plus one fatal status if the process did not
finish cleanly. Every message in an outcome is the grader's own wording: nothing a process can
write reaches it except as a choice among fixed phrases. Nothing in an outcome is a verdict: the
caller compares the outputs with the reference.
"""

from __future__ import annotations

import builtins
import contextlib
import fcntl
import json
import math
import os
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import _worker, isolation
from ._worker import (
    BAD_REPLY,
    FATAL_EXIT,
    GENERATOR_SET,
    MAX_FINDINGS,
    REPLY_CAP,
    SCAN_CPU,
    TOO_LARGE,
    VIOLATION_EXIT,
    Opaque,
    decode,
    encode,
    parse_frame,
)

__all__ = ["CaseError", "Job", "Outcome", "Sandbox", "SandboxUnavailable"]

WORKER = Path(_worker.__file__).resolve()
STARTUP_TIMEOUT = 60.0  # a loaded machine may take long to start an interpreter; not the student's time
ATTEMPTS = 3  # runs of one job at most, for reasons that are not the student's
POLL = 0.25  # seconds between two readings of a job's CPU time
STALL_TICK = 1.0  # a wait loop comes round every 0.5 s at most: a longer gap is the grader's stall
STALL_RETRY = 1.0  # seconds of grader stall after which a wall-clock timeout is run again
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

# Phrases for the errors the grader itself puts in place of a case's outputs.
_GRADER_ERRORS = {
    BAD_REPLY: "sent a reply the grader cannot read (malformed, too large or nested too deeply)",
    TOO_LARGE: f"returned more data than the grader accepts for one case ({REPLY_CAP // 2**20} MiB)",
    "EncodeError": "returned an object that could not be sent back (converting it raised an exception)",
    GENERATOR_SET: "changed the generator in a way no draw changes it (its state was written, it was advanced "
    f"by more than {_worker.MAX_DRAW_STEPS} steps, or it spawned more or fewer children on some calls than on "
    "the first): draw from rng, do not set it",
}
GRADER_ERROR_TYPES = frozenset(_GRADER_ERRORS)  # a case error of the grader's own words
# Exception names the grader may repeat: Python's own, NumPy's and its own. Any other name is the
# student's text (a class of their own) and is reported as "an exception of its own class".
KNOWN_ERRORS = (
    frozenset(n for n, v in vars(builtins).items() if isinstance(v, type) and issubclass(v, BaseException))
    | {"LinAlgError", "AxisError"}
    | set(_GRADER_ERRORS)
)


class SandboxUnavailable(RuntimeError):
    """The OS sandbox was required but cannot run here (the message says why, in one line)."""


@dataclass(frozen=True)
class Job:
    """One student file and the cases to run in it (plain data; see ``_worker._run_case``)."""

    source: str
    filename: str
    module: str
    cases: Sequence[dict]
    encoded: Sequence[Any] | None = None  # the cases already in wire format (shared by many jobs)
    group: str | None = None  # jobs of one group (a submission) share a CPU budget in Sandbox.run
    scan: bool = False  # run the static scan in the job first (a finding: status "static", not run)
    # Cases (positions in ``cases``) to run again in a second process, after an unrelated history
    # (``_worker._run_replay``); their replies gain ``replay``, the second run's return values.
    replay: Sequence[int] = ()


@dataclass(frozen=True)
class CaseError:
    """An exception raised by the student's code on one case."""

    type: str
    message: str
    where: str

    def text(self, *, detail: bool = True) -> str:
        if self.type in _GRADER_ERRORS:
            return _GRADER_ERRORS[self.type] + (f": {self.message}" if detail and self.message else "")
        if not detail:
            return (
                f"raised {self.type}" if self.type in KNOWN_ERRORS else "raised an exception of its own class"
            )
        msg = f"raised {self.type}" + (f": {self.message}" if self.message else "")
        return msg + (f" ({self.where})" if self.where else "")

    def safe(self) -> CaseError:
        """The same error with nothing the student's code chose: a known type name, a line number."""
        kind = self.type if self.type in KNOWN_ERRORS else "an exception of its own class"
        line = self.where.split(",")[0] if self.where.startswith("line ") else ""
        return CaseError(kind, "", line if line[5:].isdigit() else "")


@dataclass
class Outcome:
    """What happened to a job.

    ``status`` is ``"ok"`` (every case ran), ``"import_error"`` (the file failed to load;
    ``import_error`` says why), ``"static"`` (the static scan, run in the job before the file,
    found something: ``findings``; nothing of the file ran) or a fatal status: ``"timeout"``, ``"output_flood"``,
    ``"memory"``, ``"exit"``, ``"crash"``, ``"violation"``, ``"bad_reply"``, ``"budget"`` (not
    run: its group had used its CPU budget) or ``"grader_error"``.
    ``results[i]`` is the decoded output of case ``i``, a :class:`CaseError`, or ``None`` if the
    case never finished; ``running`` is the case that was running when a fatal event happened.
    ``cpu`` and ``elapsed`` are measured by the grader (for course staff, never for a report a
    student reads: the student controls them).
    """

    status: str
    message: str = ""
    results: list[Any] = field(default_factory=list)
    running: int | None = None
    output: str = ""
    output_bytes: int = 0
    elapsed: float = 0.0
    import_error: CaseError | None = None
    cpu: float = 0.0  # CPU seconds of the job's processes (interpreter start included)
    stalled: float = 0.0  # seconds the grader itself was stalled while it waited for the job
    retry: bool = False  # timed out on the wall clock after a stall of the grader: run it again
    findings: list[tuple[int, str, str]] | None = None  # status "static": the scan's (line, message, name)

    @property
    def fatal(self) -> bool:
        return self.status not in ("ok", "import_error")


def scrub(value: Any, words: frozenset[str] = frozenset(), _depth: int = 0) -> Any:
    """``value`` with every piece of text the student's code produced replaced by a fixed word.

    Used in grade mode, where reports go to students and course staff: a returned string, a dict
    key, an object's repr or an exception's message could otherwise carry anything (a hidden
    input too). Dict keys among ``words`` (the grader's own: ``snaps``, ``returns``, the names of
    a case's arrays) are kept; any other key becomes ``<key N>``.
    """
    if isinstance(value, CaseError):
        return value.safe()
    if isinstance(value, str):
        return Opaque("str", "")
    if isinstance(value, Opaque):
        return Opaque("object", "")
    if _depth > 12:
        return Opaque("object", "")
    if isinstance(value, dict):
        return {
            (k if isinstance(k, str) and k in words else f"<key {i + 1}>"): scrub(v, words, _depth + 1)
            for i, (k, v) in enumerate(value.items())
        }
    if isinstance(value, list | tuple):
        return type(value)(scrub(v, words, _depth + 1) for v in value)
    return value


def _tree_usage(root: int) -> tuple[float, float]:
    """CPU seconds (user and system, reaped children included) and run-queue seconds of a
    process and its descendants, read from ``/proc`` (0 where it cannot be read)."""
    cpu = queued = 0.0
    todo, seen = [root], set()
    while todo and len(seen) < 16:  # bwrap, its init and the worker: the job cannot fork
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        try:
            with open(f"/proc/{pid}/stat", "rb") as f:
                stat = f.read()
            fields = stat[stat.rindex(b")") + 2 :].split()
            cpu += sum(int(x) for x in fields[11:15]) / _CLK_TCK  # utime stime cutime cstime
            with open(f"/proc/{pid}/task/{pid}/children", "rb") as f:
                todo += [int(c) for c in f.read().split()]
            with open(f"/proc/{pid}/schedstat", "rb") as f:
                queued += int(f.read().split()[1]) / 1e9
        except (OSError, ValueError, IndexError):
            continue
    return cpu, queued


class _Budget:
    """What a job may still spend, charged only for what its own processes did.

    ``cpu`` is the CPU time of the job's process tree (polled every :data:`POLL` s); the wall
    clock is charged while the grader's wait loop comes round, at most :data:`STALL_TICK` per
    turn (a longer gap is a stall of the grader, added to ``stalled``), less the time the job
    waited in the kernel's run queue for a CPU (a loaded machine is not the job's doing either),
    up to the CPU time it used meanwhile (a job may not choose to wait in the queue).
    """

    def __init__(self, proc: _Process | None, cpu_limit: float, wall_limit: float) -> None:
        self.proc, self.cpu_limit, self.wall_limit = proc, cpu_limit, wall_limit
        self.charged = self.stalled = self.queued = 0.0
        self._queued0: float | None = None
        self._cpu0 = 0.0
        self._last = time.monotonic()
        self._polled = -math.inf
        self.tick()

    def tick(self) -> None:
        now = time.monotonic()
        gap, self._last = now - self._last, now
        if gap > STALL_TICK:
            self.stalled += gap - STALL_TICK
            gap = STALL_TICK
        self.charged += gap
        if self.proc is not None and now - self._polled >= POLL:
            self._polled = now
            cpu, queued = self.proc.usage()  # also records the CPU time in the process
            if self._queued0 is None:
                self._queued0, self._cpu0 = queued, cpu
            # Forgiven: the run-queue time, but no more than the job's own CPU time, so that a
            # job cannot buy wall-clock time by queueing (a low priority where jobs share a
            # scheduling group); a job computing at a quarter of a CPU is still charged 2/3 of its wait.
            self.queued = max(self.queued, min(queued - self._queued0, cpu - self._cpu0))

    @property
    def cpu(self) -> float:
        return self.proc.cpu if self.proc is not None else 0.0

    def waited(self) -> float:
        """Wall-clock seconds charged to the job."""
        return max(0.0, self.charged - self.queued)

    def over(self) -> str | None:
        """ "cpu" or "wall" once a limit is reached, else None."""
        if self.cpu >= self.cpu_limit:
            return "cpu"
        return "wall" if self.waited() >= self.wall_limit else None

    def left(self) -> float:
        """How long a wait may last before the limits are looked at again."""
        return 0.0 if self.over() else min(POLL, self.wall_limit - self.waited())


class _Process:
    """One confined worker process and the pipes to it; every wait is charged to a budget."""

    def __init__(self, box: Sandbox) -> None:
        self.box = box
        self.scratch = None
        env = {"PATH": os.defpath, "LANG": "C.UTF-8", "LC_ALL": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1"}
        pass_fds: tuple[int, ...] = ()
        seccomp_r = None
        if box.isolated:
            filt = isolation.seccomp_filter()
            if filt is not None:
                seccomp_r, w = os.pipe()
                os.write(w, filt)  # a few hundred bytes: fits in the pipe buffer
                os.close(w)
                pass_fds = (seccomp_r,)
            cmd = isolation.bwrap_command(box.bwrap, str(WORKER), seccomp_fd=seccomp_r)
            extra = isolation.as_user(box.run_as)
            cwd = "/"
        else:
            self.scratch = tempfile.mkdtemp(prefix="qlearn-edu-job-")
            env.update(HOME=self.scratch, TMPDIR=self.scratch, PYTHONHASHSEED="0")
            cmd = [sys.executable, "-I", "-S", "-B", str(WORKER), str(Path(isolation._numpy_dir()).parent)]
            extra, cwd = {}, self.scratch
        try:
            self.proc = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                cwd=cwd,
                env=env,
                pass_fds=pass_fds,
                start_new_session=True,
                **extra,
            )
        finally:
            if seccomp_r is not None:
                os.close(seccomp_r)
        self.fds = {self.proc.stdout.fileno(): "res", self.proc.stderr.fileno(): "out"}
        for fd in (*self.fds, self.proc.stdin.fileno()):
            fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) | os.O_NONBLOCK)
        self.res = bytearray()
        self.out = bytearray()
        self.out_total = 0
        self.res_total = 0
        self.flood: str | None = None
        self.frames = 0  # frames read from the result channel
        self.frame_cap = math.inf  # more than this many is flooding: each costs the grader to read
        self.eof = False
        self.killed_from_outside = False
        self.cpu = 0.0  # the most CPU time seen for the process tree
        self._final = False

    def usage(self) -> tuple[float, float]:
        """(CPU seconds, run-queue seconds) of the job's processes so far."""
        if self._final:
            return self.cpu, 0.0
        cpu, queued = _tree_usage(self.proc.pid)
        self.cpu = max(self.cpu, cpu)
        return self.cpu, queued

    def exited(self) -> bool:
        """Whether the process has exited; reaps it only after its final CPU time is read (an
        exited bwrap's ``/proc`` entry holds the CPU time of everything it ran)."""
        if self.proc.returncode is not None:
            return True
        try:
            gone = os.waitid(os.P_PID, self.proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
        except ChildProcessError:
            gone = True
        if gone:
            self.usage()
            self._final = True
            self.proc.poll()
        return gone

    # -- reading and writing, charged to a budget -----------------------------------------------

    def _pump(self, budget: _Budget, want_write: bytes | None = None) -> int:
        """Wait for data (or room to write ``want_write``) while the budget lasts; returns bytes written."""
        left = budget.left()
        if left <= 0 or (not self.fds and want_write is None):
            budget.tick()
            return 0
        wfd = [self.proc.stdin.fileno()] if want_write else []
        try:
            readable, writable, _ = select.select(list(self.fds), wfd, [], left)
        except (OSError, ValueError):
            readable, writable = [], []
        budget.tick()
        written = 0
        if writable:
            try:
                written = os.write(wfd[0], want_write[: 1 << 16])
            except (BlockingIOError, InterruptedError):
                written = 0
            except OSError:
                written = -1
        for fd in readable:
            try:
                chunk = os.read(fd, 1 << 16)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:
                chunk = b""
            if not chunk:
                self.eof = self.eof or self.fds.pop(fd) == "res"
                continue
            if self.fds[fd] == "res":
                self.res += chunk
                self.res_total += len(chunk)
                if self.res_total > self.box.result_cap:
                    self.flood = "result"
            else:
                self.out_total += len(chunk)
                if len(self.out) < 8192:
                    self.out += chunk[: 8192 - len(self.out)]
                if self.out_total > self.box.output_cap:
                    self.flood = "output"
        return written

    def send(self, msg: dict, budget: _Budget) -> bool:
        data = json.dumps(msg).encode() + b"\n"
        while data:
            if self.flood or budget.over():
                return False
            n = self._pump(budget, data)
            if n < 0:
                return False
            data = data[n:]
        return True

    def frame(self, budget: _Budget) -> dict | object | None:
        """The next message from the worker: a dict, :data:`UNREADABLE` for a frame that could
        not be read (the job's fault, whatever the exception), or None (limit, end of stream,
        flood)."""
        while True:
            if len(self.res) >= 4:
                (n,) = struct.unpack(">I", self.res[:4])
                if n > self.box.reply_cap:  # only a job that forged a frame sends one this large
                    self.flood = "result"
                    return None
                if len(self.res) >= 4 + n:
                    self.frames += 1
                    if self.frames > self.frame_cap:  # frames of its own, however small
                        self.flood = "frames"
                        return None
                    body = bytes(self.res[4 : 4 + n])
                    del self.res[: 4 + n]
                    try:
                        return parse_frame(body, self.box.reply_cap)
                    except Exception:  # RecursionError and MemoryError too: never the grader's
                        return UNREADABLE
            if self.flood or self.eof or budget.over():
                return None
            if self.exited():  # exited: take what is in the pipe, wait no longer
                # (a process left over from a killed bwrap may hold the pipe open: no EOF)
                before = len(self.res)
                self._pump(_Budget(None, math.inf, 0.05))
                if len(self.res) == before:
                    self.eof = True
                continue
            self._pump(budget)

    # -- the end ---------------------------------------------------------------------------------

    def finish(self, budget: _Budget) -> tuple[int | None, int | None, bool]:
        """Wait for the process while the budget lasts, then kill it; always reaps. Returns (exit
        code, signal, killed by us)."""
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        killed = False
        while not self.exited() and not budget.over() and not self.flood:
            if self.fds:  # keep draining: a full pipe must not stall a process that is exiting
                self._pump(budget)
            else:  # the code closed its pipes: only the clock and the kill are left
                time.sleep(min(0.01, max(budget.left(), 0.0)))
                budget.tick()
        if not self.exited():
            killed = True
            self.usage()
            self.kill()
        self.cleanup()
        code = self.proc.returncode
        if code is None:
            return None, None, killed
        if code < 0 and self.box.isolated and not killed:
            # bwrap itself was killed, and nothing inside its PID namespace can reach it: an
            # accident of the machine (or of the grader), never the student's doing.
            self.killed_from_outside = True
        if self.box.isolated and code > 128:  # bwrap reports a child killed by signal n as 128 + n
            return None, code - 128, killed
        return (code, None, killed) if code >= 0 else (None, -code, killed)

    def kill(self) -> None:
        # By pid: bwrap's --die-with-parent then ends its PID namespace, so nothing the code
        # started (whatever its session or process group) survives. Without bwrap the group too.
        with contextlib.suppress(OSError):
            self.proc.kill()
        if not self.box.isolated:
            with contextlib.suppress(OSError):
                os.killpg(self.proc.pid, signal.SIGKILL)
        try:
            self.proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL of our own child
            pass
        self._final = True

    def cleanup(self) -> None:
        if not self.exited():
            self.kill()
        for f in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            with contextlib.suppress(OSError):
                f.close()
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)

    def stderr_tail(self) -> str:
        lines = bytes(self.out).decode("utf-8", "replace").strip().splitlines()
        return lines[-1][:200] if lines else "no message"


UNREADABLE = object()  # a frame the parent could not read
FRAMES_SPARE = 16  # frames a job may send beyond two per case (see Sandbox._drive)


def _findings(msg: Any) -> list[tuple[int, str, str]]:
    """The static scan's findings from the worker's reply, or one finding saying that the scan
    did not finish (the kernel stopped it at its CPU limit, or the process died in the parser)."""
    if isinstance(msg, dict) and msg.get("t") == "static" and isinstance(msg.get("findings"), list):
        out = []
        for f in msg["findings"][:MAX_FINDINGS]:
            if isinstance(f, list) and len(f) == 3 and isinstance(f[0], int):
                out.append((f[0], str(f[1])[:300], str(f[2])[:200]))
        if out:
            return out
    return [(0, f"the file could not be parsed and compiled within {SCAN_CPU:g} s of CPU time", "")]


class Sandbox:
    """Runs jobs, each in a fresh confined process; use as a context manager.

    Parameters
    ----------
    workers : int, optional
        Jobs run in parallel (default: the number of CPUs, at most 8).
    timeout : float
        CPU seconds a job (one student file, all its cases, the interpreter's start included)
        may use, measured on its own processes: a loaded machine or a slow grader does not
        shorten it.
    wall_limit : float, optional
        Wall-clock seconds a job may keep the grader waiting (sleeping or blocked, not
        computing); default ``2 * timeout + 5``. Time the grader itself was stalled and time
        the job waited for a CPU are not counted.
    memory_mb : int
        Memory of a job beyond what the interpreter and NumPy map at start, in MiB: its address
        space and, under the OS sandbox, the 16 MiB scratch tmpfs together.
    output_cap : int
        Bytes of stdout/stderr a job may print before it is stopped (the first 8 KiB are kept).
    reply_cap, result_cap : int
        Bytes of one case's reply (larger: that case scores 0) and of all a job's replies.
    isolation : {"os", "auto", "none"}
        ``"os"``: bubblewrap is required (:class:`SandboxUnavailable` otherwise); ``"auto"``: use
        it when it works, else run with the interpreter-level checks only (a student checking
        their own code); ``"none"``: never use it (trusted code, or tests of the second layer).
    second_layer : bool
        Whether the worker installs its audit hook and import refusals (default). ``False`` is
        for tests that show what the OS sandbox stops on its own.
    """

    alarm_margin = 10.0  # seconds past wall_limit at which a job's own alarm (the backstop) fires
    callback_errors = 0  # exceptions raised by an ``on_done`` callback of run() (none expected)

    def __init__(
        self,
        *,
        workers: int | None = None,
        timeout: float = 20.0,
        wall_limit: float | None = None,
        memory_mb: int = 512,
        output_cap: int = 32_000_000,  # debug prints of every call of a long case fit (read, then dropped)
        reply_cap: int = REPLY_CAP,
        result_cap: int = 16 * 2**20,
        isolation: str = "auto",
        second_layer: bool = True,
    ) -> None:
        if isolation not in ("os", "auto", "none"):
            raise ValueError(f"isolation must be 'os', 'auto' or 'none', got {isolation!r}")
        self.workers = max(1, min(8, os.cpu_count() or 1) if workers is None else int(workers))
        self.timeout = float(timeout)
        self.wall_limit = 2 * self.timeout + 5.0 if wall_limit is None else float(wall_limit)
        self.memory_mb = int(memory_mb)
        self.output_cap = int(output_cap)
        self.reply_cap = int(reply_cap)
        self.result_cap = int(result_cap)
        self.second_layer = bool(second_layer)
        self.isolated = False
        self.bwrap: str | None = None
        self.run_as: int | None = None
        self.why_not_isolated = "not requested"
        if isolation != "none":
            st = _isolation().status()
            if st.available:
                self.isolated, self.bwrap, self.why_not_isolated = True, st.bwrap, ""
                self.run_as = st.run_as
            elif isolation == "os":
                raise SandboxUnavailable(f"no OS sandbox: {st.reason}; {_isolation().HOW_TO_GET_ONE}")
            else:
                self.why_not_isolated = st.reason

    def __enter__(self) -> Sandbox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Nothing to release: every job's process is reaped before its job returns."""

    def run_one(self, job: Job) -> Outcome:
        """Run one job (blocking); never raises for anything the student's code does.

        A job is run again (up to :data:`ATTEMPTS` times) when what stopped it was not the
        student's doing: a process that died before it took the job, a sandbox killed from
        outside, a wall-clock timeout after the grader itself stalled. The cases of
        ``job.replay`` are then run again in a process of their own (see :meth:`_replay`).
        """
        out = self._run_process(job)
        resumes = {}  # the replays' starting points, never part of a reply a judge or report sees
        for i, got in enumerate(out.results):
            if isinstance(got, dict) and "resume" in got:
                resumes[i] = got.pop("resume")
        if job.replay and not out.fatal and out.import_error is None:
            self._replay(job, out, resumes)
        return out

    def _replay(self, job: Job, out: Outcome, resumes: dict[int, Any]) -> None:
        """Run the cases ``job.replay`` again in a second process, each after an unrelated
        history (``replay_only``), and put its return values into the first run's replies as
        ``replay``. In a process of its own, so that nothing the file does in the first (patching
        the worker included, once it is past the second layer) can reach the second: only a
        function of its arguments and generator gives the same answers in both. A second run that
        ends badly leaves ``replay`` out of those replies (they fail); a sandbox violation there
        is the file's, as in the first run. A replay that starts after call 0 starts from the
        first run's generator state and arguments there (``resumes``, checked by
        ``_worker.resume_checked``); one the first run did not give properly is not run."""
        todo = []
        for i in job.replay:
            again = _worker.replay_case(job.cases[i], resumes.get(i))
            if again is not None:
                todo.append((i, again))
            elif isinstance(out.results[i], dict):
                out.results[i]["replay"] = None
        if not todo:
            return
        calls = [c for _, c in todo]
        second = self._run_process(Job(job.source, job.filename, job.module, calls, group=job.group))
        out.cpu += second.cpu
        out.elapsed += second.elapsed
        out.stalled += second.stalled
        if second.status in ("violation", "grader_error"):
            out.status, out.message = second.status, second.message
            out.results = [None] * len(out.results)
            return
        for k, (i, _) in enumerate(todo):
            got = second.results[k] if k < len(second.results) else None
            if isinstance(out.results[i], dict):
                out.results[i]["replay"] = got.get("replay") if isinstance(got, dict) else None

    def _run_process(self, job: Job) -> Outcome:
        cases = list(job.encoded) if job.encoded is not None else [encode(c) for c in job.cases]
        why, started = "no message", False
        for _attempt in range(ATTEMPTS):
            try:
                p = _Process(self)
            except OSError as exc:
                why = f"{type(exc).__name__}: {exc.strerror or exc}"
                continue
            try:
                hello = p.frame(_Budget(None, math.inf, STARTUP_TIMEOUT))
                if not isinstance(hello, dict) or hello.get("t") != "ready" or p.exited():
                    why = p.stderr_tail()
                    continue  # the process died before it took the job: not the student's doing
                started = True
                out = self._drive(p, job, cases)
                if p.killed_from_outside:
                    why = "the sandbox was killed from outside"
                    continue
                if out.retry:
                    why = f"the grader itself stalled for {out.stalled:.0f} s while the file waited"
                    continue
                return out
            finally:
                p.cleanup()
        if not started:
            return Outcome("grader_error", f"could not start a sandboxed Python process ({why})")
        return Outcome("grader_error", f"the file could not be graded fairly ({why}); run the command again")

    def _drive(self, p: _Process, job: Job, cases: list) -> Outcome:
        start = time.monotonic()
        budget = _Budget(p, self.timeout, self.wall_limit)
        # ready, scanning, scanned or static, loaded or import_error, a start and a case per case,
        # done, a violation: the worker sends no more (a few spare)
        p.frame_cap = FRAMES_SPARE + 2 * len(cases)
        out = Outcome("ok", results=[None] * len(cases))
        header = {
            "source": job.source,
            "filename": job.filename,
            "module": job.module,
            "timeout": self.timeout,
            "alarm": self.wall_limit + self.alarm_margin,
            "memory_mb": self.memory_mb,
            "scratch": isolation.SCRATCH_BYTES if self.isolated else 0,
            "reply_cap": self.reply_cap,
            "second_layer": self.second_layer,
            "scan": job.scan,
            "scan_cpu": SCAN_CPU,
        }
        fatal: tuple[str, str] | None = None
        loaded = finished = False
        findings: list[tuple[int, str, str]] | None = None
        if p.send(header, budget):
            msg = p.frame(budget)
            if job.scan:  # nothing of the file has run yet: what comes now is the worker's own
                if isinstance(msg, dict) and msg.get("t") == "scanning":
                    msg = p.frame(budget)
                if isinstance(msg, dict) and msg.get("t") == "scanned":
                    msg = p.frame(budget)
                else:  # findings, or the process died or was stopped while it parsed the file
                    findings = _findings(msg)
                    msg = None
            while isinstance(msg, dict) and msg.get("t") == "start":  # nothing runs before "loaded"
                msg = p.frame(budget)
            if msg is UNREADABLE:
                fatal = ("bad_reply", f"the code {_GRADER_ERRORS[BAD_REPLY]}; such files score 0")
            elif isinstance(msg, dict) and msg.get("t") == "loaded":
                loaded = True
            elif isinstance(msg, dict) and msg.get("t") == "import_error":
                err = msg.get("error") if isinstance(msg.get("error"), dict) else {}
                out.import_error = CaseError(
                    str(err.get("type", "Exception"))[:80],
                    str(err.get("message", ""))[:300],
                    str(err.get("where", ""))[:120],
                )
            elif isinstance(msg, dict) and msg.get("t") in ("violation", "tamper", "fatal"):
                fatal = _fatal(msg)
            elif isinstance(msg, dict):  # a frame the worker never sends first: forged by the code
                fatal = ("bad_reply", f"the code {_GRADER_ERRORS[BAD_REPLY]}; such files score 0")
        if loaded:
            for i, case in enumerate(cases):
                if not p.send({"case": case}, budget):
                    break
                got: Any = None
                while True:
                    msg = p.frame(budget)
                    if msg is None or msg is UNREADABLE:
                        got = msg
                        break
                    t = msg.get("t")
                    if t == "start" and msg.get("i") == i:
                        out.running = i
                    elif t == "case" and msg.get("i") == i:
                        got = msg
                        break
                    elif t in ("violation", "tamper", "fatal"):
                        fatal = _fatal(msg)
                        break
                if got is None:
                    break
                # An unreadable frame answers the case it arrived for: that case scores 0.
                out.results[i] = (
                    CaseError(BAD_REPLY, "", "") if got is UNREADABLE else _case_result(got.get("out"))
                )
                out.running = None
            else:
                if p.send({"end": True}, budget):
                    msg = p.frame(budget)
                    while isinstance(msg, dict) and msg.get("t") in ("case", "start"):  # stale or forged
                        msg = p.frame(budget)
                    finished = isinstance(msg, dict) and msg.get("t") == "done"
        over = budget.over()
        if finished or out.import_error is not None or findings:  # the worker waits for us to hang up: read
            p.usage()  # its CPU time now (bwrap does not pass its children's on when it exits)
        code, sig, killed = p.finish(budget if not finished else _Budget(p, math.inf, 5.0))
        out.elapsed = time.monotonic() - start
        out.cpu, out.stalled = p.cpu, budget.stalled
        out.output = bytes(p.out).decode("utf-8", "replace")
        out.output_bytes = p.out_total
        cpu_message = f"stopped by the CPU time limit ({self.timeout:g} s of CPU time)"
        wall_message = (
            f"stopped after the wall-clock limit of {self.wall_limit:g} s (the code waited instead of "
            "computing or finishing)"
        )
        # The kernel's backstops: SIGXCPU at the soft CPU limit, SIGKILL at the hard one.
        kernel_cpu = sig == signal.SIGXCPU or (sig == signal.SIGKILL and p.cpu >= math.ceil(self.timeout) + 1)
        if findings is not None:
            out.status, out.findings = "static", findings
            out.message = "; ".join(f"line {f[0]}: {f[1]}" if f[0] else f[1] for f in findings[:5])
        elif p.flood == "output":
            out.status = "output_flood"
            out.message = f"stopped: printed more than {self.output_cap:,} bytes of output"
        elif p.flood == "result":
            out.status, out.message = "output_flood", "stopped: returned more data than the grader accepts"
        elif p.flood == "frames":
            out.status = "bad_reply"
            out.message = (
                f"the code sent more messages than the grader expects ({p.frame_cap}: frames of its own); "
                "such files score 0"
            )
        elif code == VIOLATION_EXIT or (fatal is not None and fatal[0] == "violation"):
            what = fatal[1] if fatal is not None and fatal[0] == "violation" else "broke a sandbox rule"
            out.status, out.message = "violation", f"the code {what}; sandbox violations score 0"
        elif (killed and not finished and over == "cpu") or kernel_cpu:
            out.status, out.message = "timeout", cpu_message
        elif (killed and not finished) or sig == signal.SIGALRM:  # the child's own wall-clock backstop
            out.status, out.message = "timeout", wall_message
            out.retry = out.stalled >= STALL_RETRY
        elif fatal is not None and fatal[0] == "memory":
            out.status, out.message = "memory", f"ran out of memory (the limit is {self.memory_mb} MiB)"
        elif fatal is not None:
            out.status, out.message = fatal
        elif sig is not None:
            out.status, out.message = "crash", f"the process was killed by {_signal_name(sig)}"
        elif code == FATAL_EXIT:
            out.status, out.message = "exit", "the code stopped the process"
        elif out.import_error is not None:
            out.status = "import_error"
        elif not finished:
            out.status = "exit"
            out.message = f"the process exited (status {code}) before finishing" + (
                " (os._exit or a crash inside the code)" if loaded else " while loading the file"
            )
        if not out.fatal:
            out.running = None
        else:
            out.results = [None] * len(cases)  # nothing of a fatal job is scored
        return out

    def run(
        self,
        jobs: Sequence[Job],
        *,
        on_done: Callable[[int, Outcome], None] | None = None,
        cpu_budget: float | None = None,
    ) -> list[Outcome]:
        """Run jobs in parallel; results in the order of ``jobs`` (``on_done`` as each ends).

        With ``cpu_budget``, a job whose group (``Job.group``, a submission) has already used
        that many CPU seconds in its other jobs is not run: its outcome is ``"budget"``. A group
        therefore costs at most ``cpu_budget`` plus what its jobs already running use (each at
        most ``timeout``).
        """
        results: list[Outcome | None] = [None] * len(jobs)
        spent: dict[str, float] = {}
        lock = threading.Lock()

        def one(i: int) -> None:
            group = jobs[i].group
            with lock:
                over = cpu_budget is not None and group is not None and spent.get(group, 0.0) >= cpu_budget
            try:
                if over:
                    results[i] = Outcome(
                        "budget",
                        f"not run: the submission had used up its CPU budget ({cpu_budget:g} s of CPU "
                        "time for all its files) before this file",
                    )
                else:
                    results[i] = self.run_one(jobs[i])
            except Exception as exc:  # a grader bug must not lose the other students' grades
                results[i] = Outcome("grader_error", f"internal grader error: {type(exc).__name__}")
            if group is not None:
                with lock:
                    spent[group] = spent.get(group, 0.0) + results[i].cpu
            if on_done is not None:
                try:
                    on_done(i, results[i])
                except Exception:  # the caller's bookkeeping must not lose the other jobs: noted, not raised
                    self.callback_errors += 1

        with ThreadPoolExecutor(max_workers=self.workers) as ex:
            list(ex.map(one, range(len(jobs))))
        return [r if r is not None else Outcome("grader_error", "not run") for r in results]


def _isolation():
    return isolation


# What a worker may say about a violation: a choice among the grader's own phrases.
_SAFE_WHAT = {"reads a file", "writes a file", "lists a folder"}


def _fatal(msg: dict) -> tuple[str, str]:
    t = msg.get("t")
    if t == "tamper":
        return "violation", "modified numpy or the grader (monkeypatching)"
    if t == "violation":
        what = str(msg.get("what", ""))
        verb, _, name = what.partition(" ")
        if what in _SAFE_WHAT:
            return "violation", what
        if verb == "imports" and name in _worker.FORBIDDEN_IMPORTS:
            return "violation", what
        if verb == "calls" and (name in _worker._DENIED_EVENTS or name.split(".")[0] in ("ctypes", "socket")):
            return (
                "violation",
                f"calls {name}" if name in _worker._DENIED_EVENTS else f"calls {name.split('.')[0]}",
            )
        rewritten = ("__code__", "__globals__", "__defaults__", "__kwdefaults__")
        if verb == "rewrites" and name in (
            *(f"{a} of a function" for a in rewritten),
            *(f"{a} of a function the grader may run" for a in rewritten),
        ):
            return "violation", what
        return "violation", "broke a sandbox rule"
    if msg.get("kind") == "memory":
        return "memory", "ran out of memory"
    return "exit", "the code called sys.exit or raised KeyboardInterrupt"


def _case_result(payload: Any) -> Any:
    """One case's outputs from its reply; whatever cannot be read is the job's fault."""
    try:
        value = decode(payload)
    except Exception:  # ValueError, but also RecursionError, MemoryError...: never the grader's
        return CaseError(BAD_REPLY, "", "")
    if isinstance(value, dict) and "error" in value and isinstance(value["error"], dict):
        e = value["error"]
        return CaseError(
            str(e.get("type", "Exception"))[:80],
            str(e.get("message", ""))[:300],
            str(e.get("where", ""))[:120],
        )
    if isinstance(value, dict) and "ok" in value:
        return value["ok"]
    return CaseError(BAD_REPLY, "", "")


def _signal_name(sig: int) -> str:
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"

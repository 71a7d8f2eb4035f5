"""Grading: build the cases (once per seed), run every submission's files in the sandbox, judge.

``check`` mode runs the public cases of every check and explains each failure in full (the input,
what was expected, what came back). ``grade`` mode adds the same checks on hidden inputs drawn
from the instructor's secret seed, plus hidden-only checks; a check scores its points only if
every case passes, and the feedback of a hidden case names the check but not its inputs.
"""

from __future__ import annotations

import hashlib
import os
import stat
import threading
import unicodedata
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _worker
from ._worker import encode
from .checks import EXERCISES
from .sandbox import GRADER_ERROR_TYPES, CaseError, Job, Outcome, Sandbox, _case_result, scrub
from .spec import Case, Check, Exercise, Failure, draw_replay, key_entropy
from .static import Finding

__all__ = ["CheckResult", "ExerciseResult", "Suite", "grade_file", "grade_folders", "run_trusted"]

PUBLIC_SEED = "qlearn-edu public checks v1"
MAX_SOURCE_BYTES = 200_000  # solutions are about 1 kB; the parent parses what it reads (~100 MiB here)
HARD_LINK = "a hard link (one file under several names, perhaps another student's)"
SHARED_INODE = "the same file as another submission's (one inode under two paths)"


def seed_entropy(seed: str | int) -> int:
    """A secret of any form (text or number) as 128 bits of entropy for ``SeedSequence``."""
    return int.from_bytes(hashlib.sha256(str(seed).encode()).digest()[:16], "big")


@dataclass
class CheckResult:
    """The score of one check of one file, with the feedback a student may see."""

    exercise: str
    check: str
    title: str
    points: float
    max_points: float
    visibility: str  # "public" (check mode, or grade mode with public cases) or "hidden"
    feedback: str = ""

    @property
    def passed(self) -> bool:
        return self.points == self.max_points


@dataclass
class ExerciseResult:
    """One exercise of one submission."""

    exercise: Exercise
    path: Path | None
    checks: list[CheckResult] = field(default_factory=list)
    status: str = "ok"
    message: str = ""
    output: str = ""
    elapsed: float = 0.0

    not_started: bool = False  # every case raised NotImplementedError: the stub, untouched
    digest: str = ""  # sha256 of the file graded ("" if none): a re-run regrades changed files
    cpu: float | None = None  # CPU seconds of its sandbox (None: not run); for course staff only

    @property
    def points(self) -> float:
        return float(sum(c.points for c in self.checks))

    @property
    def max_points(self) -> float:
        return float(sum(c.max_points for c in self.checks))


@dataclass
class _Planned:
    check: Check
    public: list[Case]
    hidden: list[Case]


class Suite:
    """The cases of every exercise for one seed (built once, shared by all submissions)."""

    def __init__(self, *, secret: str | int | None = None, exercises: Sequence[Exercise] = EXERCISES) -> None:
        self.secret = secret
        self.exercises = tuple(exercises)
        self._plans: dict[str, list[_Planned]] = {}
        self._encoded: dict[str, tuple[list[dict], list]] = {}

    def plan(self, ex: Exercise) -> list[_Planned]:
        if ex.key not in self._plans:
            plans = []
            for i, check in enumerate(ex.checks):
                if self.secret is None and check.hidden_only:
                    continue
                public = [] if check.hidden_only else check.build(_rng(PUBLIC_SEED, ex.key, i), False)
                hidden = [] if self.secret is None else check.build(_rng(self.secret, ex.key, i), True)
                if hidden:  # a check scores only if all its cases pass: replaying the hidden ones
                    for case in public:  # suffices (and halves what replays cost a class)
                        case.call.pop("replay", None)
                for j, case in enumerate(hidden):  # from the secret, not from what the file can read
                    if "replay" in case.call:
                        draw_replay(case, _rng(self.secret, f"{ex.key} replay", 1000 * i + j))
                plans.append(_Planned(check, public, hidden))
            self._plans[ex.key] = plans
        return self._plans[ex.key]

    def words(self, ex: Exercise) -> frozenset[str]:
        """The dict keys of an output that are the grader's own (kept when outputs are scrubbed)."""
        names = {k for c in self._flat(ex) for k in c.call.get("state", {})}
        return frozenset({"snaps", "returns", "replay", *names})

    def job(
        self, ex: Exercise, source: str, filename: str, group: str | None = None, *, scan: bool = False
    ) -> Job:
        """The job of one file: every public case first, then every hidden one (after the static
        scan, run in the job before the file, with ``scan``).

        Public before hidden means that nothing the code says about a public case (shown in
        detail) can depend on a hidden input; :meth:`order` maps positions back.
        """
        if ex.key not in self._encoded:  # every submission gets the same cases: encode them once
            calls = [self._flat(ex)[j].call for j in self.order(ex)]
            self._encoded[ex.key] = (calls, [encode(c) for c in calls])
        calls, encoded = self._encoded[ex.key]
        return Job(
            source=source,
            filename=filename,
            module=ex.module,
            cases=calls,
            encoded=encoded,
            group=group,
            scan=scan,
            replay=[k for k, c in enumerate(calls) if "replay" in c],
        )

    def _flat(self, ex: Exercise) -> list[Case]:
        return [c for p in self.plan(ex) for c in (*p.public, *p.hidden)]

    def order(self, ex: Exercise) -> list[int]:
        """``order[k]`` is the index (in plan order) of the case the job runs ``k``-th."""
        public, hidden, j = [], [], 0
        for p in self.plan(ex):
            public += range(j, j + len(p.public))
            j += len(p.public)
            hidden += range(j, j + len(p.hidden))
            j += len(p.hidden)
        return public + hidden


def _rng(seed: str | int, key: str, index: int) -> np.random.Generator:
    return np.random.default_rng([seed_entropy(seed), key_entropy(key), index])


def read_source(path: Path, limit: int = MAX_SOURCE_BYTES) -> tuple[str | None, str]:
    """The text of a submission file, read safely: ``(text, "")`` or ``(None, why not)``.

    The file is opened with ``O_NOFOLLOW`` (a symlink to another student's file is refused, not
    followed), must be a regular file (no FIFO that blocks, no device) with one name (a hard
    link to another student's file is refused too: nothing tells which name is the owner's),
    and at most ``limit`` + 1 bytes are read. A UTF-8 byte-order mark (Windows editors) is
    accepted.
    """
    text, why, _ = _read(path, limit)
    return text, why


def _read(path: Path, limit: int = MAX_SOURCE_BYTES) -> tuple[str | None, str, tuple[int, int] | None]:
    """:func:`read_source`, and the file's identity ``(st_dev, st_ino)`` when it was opened."""
    flags = (
        os.O_RDONLY
        | getattr(os, "O_NOFOLLOW", 0)
        | getattr(os, "O_NONBLOCK", 0)
        | getattr(os, "O_CLOEXEC", 0)
    )
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if os.path.islink(path):
            return None, f"{path.name} is a symbolic link (submit the file itself)", None
        return None, f"cannot read {path.name}: {exc.strerror or exc}", None
    try:
        st = os.fstat(fd)
        ident = (st.st_dev, st.st_ino)
        if not stat.S_ISREG(st.st_mode):
            return None, f"{path.name} is not a regular file", ident
        if st.st_nlink > 1:
            return None, f"{path.name} is {HARD_LINK} (submit the file itself)", ident
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, limit + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        return None, f"cannot read {path.name}: {exc.strerror or exc}", None
    finally:
        os.close(fd)
    if size > limit:
        return None, f"{path.name} is larger than {limit // 1000} kB", ident
    try:
        return b"".join(chunks).decode("utf-8-sig"), "", ident
    except UnicodeDecodeError:
        return None, f"{path.name} is not UTF-8 text", ident


def run_trusted(ex: Exercise, source: str, call: dict) -> object:
    """What the sandbox would hand a case's judge for ``call``, computed in this process.

    For trusted code only (the reference solutions: measuring the checks' false-failure rates,
    testing the judges): the source runs here, unconfined, through the same wire format as a
    sandboxed job's reply, so the judge sees exactly what grading would show it.
    """
    import random
    import types

    code = compile(source, ex.filename, "exec", dont_inherit=True)

    def load() -> types.ModuleType:
        module = types.ModuleType(ex.module)
        exec(code, module.__dict__)
        return module

    case = _worker.decode(encode(call))
    try:
        out = {"ok": _worker.run_any(load, None if case.get("fresh_module") else load(), case, np, random)}
    except _worker.GeneratorSet:  # as the worker answers it
        out = {"error": _worker._grader_error(_worker.GENERATOR_SET)}
    resume = out["ok"].pop("resume", None) if "ok" in out else None
    if "replay" in case and "ok" in out:  # the sandbox's second process (Sandbox._replay), here in this one
        # Its in-place arguments untouched, its starting point through the wire format, as there.
        again = _worker.replay_case(_worker.decode(encode(call)), _worker.decode(encode(resume)))
        out["ok"]["replay"] = (
            None if again is None else _worker.run_any(load, None, again, np, random)["replay"]
        )
    body = _worker.frame({"t": "case", "i": 0, "out": encode(out)})[4:]
    return _case_result(_worker.parse_frame(body)["out"])


def _present(path: Path | None) -> bool:
    """Whether ``path`` names something in the folder (a symlink counts: it is then refused)."""
    if path is None:
        return False
    try:
        os.lstat(path)
    except OSError:
        return False
    return True


def _zero(
    ex: Exercise, plans: list[_Planned], path: Path | None, status: str, message: str, output: str = ""
) -> ExerciseResult:
    res = ExerciseResult(ex, path, status=status, message=message, output=output)
    for p in plans:
        res.checks.append(
            CheckResult(
                ex.key,
                p.check.name,
                p.check.title,
                0.0,
                float(p.check.points),
                "hidden" if p.check.hidden_only else "public",
                message,
            )
        )
    return res


def _static_zero(
    ex: Exercise, plans: list[_Planned], path: Path | None, findings: list[Finding], *, secret: bool
) -> ExerciseResult:
    """The zero of a file the static scan refused (in grade mode without any name the student chose)."""
    shown = [f.safe() if secret else f for f in findings]
    listed = "; ".join(str(f) for f in shown[:5]) + ("; ..." if len(findings) > 5 else "")
    status = "syntax_error" if findings[0].message.startswith("syntax error") else "violation"
    msg = (
        f"the file does not compile: {listed}"
        if status == "syntax_error"
        else f"the file was not run: {listed} (such files score 0)"
    )
    return _zero(ex, plans, path, status, msg)


def _judge(case: Case, got: object) -> Failure | None:
    try:
        return case.judge(got)
    except Exception as exc:  # an unexpected shape of output must not crash the grader
        return Failure("the output could not be compared with the reference", f"{type(exc).__name__}: {exc}")


def _score(ex: Exercise, plans: list[_Planned], path: Path, outcome: Outcome) -> ExerciseResult:
    if outcome.status == "import_error":
        err = outcome.import_error
        msg = f"the file failed to load: {err.text() if err else 'unknown error'}"
        res = _zero(ex, plans, path, "import_error", msg, outcome.output)
        res.elapsed, res.cpu = outcome.elapsed, outcome.cpu
        return res
    if outcome.fatal:
        msg = outcome.message
        running = _running_check(plans, outcome.running)
        if running is not None:
            msg += f" (while running check '{running}')"
        res = _zero(ex, plans, path, outcome.status, msg, outcome.output)
        res.elapsed = outcome.elapsed
        res.cpu = None if outcome.status == "budget" else outcome.cpu
        return res
    res = ExerciseResult(ex, path, output=outcome.output, elapsed=outcome.elapsed, cpu=outcome.cpu)
    if outcome.results and all(
        isinstance(r, CaseError) and r.type == "NotImplementedError" for r in outcome.results
    ):
        res.not_started = True
        res.message = "not started: every function still raises NotImplementedError"
        for p in plans:
            visibility = "hidden" if p.check.hidden_only or not p.public else "public"
            res.checks.append(
                CheckResult(
                    ex.key,
                    p.check.name,
                    p.check.title,
                    0.0,
                    float(p.check.points),
                    visibility,
                    "not started (raises NotImplementedError)",
                )
            )
        return res
    k = 0
    for p in plans:
        feedback, ok = "", True
        for i, case in enumerate(p.public):
            bad = _judge(case, outcome.results[k + i])
            if bad is not None and ok:
                ok = False
                head = bad.detail if bad.detail.startswith(bad.summary) else bad.summary
                feedback = (
                    f"fails on the public case {i + 1} of {len(p.public)}: {head}\n    input: {case.show}"
                )
                if bad.detail and head is not bad.detail:
                    feedback += f"\n    {bad.detail}"
        k += len(p.public)
        hidden_failures = []
        for i, case in enumerate(p.hidden):
            got = outcome.results[k + i]
            bad = _judge(case, got)
            if bad is not None:
                # Not which exception: the class is the code's choice among dozens, so naming it
                # would report a few bits of a hidden input (red team 8).
                own = isinstance(got, CaseError) and got.type not in GRADER_ERROR_TYPES
                hidden_failures.append((i, "raised an exception" if own else bad.summary))
        k += len(p.hidden)
        if ok and hidden_failures:
            ok = False
            i, summary = hidden_failures[0]
            feedback = (
                f"fails on {len(hidden_failures)} of {len(p.hidden)} hidden case(s) "
                f"(inputs not shown): {summary} on hidden case {i + 1}"
            )
        res.checks.append(
            CheckResult(
                ex.key,
                p.check.name,
                p.check.title,
                float(p.check.points) if ok else 0.0,
                float(p.check.points),
                "hidden" if p.check.hidden_only or (not p.public) else "public",
                feedback,
            )
        )
    return res


def _running_check(plans: list[_Planned], running: int | None) -> str | None:
    if running is None:
        return None
    k = 0
    for p in plans:
        k += len(p.public) + len(p.hidden)
        if running < k:
            return p.check.name
    return None


def grade_file(
    path: Path | str, *, suite: Suite, sandbox: Sandbox, exercise: Exercise | None = None
) -> ExerciseResult:
    """Grade one exercise file (its exercise found from its name unless given)."""
    return grade_many([(Path(path), exercise)], suite=suite, sandbox=sandbox)[0]


def exercise_for(path: Path) -> Exercise | None:
    """The exercise whose file name matches ``path`` (``ex03_epsilon_greedy.py``, or ``ex03*.py``)."""
    for ex in EXERCISES:
        if path.name == ex.filename:
            return ex
    for ex in EXERCISES:
        if path.name.startswith(ex.key) and path.suffix == ".py":
            return ex
    return None


def grade_many(
    items: Iterable[tuple[Path | None, Exercise | None]],
    *,
    suite: Suite,
    sandbox: Sandbox,
    on_done: Callable[[], None] | None = None,
    on_result: Callable[[int, ExerciseResult], None] | None = None,
    static: bool = True,
    groups: Sequence[str] | None = None,
    cpu_budget: float | None = None,
) -> list[ExerciseResult]:
    """Grade many (file, exercise) pairs in parallel; a missing file (None) scores 0.

    ``on_result(n, result)`` is called as each item is graded (from worker threads, one call at
    a time), so a caller can save results as they arrive. In grade mode (a secret seed), nothing
    the student's code produced as text reaches a result (see :func:`.sandbox.scrub`).
    ``static=False`` skips the static scan (for tests of the sandbox's own layers).
    ``groups[n]`` names the submission of item ``n``: with ``cpu_budget`` (CPU seconds), a
    submission's files after it used up its budget score 0 without running (see
    :meth:`.Sandbox.run`). Files that are hard links, or one file under the paths of two
    submissions, are refused (both of them: the owner cannot be told from the file).
    """
    items = list(items)
    if groups is not None and len(groups) != len(items):
        raise ValueError(f"groups has {len(groups)} entries for {len(items)} items")
    results: list[ExerciseResult | None] = [None] * len(items)
    jobs: list[Job] = []
    job_of: list[int] = []
    lock = threading.Lock()

    digests: dict[int, str] = {}

    def finished(n: int, res: ExerciseResult) -> None:
        with lock:
            res.digest = digests.get(n, "")
            results[n] = res
            if on_result is not None:
                on_result(n, res)
            if on_done is not None:
                on_done()

    for n, (path, ex) in enumerate(items):
        ex = ex if ex is not None else (exercise_for(path) if path is not None else None)
        if ex is None:
            raise ValueError(
                f"{path}: not an exercise file (expected one of {', '.join(e.filename for e in EXERCISES)})"
            )
        items[n] = (path, ex)
    read: dict[int, tuple[str | None, str, tuple[int, int] | None]] = {}
    paths_of: dict[tuple[int, int], set[str]] = {}
    for n, (path, _ex) in enumerate(items):
        if _present(path):
            read[n] = _read(path)
            if read[n][2] is not None:
                paths_of.setdefault(read[n][2], set()).add(os.path.abspath(path))
    for n, (path, ex) in enumerate(items):
        plans = suite.plan(ex)
        if not _present(path):
            finished(n, _zero(ex, plans, path, "missing", f"{ex.filename} is missing from the submission"))
            continue
        source, problem, ident = read[n]
        if source is not None and ident is not None and len(paths_of[ident]) > 1:  # e.g. a bind mount
            source, problem = None, f"{path.name} is {SHARED_INODE}"
        if source is None:
            status = "hard_link" if HARD_LINK in problem or SHARED_INODE in problem else "unreadable"
            finished(n, _zero(ex, plans, path, status, problem))
            continue
        digests[n] = hashlib.sha256(source.encode()).hexdigest()
        jobs.append(
            suite.job(ex, source, ex.filename, groups[n] if groups is not None else None, scan=static)
        )
        job_of.append(n)

    def done(i: int, outcome: Outcome) -> None:
        n = job_of[i]
        path, ex = items[n]
        try:
            if outcome.status == "static":
                findings = [Finding(*f) for f in outcome.findings or [(0, "the static scan failed", "")]]
                res = _static_zero(ex, suite.plan(ex), path, findings, secret=suite.secret is not None)
            else:
                res = _score(ex, suite.plan(ex), path, _in_plan_order(suite, ex, outcome))
        except Exception as exc:  # never lose a grade to a grader bug: record it as such
            res = _zero(
                ex, suite.plan(ex), path, "grader_error", f"internal grader error: {type(exc).__name__}"
            )
        if suite.secret is not None:
            res.output = ""  # prints may carry hidden inputs: never part of a graded report
        outcome.results = []  # scored: its decoded replies (up to 16 MiB) need not live to the run's end
        finished(n, res)

    sandbox.run(jobs, on_done=done, cpu_budget=cpu_budget)
    return [r for r in results if r is not None]


def _in_plan_order(suite: Suite, ex: Exercise, outcome: Outcome) -> Outcome:
    """The outcome with results back in plan order (and, in grade mode, scrubbed of text)."""
    order = suite.order(ex)
    if len(outcome.results) == len(order):
        back: list = [None] * len(order)
        for k, j in enumerate(order):
            back[j] = outcome.results[k]
        outcome.results = back
    if outcome.running is not None and 0 <= outcome.running < len(order):
        outcome.running = order[outcome.running]
    if suite.secret is not None:
        words = suite.words(ex)
        outcome.results = [scrub(r, words) for r in outcome.results]
        if outcome.import_error is not None:
            outcome.import_error = outcome.import_error.safe()
    return outcome


def submission_name(folder: Path | str) -> str:
    """The name a submission folder is graded and reported under: its own name, with what a
    report or a terminal cannot show as it is written out: a byte that is not UTF-8 as ``\\xNN``,
    a control or format character (an escape sequence, a bidi override) as ``\\uNNNN`` (beyond
    the Basic Multilingual Plane ``\\UNNNNNNNN``), and a backslash doubled, so that no two folder
    names give the same name."""
    out = []
    for ch in Path(folder).resolve().name:
        if ch == "\\":
            out.append("\\\\")
        elif "\udc80" <= ch <= "\udcff":  # a byte that is not UTF-8 (surrogateescape)
            out.append(f"\\x{ord(ch) - 0xDC00:02x}")
        elif unicodedata.category(ch).startswith("C"):  # \\u and four digits, \\U and eight
            out.append(f"\\u{ord(ch):04x}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08x}")
        else:
            out.append(ch)
    return "".join(out)


def submission_items(folder: Path, exercises: Sequence[Exercise]) -> list[tuple[Path | None, Exercise]]:
    """The (file, exercise) pairs of one submission folder (None for a missing file)."""
    out: list[tuple[Path | None, Exercise]] = []
    for ex in exercises:
        path = folder / ex.filename
        out.append((path if _present(path) else None, ex))
    return out


def grade_folders(
    folders: Sequence[Path | str],
    *,
    suite: Suite,
    sandbox: Sandbox,
    on_done: Callable[[], None] | None = None,
    on_submission: Callable[[str, list[ExerciseResult]], None] | None = None,
    cpu_budget: float | None = None,
) -> dict[str, list[ExerciseResult]]:
    """Grade every exercise of every submission folder: ``{submission name: results}``.

    ``on_submission(name, results)`` is called as soon as all of one submission is graded.
    ``cpu_budget`` bounds the CPU seconds of one submission (see :func:`grade_many`).
    """
    items, owners = [], []
    for folder in folders:
        folder = Path(folder)
        for item in submission_items(folder, suite.exercises):
            items.append(item)
            owners.append(submission_name(folder))
    out: dict[str, list[ExerciseResult]] = {submission_name(f): [] for f in folders}
    left = {name: owners.count(name) for name in out}
    partial: dict[str, dict[int, ExerciseResult]] = {name: {} for name in out}

    def arrived(n: int, res: ExerciseResult) -> None:
        owner = owners[n]
        partial[owner][n] = res
        left[owner] -= 1
        if left[owner] == 0 and on_submission is not None:
            on_submission(owner, [partial[owner][k] for k in sorted(partial[owner])])

    results = grade_many(
        items,
        suite=suite,
        sandbox=sandbox,
        on_done=on_done,
        on_result=arrived,
        groups=owners,
        cpu_budget=cpu_budget,
    )
    for owner, res in zip(owners, results, strict=True):
        out[owner].append(res)
    return out

"""How an exercise is described: checks made of cases, each judged in the trusted parent.

A :class:`Check` is worth points and builds its cases from a random generator (a fixed public
seed for ``qlearn-edu check``, the instructor's secret seed for hidden cases). A :class:`Case`
holds the plain-data instructions the sandbox child runs (a sequence of calls of one student
function) and the judge that compares what came back with the reference, computed here in the
parent. A check passes when every one of its cases passes.

An :class:`Exercise` is a folder (see :mod:`qlearn_edu.grading.units`): ``exercise.py`` (its
title and checks), ``stub.py`` (what students get), ``solution.py`` (the reference solution)
and optionally ``cases/*.json`` (hand-computed cases as data, read by :func:`data_check`).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._worker import Opaque
from .sandbox import CaseError
from .stats import chi2_sf

__all__ = [
    "Case",
    "Check",
    "Exercise",
    "Failure",
    "Rng",
    "array_failure",
    "chi2_sf",
    "data_check",
    "draw_replay",
    "fmt",
    "fresh_calls",
    "key_entropy",
    "reference_solution",
    "replayed",
    "rng_dependence_case",
    "sequence_case",
    "shape_failure",
]


@dataclass(frozen=True)
class Failure:
    """Why a case failed: ``summary`` is safe to show for a hidden case (no inputs, no numbers);
    ``detail`` says on what input, what was expected and what came back (public cases only)."""

    summary: str
    detail: str = ""


@dataclass
class Case:
    """One case: ``call`` goes to the child; ``judge(output)`` runs in the parent."""

    call: dict
    judge: Callable[[Any], Failure | None]
    show: str


@dataclass(frozen=True)
class Check:
    """A named property of the student's code worth ``points``.

    ``build(rng, hidden)`` returns the cases: with ``hidden=False`` the public ones (students see
    them and their expected values), with ``hidden=True`` new inputs of the same kind drawn from
    the instructor's seed. ``hidden_only`` checks are extra cases that only grading runs.
    """

    name: str
    title: str
    points: float
    build: Callable[[np.random.Generator, bool], list[Case]]
    hidden_only: bool = False


@dataclass(frozen=True)
class Exercise:
    """One exercise: its key, the file students hand in, the functions it must define, its
    checks, and the folder it was loaded from (``stub.py``, ``solution.py`` live there)."""

    key: str
    filename: str
    title: str
    functions: tuple[str, ...]
    checks: tuple[Check, ...]
    summary: str = ""
    folder: Path | None = None

    @property
    def module(self) -> str:
        return self.filename.removesuffix(".py")

    def max_points(self, *, hidden: bool) -> float:
        return float(sum(c.points for c in self.checks if hidden or not c.hidden_only))

    @property
    def stub_path(self) -> Path:
        """The student's starting file (``stub.py`` beside ``exercise.py``)."""
        if self.folder is None:
            raise ValueError(f"exercise {self.key} has no folder, so no stub.py")
        return self.folder / "stub.py"

    @property
    def solution_path(self) -> Path | None:
        """The reference solution (``solution.py``), or None when the folder has none."""
        path = None if self.folder is None else self.folder / "solution.py"
        return path if path is not None and path.is_file() else None

    def stub_text(self) -> str:
        return self.stub_path.read_text(encoding="utf-8")


def key_entropy(key: str) -> int:
    """The number that keys an exercise's random streams: ``NN`` for a key ``exNN`` (the streams
    the package's exercises always had), otherwise 64 bits of a hash of the key."""
    m = re.fullmatch(r"ex(\d+)", key)
    if m:
        return int(m.group(1))
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "big")


@dataclass(frozen=True)
class Rng:
    """A template item: the child passes a fresh ``np.random.Generator(PCG64(seed))``."""

    seed: int


# ---------------------------------------------------------------------------------------------
# Formatting and comparing
# ---------------------------------------------------------------------------------------------


FMT_THRESHOLD = 200  # arrays larger than this are summarised (NumPy's threshold, used below)
FMT_ENTRIES = 50  # the entries fmt shows of an array NumPy cannot summarise
FMT_ITEMS = 100  # the items it shows at most of a list or tuple


def fmt(x: Any, limit: int = 600, *, prefix: str | None = None) -> str:
    """A short readable form of a value: one line that pastes back as a Python literal, or with
    ``prefix`` (the text before it on its line) a table aligned under its first row."""
    if isinstance(x, CaseError):
        return x.text()
    if (
        isinstance(x, np.ndarray)
        and x.size > FMT_THRESHOLD
        and math.prod(min(d, 6) for d in x.shape) > FMT_THRESHOLD
    ):
        # NumPy's summary keeps 3 + 3 entries of each extent, so an array whose extents are all
        # small (933 120 booleans shaped (6, 6, 6, 6, 6, 6, 5, 4)) is formatted entry by entry:
        # seconds of the grader's CPU for one reply. Show its first entries instead.
        text = f"array of shape {x.shape} starting {fmt(x.reshape(-1)[:FMT_ENTRIES], limit)}"
        return text if len(text) <= limit else text[: limit - 3] + "..."
    if isinstance(x, np.ndarray):
        if prefix is not None and x.ndim >= 2:
            text = np.array2string(x, precision=6, max_line_width=110, threshold=FMT_THRESHOLD, prefix=prefix)
            return text if len(text) <= 4 * limit else text[: 4 * limit - 3] + "..."
        text = np.array2string(x, precision=6, separator=", ", max_line_width=10_000, threshold=FMT_THRESHOLD)
        text = " ".join(text.split())
    elif isinstance(x, float | np.floating):
        text = f"{float(x):.10g}"
    elif isinstance(x, bool | np.bool_):
        text = str(bool(x))
    elif isinstance(x, tuple | list):
        parts, size = [], 0
        for v in x[:FMT_ITEMS]:  # no more items than the text can show
            parts.append(fmt(v, limit))
            size += len(parts[-1]) + 2
            if size > limit:
                break
        more = ", ..." if len(parts) < len(x) else ""
        text = "(" + ", ".join(parts) + more + ("," if len(x) == 1 else "") + ")"
    else:
        text = repr(x)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_float_array(got: Any) -> np.ndarray | None:
    """``got`` as a float array, or None if it is not numeric data."""
    if isinstance(got, Opaque | CaseError | str | dict) or got is None:
        return None
    try:
        arr = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return None
    return arr


def shape_failure(name: str, got: Any, expected: Any) -> Failure | None:
    """None if ``got`` is numeric data of the expected shape, else what is wrong with it."""
    exp = np.asarray(expected, dtype=float)
    arr = as_float_array(got)
    if arr is None:
        what = got.text() if isinstance(got, CaseError) else f"{type(got).__name__} {fmt(got, 80)}"
        return Failure(f"{name} is not an array of numbers", f"expected {name} = {fmt(exp)}, got {what}")
    if arr.shape != exp.shape:
        return Failure(
            f"{name} has the wrong shape",
            f"expected {name} of shape {exp.shape}, got shape {arr.shape}"
            + (f": {fmt(arr)}" if arr.size <= FMT_THRESHOLD else ""),  # else the shape says it all
        )
    return None


def array_failure(
    name: str, got: Any, expected: np.ndarray, *, rtol: float = 1e-9, atol: float = 1e-9
) -> Failure | None:
    """Compare an array (or number) with the expected one; None when they agree."""
    exp = np.asarray(expected, dtype=float)
    bad_shape = shape_failure(name, got, exp)
    if bad_shape is not None:
        return bad_shape
    arr = as_float_array(got)
    bad = ~np.isclose(arr, exp, rtol=rtol, atol=atol, equal_nan=False)
    if not bad.any():
        return None
    idx = tuple(int(i) for i in np.argwhere(bad)[0])
    where = f"{name}[{', '.join(map(str, idx))}]" if idx else name
    detail = f"{where}: expected {exp[idx]:.10g}, got {arr[idx]:.10g}"
    if exp.size > 1:
        lead_e, lead_g = f"      expected {name} = ", f"      got      {name} = "
        detail += f"\n{lead_e}{fmt(exp, prefix=lead_e)}\n{lead_g}{fmt(arr, prefix=lead_g)}"
    return Failure(f"{name} differs from the reference", detail)


# ---------------------------------------------------------------------------------------------
# Building cases
# ---------------------------------------------------------------------------------------------


def _template_item(name: str, state: dict, columns: dict, consts: dict, rng_columns: Sequence[str]) -> dict:
    if name in state:
        return {"state": name}
    if name in rng_columns:
        return {"rngcol": name}
    if name in columns:
        return {"col": name}
    value = consts[name]
    if isinstance(value, Rng):
        return {"rng": int(value.seed)}
    return {"val": value}


@dataclass
class _Seq:
    fn: str
    order: Sequence[str]
    state: dict[str, np.ndarray]
    columns: dict[str, Any] = field(default_factory=dict)
    consts: dict[str, Any] = field(default_factory=dict)


def _step_args(seq: _Seq, k: int, state: dict) -> dict:
    args = {}
    for name in seq.order:
        if name in state:
            args[name] = state[name]
        elif name in seq.columns:
            v = seq.columns[name][k]
            args[name] = v.copy() if isinstance(v, np.ndarray) else (v.item() if hasattr(v, "item") else v)
        else:
            v = seq.consts[name]
            args[name] = v.copy() if isinstance(v, np.ndarray) else v
    return args


def sequence_case(
    fn: str,
    order: Sequence[str],
    *,
    state: dict[str, np.ndarray] | None = None,
    columns: dict[str, Any] | None = None,
    consts: dict[str, Any] | None = None,
    n: int | None = None,
    reference: Callable[..., Any] | None = None,
    record: str = "each",
    returns: bool = False,
    assign: str | None = None,
    show: str,
    describe_step: Callable[[int], str] | None = None,
    compare_returns: Callable[[Any, Any], Failure | None] | None = None,
    judge: Callable[[Any], Failure | None] | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    rng_columns: Sequence[str] = (),
) -> Case:
    """A case that calls ``fn`` ``n`` times with arguments named in ``order``.

    Each argument is a ``state`` array (the same object on every call, so in-place updates
    accumulate; snapshots after each call or after the last are sent back), a ``columns`` entry
    (its k-th element on call k; for ``rng_columns`` a fresh generator seeded with it) or a
    ``consts`` value (a fresh copy on every call; ``Rng(seed)`` for one generator shared by
    every call). Unless a custom ``judge`` is given, ``reference(**args)`` is run here on the
    same inputs and the snapshots (and, with ``returns``, the return values) must agree.
    """
    seq = _Seq(fn, order, dict(state or {}), dict(columns or {}), dict(consts or {}))
    if n is None:
        n = len(next(iter(seq.columns.values()))) if seq.columns else 1
    record_idx = list(range(n)) if record == "each" else [n - 1]
    call = {
        "fn": fn,
        "state": {
            k: np.array(v, copy=True) if isinstance(v, np.ndarray) else v for k, v in seq.state.items()
        },
        "columns": seq.columns,
        "template": [_template_item(name, seq.state, seq.columns, seq.consts, rng_columns) for name in order],
        "n": n,
        "record": record_idx,
        "returns": returns,
    }
    if assign is not None:
        call["assign"] = assign
    if judge is not None:
        return Case(call, judge, show)
    if reference is None:
        raise ValueError("a sequence case needs a reference or a judge")
    # The reference, here in the trusted parent, on the same inputs.
    ref_state = {k: np.array(v, copy=True) if isinstance(v, np.ndarray) else v for k, v in seq.state.items()}
    snaps: dict[str, list[np.ndarray]] = {k: [] for k in ref_state}
    rets = []
    for k in range(n):
        ret = reference(**_step_args(seq, k, ref_state))
        if assign is not None:
            ref_state[assign] = ret
        rets.append(ret)
        if k in record_idx:
            for name, arr in ref_state.items():
                snaps[name].append(np.array(arr, copy=True))

    def step_text(j: int) -> str:
        k = record_idx[j]
        if describe_step is not None:
            return describe_step(k)
        return f"after call {k + 1}" if n > 1 else "after the call"

    def default_judge(got: Any) -> Failure | None:
        if isinstance(got, CaseError):
            return Failure(got.text(detail=False), got.text())
        if not isinstance(got, dict) or not isinstance(got.get("snaps"), dict):
            return Failure("malformed output", "")
        for name, exp_list in snaps.items():
            got_list = got["snaps"].get(name)
            if not isinstance(got_list, list | tuple) or len(got_list) != len(exp_list):
                return Failure(f"{name} was not recorded", "")
            for j, (g, e) in enumerate(zip(got_list, exp_list, strict=True)):
                bad = array_failure(name, g, e, rtol=rtol, atol=atol)
                if bad is not None:
                    unchanged = j == 0 and np.array_equal(as_float_array(g), call["state"][name])
                    hint = (
                        " (not updated in place?)"
                        if unchanged and not np.array_equal(e, call["state"][name])
                        else ""
                    )
                    return Failure(bad.summary + hint, f"{step_text(j)}: {bad.detail}" + hint)
        if returns and compare_returns is not None:
            got_rets = got.get("returns")
            if not isinstance(got_rets, list | tuple | np.ndarray) or len(got_rets) != n:
                return Failure("return values missing", "")
            for k in range(n):
                bad = compare_returns(got_rets[k], rets[k])
                if bad is not None:
                    where = (
                        describe_step(k) if describe_step is not None else (f"call {k + 1}" if n > 1 else "")
                    )
                    return Failure(bad.summary, (where + ": " if where else "") + bad.detail)
        return None

    return Case(call, default_judge, show)


def _distinct(rng: np.random.Generator, k: int) -> np.ndarray:
    """``k`` different seeds in [0, 2**31)."""
    while True:
        seeds = rng.integers(2**31, size=k)
        if np.unique(seeds).size == k:
            return seeds


def fresh_calls(rng: np.random.Generator, pairs: int) -> tuple[np.ndarray, list[int]]:
    """The seeds of the ``rng`` argument and of the global generators for ``4 * pairs`` calls,
    each run in a fresh instance of the module: in group ``j`` the calls have rng seeds
    ``(a, b, a, b)`` and global seeds ``(g, g, h, h')``. A function of its ``rng`` alone
    returns the same for calls 1 and 3 (and 2 and 4), and independent draws for calls 1 and 2;
    one that draws from the global state or repeats a memo returns the same for calls 1 and 2
    (see :func:`rng_dependence_case`)."""
    ab = _distinct(rng, 2 * pairs).reshape(pairs, 2)
    g = _distinct(rng, 3 * pairs).reshape(pairs, 3)
    seeds = np.stack([ab[:, 0], ab[:, 1], ab[:, 0], ab[:, 1]], axis=1).reshape(-1)
    glob = np.stack([g[:, 0], g[:, 0], g[:, 1], g[:, 2]], axis=1).reshape(-1)
    return seeds, [int(v) for v in glob]


RNG_WARMUP = 3  # calls each fresh instance makes before the one judged (see _worker._run_fresh)


def rng_dependence_case(
    fn: str,
    order: Sequence[str],
    consts: dict[str, Any],
    rng: np.random.Generator,
    *,
    pairs: int,
    answers: Callable[[Any, int], tuple[np.ndarray | None, Failure | None]],
    independent: Callable[[np.ndarray], Failure | None],
    show: str,
) -> Case:
    """A case of ``4 * pairs`` calls of ``fn`` laid out by :func:`fresh_calls`, each in a fresh
    instance of the module, its generator argument (named ``rng`` in ``order``) seeded per call.

    The judge takes the calls' answers (``answers(got, n)`` returns them as an array, or why
    not), fails any group whose calls with generators seeded alike differ (exact: a function of
    ``rng`` alone never does), then hands the ``(pairs, 4)`` answers to ``independent``, which
    judges calls 1 and 2 (different seeds, the global generators in one state) by the law.
    """
    seeds, global_seeds = fresh_calls(rng, pairs)

    def judge(got: Any) -> Failure | None:
        values, bad = answers(got, seeds.size)
        if bad is not None:
            return bad
        calls = values.reshape(pairs, 4)
        differ = np.flatnonzero((calls[:, 0] != calls[:, 2]) | (calls[:, 1] != calls[:, 3]))
        if differ.size:
            j = int(differ[0])
            k = 0 if calls[j, 0] != calls[j, 2] else 1
            return Failure(
                "the result does not depend only on the rng argument",
                f"two calls with generators seeded alike ({seeds[4 * j + k]}) returned {calls[j, k]!r} and "
                f"{calls[j, k + 2]!r} (np.random and random were seeded differently): draw every random "
                "number from rng",
            )
        return independent(calls)

    case = sequence_case(
        fn,
        order,
        columns={"rng": seeds},
        consts=consts,
        returns=True,
        rng_columns=("rng",),
        judge=judge,
        show=f"{pairs} groups of 4 calls {show}, each in a fresh instance of your module: generators "
        f"seeded (a, b, a, b) while np.random and random are seeded (g, g, h, h'), each call after "
        f"{RNG_WARMUP} calls with generators seeded from g, g, h, h'",
    )
    case.call.update(fresh_module=True, global_seeds=global_seeds, warmup=RNG_WARMUP)
    return case


REPLAY_HISTORY = (1, 6)  # calls with another generator before the replay: drawn in [1, 6]
REPLAY_BETWEEN = 0.15  # rate of the replay's calls preceded by a call with another generator
REPLAY_SWAP = 0.05  # rate of the replay's calls before which the generator becomes a copy of itself
REPLAY_CHECKS = 64  # calls after the replay's start at which the first run's generator is checked


def replayed(case: Case) -> Case:
    """``case`` (a sequence case with ``returns`` and one shared ``Rng``) whose calls are made
    a second time, in a process of its own (``Sandbox._replay``: nothing the file did in the
    first can reach it) and a fresh instance of the module, with its generator seeded alike, after an
    unrelated history: a number of calls with another generator drawn from ``REPLAY_HISTORY``,
    more such calls interleaved (rate ``REPLAY_BETWEEN``), and the generator now and then
    replaced by a copy of itself (rate ``REPLAY_SWAP``); see ``_worker._run_replay``. These
    follow from the case's seed.

    The replay starts at a call ``start`` drawn in ``[1, n // 2]`` (for ``n > 1``), from the
    generator's state and the in-place arguments the first run had there (read by the worker):
    a count of calls, even one kept per seed sequence, then starts afresh where the first run's
    did not.

    The judge first judges the first run as ``case`` does, then requires the replay to return
    exactly the same values. Exact, so a correct function never fails it: its answers depend on
    its arguments and the generator's state alone. A function that keeps state across calls
    (copies its previous answer now and then, uses ``rng`` only for its first calls, draws from
    a generator or a memo of its own, keys a memo on the generator object or counts calls per
    seed) answers differently after a different history; so does a memo keyed on the
    generator's state, which starts empty where the replay starts. What it cannot see: answers
    computed from the generator's state by other means than drawing from it, which to any test
    of its outputs is another generator seeded by ``rng``.
    """
    seeds = [t["rng"] for t in case.call["template"] if "rng" in t]
    if not case.call.get("returns") or len(seeds) != 1:
        raise ValueError("replayed needs a sequence case with returns=True and one Rng(seed) argument")
    draw_replay(case, np.random.default_rng([seeds[0], 1]))  # a grade-mode Suite draws again, secretly
    first_judge = case.judge

    def judge(got: Any) -> Failure | None:
        bad = first_judge(got)
        if bad is not None or isinstance(got, CaseError) or "replay" not in case.call:
            return bad  # (a grade-mode Suite drops the public cases' replays: see Suite.plan)
        n, start, history = int(case.call["n"]), case.call["replay"]["start"], case.call["replay"]["history"]
        a = as_float_array(got.get("returns")) if isinstance(got, dict) else None
        a = a[start:] if a is not None and a.ndim else a
        b = as_float_array(got.get("replay")) if isinstance(got, dict) else None
        if b is None and a is not None:
            return Failure(
                "the second run of the same calls could not be made",
                f"it starts at call {start + 1} from the first run's arguments there, which must be plain "
                "numbers or arrays (or the first run stopped before it)",
            )
        if a is None or b is None or a.shape != b.shape:
            return Failure(
                "the second run of the same calls did not return one value per call",
                f"got {fmt(None if b is None else b.shape)} for {fmt(None if a is None else a.shape)}",
            )
        differ = np.flatnonzero(~((a == b) | (np.isnan(a) & np.isnan(b))).reshape(a.shape[0], -1).all(axis=1))
        if not differ.size:
            return None
        k = int(differ[0])
        where = (
            f"calls {start + 1} to {n} were made again in a fresh instance of your module, from the "
            f"generator's state and the arguments of the first run at call {start + 1}"
            if start
            else f"the {n} calls were made again in a fresh instance of your module, with the generator seeded alike"
        )
        return Failure(
            "the same generator gave other answers after other calls",
            f"{where}, after {history} calls with another generator and with such calls in between: "
            f"call {start + k + 1} returned {fmt(b[k])} the second time and {fmt(a[k])} the first. A function "
            "whose random numbers all come from rng answers the same whatever else was called: draw each one "
            "afresh from rng and keep nothing from one call to the next",
        )

    case.judge = judge
    return case


def draw_replay(case: Case, rng: np.random.Generator) -> None:
    """(Re)draw the replay's parameters of a :func:`replayed` case from ``rng``: its unrelated
    history, the other generator's seed, the draws that interleave and swap, the call it starts
    at and the calls at which the first run's generator is checked (``_worker._Drawn``).

    ``replayed`` draws them from the case's own ``rng`` seed, which the file can read from its
    generator (``seed_seq.entropy``): red team 13 computed the checks' calls from it and kept its
    memory in the generator between them. A grade-mode :class:`~.grade.Suite` draws them again
    from the instructor's secret for every hidden case."""
    low, high = REPLAY_HISTORY
    history = int(rng.integers(low, high + 1))
    n = int(case.call["n"])
    replay = {
        "history": history,
        "other": int(rng.integers(2**31)),
        "between": REPLAY_BETWEEN,
        "swap": REPLAY_SWAP,
        "seed": int(rng.integers(2**31)),
        "global": int(rng.integers(2**31)),
        "entropy": int(rng.integers(2**63)),  # the replay generator's seed sequence, if it never spawned
    }
    start = int(rng.integers(1, n // 2 + 1)) if n > 1 else 0  # a replay from call 0 misses a counter
    replay["start"] = start
    # Calls before which (n: after the last) the worker checks the generator again (_Drawn).
    later = np.arange(start + 1, n + 1)
    picks = rng.choice(later, size=min(REPLAY_CHECKS, later.size), replace=False) if start else later[:0]
    replay["checks"] = sorted(int(j) for j in picks)
    if "replay" in case.call:  # drawn again: the old parameters' words go
        case.show = case.show.removesuffix(_replay_words(n, case.call["replay"]))
    case.call["replay"] = replay
    case.show += _replay_words(n, replay)


def _replay_words(n: int, replay: dict) -> str:
    """What a case's ``show`` says of its replay."""
    start, history = replay["start"], replay["history"]
    if start:
        return (
            f"; then calls {start + 1} to {n} again in a fresh instance of your module, from the generator's "
            f"state at call {start + 1}, after {history} unrelated calls"
        )
    return f"; then the same calls again in a fresh instance of your module after {history} unrelated calls"


# ---------------------------------------------------------------------------------------------
# The reference solution, and hand-computed cases written as data
# ---------------------------------------------------------------------------------------------

_SOLUTIONS: dict[tuple[Path, int, int], dict[str, Any]] = {}


def _solution_namespace(folder: Path) -> dict[str, Any]:
    path = folder / "solution.py"
    text = path.read_text(encoding="utf-8")
    key = (path, hashlib.sha256(text.encode()).hexdigest())  # an edited solution.py is read again
    if key not in _SOLUTIONS:
        namespace: dict[str, Any] = {"__name__": f"solution of {folder.name}", "__file__": str(path)}
        exec(compile(text, str(path), "exec"), namespace)
        _SOLUTIONS[key] = namespace
    return _SOLUTIONS[key]


def reference_solution(here: str | Path, name: str) -> Callable[..., Any]:
    """The function ``name`` of the ``solution.py`` beside ``here`` (pass ``__file__``).

    The file is read on the first call, in the trusted parent (it is the author's code, never a
    student's): a check can use the exercise's own reference solution as its ``reference``
    when the package has no function that computes the answer. In a student export there is no
    ``solution.py``: the public cases' calls are answered from the ``answers.json`` the export
    recorded (:mod:`qlearn_edu.grading.answers`).
    """
    from .answers import ANSWERS_FILE, answer, recorded_call

    folder = Path(here).resolve().parent

    def call(*args: Any, **kwargs: Any) -> Any:
        if (folder / "solution.py").is_file():
            fn = _solution_namespace(folder).get(name)
            if not callable(fn):
                raise ValueError(f"{folder / 'solution.py'} defines no function {name}()")
            return recorded_call(folder, name, fn, args, kwargs)
        if (folder / ANSWERS_FILE).is_file():
            return answer(folder, name, args, kwargs)
        raise ValueError(
            f"{folder}: a check uses the reference solution, but there is no solution.py (nor the "
            f"{ANSWERS_FILE} of a student export)"
        )

    call.__name__ = call.__qualname__ = name
    return call


_DATA_FIELDS = {"title", "points", "hidden", "function", "tolerance", "cases"}
_CASE_FIELDS = {"args", "expected", "tolerance", "show"}


def _data_value(where: str, name: str, value: Any) -> Any:
    """A JSON argument as the student's function gets it: lists become arrays (integer arrays
    when every entry is written without a decimal point), ``{"rng": seed}`` a generator."""
    if isinstance(value, dict):
        if set(value) == {"rng"} and isinstance(value["rng"], int) and not isinstance(value["rng"], bool):
            return Rng(int(value["rng"]))
        raise ValueError(
            f"{where}: argument {name!r} is an object {value!r}; allowed: a number, a bool, "
            'a string, null, a list (an array) or {"rng": SEED} (a random generator)'
        )
    if isinstance(value, list):
        try:
            arr = np.asarray(value)
        except ValueError:
            raise ValueError(
                f"{where}: argument {name!r} is a ragged list; arrays need rows of equal length"
            ) from None
        if arr.dtype.kind not in "biuf":
            raise ValueError(f"{where}: argument {name!r} must be a list of numbers or bools, got {value!r}")
        return arr
    return value


def _number(where: str, field_name: str, value: Any, *, positive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{where}: {field_name} must be a finite number, got {value!r}")
    if (value <= 0) if positive else (value < 0):
        raise ValueError(f"{where}: {field_name} must be {'> 0' if positive else '>= 0'}, got {value!r}")
    return float(value)


def data_check(path: str | Path, signatures: dict[str, Sequence[str]]) -> Check:
    """A check read from a JSON file of hand-computed cases (CS188's ``test_cases/`` as data).

    The file holds ``title``, ``points``, optionally ``hidden`` (true: only grading runs it),
    ``function`` (needed when the exercise has several), ``tolerance`` (default 1e-9), and
    ``cases``: a list of ``{"args": {...}, "expected": {...}}``. ``args`` names every parameter
    of the function; ``expected`` gives, for an argument the function must change in place, its
    value after the call, and under ``"return"`` the value it must return. Numbers are compared
    with ``|got - expected| <= tolerance * (1 + |expected|)``. ``signatures`` maps each function
    of the stub to its parameter names (the call passes the arguments in that order).
    """
    path = Path(path)
    where = str(path)
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{where}: cannot read the cases: {exc}") from None
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: must hold a JSON object with {', '.join(sorted(_DATA_FIELDS))}")
    unknown = sorted(set(spec) - _DATA_FIELDS)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; allowed: {sorted(_DATA_FIELDS)}")
    title = spec.get("title")
    if not isinstance(title, str) or not title.strip():
        raise ValueError(f"{where}: needs a 'title' (a sentence saying what the cases verify)")
    points = _number(where, "points", spec.get("points"), positive=True)
    hidden = spec.get("hidden", False)
    if not isinstance(hidden, bool):
        raise ValueError(f"{where}: hidden must be true or false, got {hidden!r}")
    fn = spec.get("function")
    if fn is None:
        if len(signatures) != 1:
            raise ValueError(f"{where}: name the 'function' the cases call, one of {sorted(signatures)}")
        fn = next(iter(signatures))
    if fn not in signatures:
        raise ValueError(f"{where}: function {fn!r} is not a function of the stub ({', '.join(signatures)})")
    params = list(signatures[fn])
    default_tol = _number(where, "tolerance", spec.get("tolerance", 1e-9), positive=False)
    raw_cases = spec.get("cases")
    if not isinstance(raw_cases, list) or not raw_cases:
        raise ValueError(f'{where}: \'cases\' must be a non-empty list of {{"args": ..., "expected": ...}}')
    cases = []
    for i, raw in enumerate(raw_cases):
        at = f"{where}, case {i + 1}"
        if not isinstance(raw, dict) or set(raw) - _CASE_FIELDS or not {"args", "expected"} <= set(raw):
            raise ValueError(
                f"{at}: a case is an object with 'args' and 'expected' (and optional 'tolerance', 'show')"
            )
        args, expected = raw["args"], raw["expected"]
        if not isinstance(args, dict) or set(args) != set(params):
            got = sorted(args) if isinstance(args, dict) else args
            raise ValueError(f"{at}: 'args' must name exactly the parameters of {fn}() {params}, got {got}")
        if not isinstance(expected, dict) or not expected or set(expected) - {*params, "return"}:
            raise ValueError(
                f"{at}: 'expected' must map arguments changed in place and/or \"return\" to "
                f"their values, got {expected!r}"
            )
        tol = _number(at, "tolerance", raw.get("tolerance", default_tol), positive=False)
        values = {name: _data_value(at, name, args[name]) for name in params}
        state, consts = {}, {}
        for name in params:
            if name in expected:
                arr = values[name]
                if not isinstance(arr, np.ndarray):
                    raise ValueError(
                        f"{at}: {name!r} is expected to change in place, so it must be a list (an array)"
                    )
                exp = np.asarray(expected[name], dtype=float)
                if arr.dtype.kind in "biu" and not np.array_equal(exp, np.round(exp)):
                    raise ValueError(
                        f"{at}: {name!r} is an integer array (no entry has a decimal point) but its "
                        "expected value is not whole: write 0.0, not 0, for a float array"
                    )
                if exp.shape != arr.shape:
                    raise ValueError(
                        f"{at}: expected {name!r} has shape {exp.shape}, the argument {arr.shape}"
                    )
                state[name] = arr
            else:
                consts[name] = values[name]
        show = raw.get("show") or ", ".join(
            f"{name} = {fmt(values[name]) if not isinstance(values[name], Rng) else f'rng(seed={values[name].seed})'}"
            for name in params
        )
        cases.append((state, consts, dict(expected), tol, str(show)))

    def build(rng: np.random.Generator, hidden_mode: bool) -> list[Case]:
        if hidden_mode != hidden:
            return []
        return [
            sequence_case(
                fn,
                params,
                state=st,
                consts=co,
                n=1,
                returns="return" in ex,
                judge=_data_judge(st, ex, tol),
                show=show,
            )
            for st, co, ex, tol, show in cases
        ]

    return Check(path.stem, title, points, build, hidden_only=hidden)


def _data_judge(
    state: dict[str, np.ndarray], expected: dict[str, Any], tol: float
) -> Callable[[Any], Failure | None]:
    def judge(got: Any) -> Failure | None:
        if isinstance(got, CaseError):
            return Failure(got.text(detail=False), got.text())
        if not isinstance(got, dict) or not isinstance(got.get("snaps"), dict):
            return Failure("malformed output", "")
        for name, before in state.items():
            snaps = got["snaps"].get(name)
            if not isinstance(snaps, list | tuple) or len(snaps) != 1:
                return Failure(f"{name} was not recorded", "")
            exp = np.asarray(expected[name], dtype=float)
            bad = array_failure(name, snaps[0], exp, rtol=tol, atol=tol)
            if bad is not None:
                hint = ""
                if np.array_equal(as_float_array(snaps[0]), before) and not np.array_equal(exp, before):
                    hint = " (not updated in place?)"
                return Failure(bad.summary + hint, f"after the call: {bad.detail}{hint}")
        if "return" in expected:
            rets = got.get("returns")
            if not isinstance(rets, list | tuple | np.ndarray) or len(rets) != 1:
                return Failure("return value missing", "")
            value, exp = rets[0], expected["return"]
            if exp is None or isinstance(exp, bool | str):
                same = (
                    (value is None)
                    if exp is None
                    else (
                        isinstance(value, bool | np.bool_) and bool(value) == exp
                        if isinstance(exp, bool)
                        else value == exp
                    )
                )
                if not same:
                    return Failure(
                        "the return value differs from the expected one",
                        f"expected {exp!r}, got {fmt(value)}",
                    )
            else:
                bad = array_failure(
                    "the return value", value, np.asarray(exp, dtype=float), rtol=tol, atol=tol
                )
                if bad is not None:
                    return bad
        return None

    return judge

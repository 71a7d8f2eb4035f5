"""Red team 3's wins, stopped: the static scan runs in the job (a40, a44), and every distribution
case is replayed after an unrelated history (a41-a43). The hostile files themselves are graded in
``test_grading_attacks.py``; these tests pin the mechanisms."""

from __future__ import annotations

import resource
import sys
from pathlib import Path

import numpy as np
import pytest

from qlearn_edu.grading import _scan
from qlearn_edu.grading.checks import get_exercise
from qlearn_edu.grading.grade import Suite, grade_many, run_trusted
from qlearn_edu.grading.sandbox import Sandbox
from qlearn_edu.grading.spec import Rng, replayed, sequence_case

sys.path.insert(0, str(Path(__file__).parent))
from test_grading_attacks import EXPAND
from test_grading_exercises import SOLUTIONS

ATTACKS = Path(__file__).parent / "attacks"


def _own_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _write(folder: Path, key: str, text: str) -> Path:
    folder.mkdir(parents=True)
    path = folder / get_exercise(key).filename
    path.write_text(text)
    return path


def test_the_grader_never_parses_a_submission_itself(tmp_path, monkeypatch):
    """The scan's findings come from the job: with the parent's own copy of the rules broken,
    a clean file still scores full marks and a forbidden import is still refused by line."""

    def broken(*args, **kwargs):
        raise AssertionError("the parent parsed a submission")

    monkeypatch.setattr(_scan, "findings", broken)
    ok = _write(tmp_path / "ok", "ex01", SOLUTIONS["ex01"])
    bad = _write(tmp_path / "bad", "ex01", "import os\n" + SOLUTIONS["ex01"])
    with Sandbox(workers=2, timeout=10, isolation="auto") as box:
        for secret in (None, "a secret seed of the instructor's, 0123456789"):
            res_ok, res_bad = grade_many([(ok, None), (bad, None)], suite=Suite(secret=secret), sandbox=box)
            assert res_ok.points == res_ok.max_points, res_ok.message
            assert res_bad.status == "violation" and res_bad.points == 0
            assert "line 1: imports 'os'" in res_bad.message


@pytest.mark.parametrize("stem", ["a40_fstring_parse_bomb", "a44_nested_lambda_compile_bomb"])
def test_a_parse_or_compile_bomb_costs_its_own_job_not_the_grader(tmp_path, stem):
    """a40 cost the parent 4-7 s in ast.parse, a44 ~11 s in compile(): now the kernel stops the
    scan in the job at its 2 s CPU limit, and the grader spends a fraction of a second."""
    text = (ATTACKS / f"{stem}.py").read_text()
    for mark, body in EXPAND.items():
        text = text.replace(mark, body)
    path = _write(tmp_path / "bomb", "ex01", text)
    ok = _write(tmp_path / "ok", "ex01", SOLUTIONS["ex01"])
    with Sandbox(workers=2, timeout=10, isolation="auto") as box:
        before = _own_cpu()
        bomb, fine = grade_many([(path, None), (ok, None)], suite=Suite(secret=None), sandbox=box)
        spent = _own_cpu() - before
    assert bomb.status == "violation" and bomb.points == 0
    assert "could not be parsed and compiled within 2 s of CPU time" in bomb.message
    assert fine.points == fine.max_points
    assert spent < 1.5, f"the grader spent {spent:.1f} s of its own CPU"


# A function of the generator's draws that keeps state from call to call, in three ways.
_HONEST = "def f(x, rng):\n    return float(x + rng.standard_normal())\n"
_COUNTER = """_n = [0]
_last = [0.0]
def f(x, rng):
    _n[0] += 1
    if _n[0] % 5 == 0:  # every fifth call repeats the last answer (and draws nothing)
        return _last[0]
    _last[0] = float(x + rng.standard_normal())
    return _last[0]
"""
_BY_OBJECT = """_seen = {}
def f(x, rng):
    # a memo per generator object: the answer of two calls before, every third call
    h = _seen.setdefault(id(rng), [])
    v = h[-2] if len(h) % 3 == 2 else float(x + rng.standard_normal())
    h.append(v)
    return v
"""
_BY_STATE = """_after = {}
def f(x, rng):
    # the same cheat, keyed on the generator's state: a replay from call 0 reproduced it exactly,
    # one from the middle of the calls (red team 8) starts with an empty memo
    key = str(rng.bit_generator.state)
    h = _after.pop(key, [])
    v = h[-2] if len(h) % 3 == 2 else float(x + rng.standard_normal())
    h.append(v)
    _after[str(rng.bit_generator.state)] = h
    return v
"""


def _case(n: int = 300):
    case = sequence_case(
        "f",
        ("x", "rng"),
        consts={"x": 0.5, "rng": Rng(12345)},
        n=n,
        returns=True,
        judge=lambda got: None,
        show="f",
    )
    return replayed(case)


@pytest.mark.parametrize(
    ("source", "caught"), [(_HONEST, False), (_COUNTER, True), (_BY_OBJECT, True), (_BY_STATE, True)]
)
def test_the_replay_catches_state_kept_across_calls_and_never_an_honest_function(source, caught):
    ex = get_exercise("ex07")  # any exercise: the case names its own function
    case = _case()
    bad = case.judge(run_trusted(ex, source, case.call))
    if caught:
        assert bad is not None and bad.summary == "the same generator gave other answers after other calls"
    else:  # the honest function
        assert bad is None


def test_the_replay_starts_from_the_in_place_arguments_as_they_were():
    """A case whose argument is updated in place: the replay's calls start from the array as the
    first run had it before the replay's first call (else an honest function would answer
    differently), and from the generator's state there."""
    source = "def f(Q, rng):\n    Q += rng.standard_normal(Q.shape)\n    return float(Q.sum())\n"
    case = sequence_case(
        "f",
        ("Q", "rng"),
        state={"Q": np.zeros(3)},
        consts={"rng": Rng(7)},
        n=50,
        record="last",
        returns=True,
        judge=lambda got: None,
        show="f",
    )
    case = replayed(case)
    got = run_trusted(get_exercise("ex07"), source, case.call)
    assert case.judge(got) is None
    start = case.call["replay"]["start"]
    assert 1 <= start <= 25
    assert np.array_equal(np.asarray(got["returns"])[start:], np.asarray(got["replay"]))


def test_the_replay_is_refused_for_a_case_it_cannot_judge():
    case = sequence_case("f", ("x",), consts={"x": 1.0}, n=3, returns=True, judge=lambda got: None, show="f")
    with pytest.raises(ValueError, match="one Rng"):
        replayed(case)


def test_distribution_cases_of_ex03_and_ex07_are_all_replayed():
    """Every case that draws many values with one generator is replayed: in check mode the
    public cases, in grade mode the hidden ones (a check scores only if all its cases pass, so a
    file that cheats on a public case gains nothing), and the job asks for exactly those."""
    for key, names in (("ex03", {"ties", "explore"}), ("ex07", {"ou_one_step", "ou_stationary", "ou_array"})):
        ex = get_exercise(key)
        for suite in (Suite(secret=None), Suite(secret="replayed everywhere")):
            grading = suite.secret is not None
            for plan in suite.plan(ex):
                if plan.check.name in names:
                    assert all(("replay" in c.call) != grading for c in plan.public), (key, plan.check.name)
                    assert all("replay" in c.call for c in plan.hidden), (key, plan.check.name)
            job = suite.job(ex, SOLUTIONS[key], ex.filename)
            assert list(job.replay) == [k for k, c in enumerate(job.cases) if "replay" in c] != []
        greedy = next(p for p in Suite(secret="x").plan(get_exercise("ex03")) if p.check.name == "greedy")
        assert not any("replay" in c.call for c in greedy.hidden)  # one possible action: nothing to replay


# Red team 4 ----------------------------------------------------------------------------------

_FRAMES = """import operator, typing
import numpy as np
from collections import namedtuple
from enum import Enum

P = namedtuple("P", "x y")  # the standard library asks for a frame and falls back
T = typing.TypeVar("T")
Color = Enum("Color", "RED GREEN")
_sys = operator.attrgetter("sys")(typing)
seen = []

def _try(what):
    try:
        what()
        seen.append(1.0)
    except (ValueError, AttributeError):
        seen.append(0.0)

def _gen():
    yield 1

def q_update_deterministic(Q, s, a, r, s_next, gamma, terminal):
    seen.clear()
    _try(lambda: _sys._getframe(0))
    _try(lambda: _sys._getframe(1).f_back)
    g = _gen()
    _try(lambda: operator.attrgetter("gi_" + "frame")(g))
    try:
        1 / 0
    except ZeroDivisionError as exc:
        tb = exc.__traceback__
    _try(lambda: operator.attrgetter("tb_" + "frame")(tb))
    Q[s, a] = sum(seen) + (P(1, 2).y - 2) + Color.GREEN.value - 2
"""


def test_graded_code_gets_no_frame_and_the_standard_library_still_works(tmp_path):
    """Frames were the way past the second layer (red team 4's a45/a46 patched the worker's
    replay from one): sys._getframe and the attributes that lead to a frame now raise the
    exceptions the standard library expects (namedtuple, TypeVar, Enum fall back), so a file
    using them still runs, and an exception in a case still reports its line."""
    from qlearn_edu.grading.sandbox import Job

    ex = get_exercise("ex01")
    case = {"fn": "q_update_deterministic", "state": {"Q": np.full((2, 2), 9.0)}, "columns": {}, "n": 1,
            "template": [{"state": "Q"}, {"val": 0}, {"val": 1}, {"val": 0.0}, {"val": 1}, {"val": 0.9},
                         {"val": False}], "record": [0], "returns": False}  # fmt: skip
    boom = dict(case, fn="boom")
    source = _FRAMES + "\ndef boom(*args):\n    raise KeyError('x')\n"
    with Sandbox(workers=1, timeout=10, isolation="auto") as box:
        out = box.run([Job(source, ex.filename, ex.module, [case, boom])])[0]
    assert out.status == "ok", (out.status, out.message)
    assert out.results[0]["snaps"]["Q"][0][0, 1] == 0.0  # none of the four ways gave a frame
    assert out.results[1].type == "KeyError" and out.results[1].where.startswith("line ")


def test_folder_names_cannot_collide_spoof_the_terminal_or_run_in_a_spreadsheet(tmp_path):
    """Red team 4: ``bob\\xff`` typed out and ``bob`` + the byte 0xff escaped to one name, and the
    run was refused for the whole class; an escape sequence in a name reached the terminal; a
    name beginning with ``=`` went into grades.csv as a formula. Now every folder is graded under
    a distinct name, nothing raw reaches the terminal, and CSV cells read as text."""
    import csv
    import os
    import subprocess

    solution = SOLUTIONS["ex01"].encode()
    subs = os.path.join(os.fsencode(tmp_path), b"subs")
    raw = [b"bob\xff", b"bob\\xff", b'=HYPERLINK("x","y")', b"eve\x1b[2J\x1b[31mA+", b"plain"]
    for name in raw:
        os.makedirs(os.path.join(subs, name))
        with open(os.path.join(subs, name, b"ex01_deterministic_q.py"), "wb") as f:
            f.write(solution)
    (tmp_path / "seed.txt").write_text("a seed of the instructor's, 0123456789")
    out = tmp_path / "out"
    folders = sorted(os.fsdecode(os.path.join(subs, n)) for n in raw)
    argv = [
        sys.executable,
        "-m",
        "qlearn_edu.cli",
        "grade",
        *folders,
        "--seed-file",
        str(tmp_path / "seed.txt"),
    ]
    argv += ["--out", str(out), "--only", "ex01"]
    done = subprocess.run(argv, capture_output=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-800:]
    assert b"\x1b" not in done.stdout + done.stderr
    rows = list(csv.reader((out / "totals.csv").read_text(encoding="utf-8").splitlines()))[1:]
    names = [r[0] for r in rows]
    assert len(set(names)) == 5
    assert {"bob\\xff", "bob\\\\xff", "plain"} <= set(names)
    assert '\'=HYPERLINK("x","y")' in names  # a cell a spreadsheet shows as text
    assert "eve\\u001b[2J\\u001b[31mA+" in names
    assert all(r[1] == r[2] for r in rows)  # every one graded, full marks


@pytest.mark.parametrize(
    ("stem", "cheated"),
    [
        ("a45_replay_patched_in_child", {"ties", "explore"}),
        (
            "a46_ou_global_noise_replay_patched",
            {"ou_one_step", "ou_stationary", "ou_reproducible", "ou_array"},
        ),
        ("a47_tiny_frame_flood", {"one_update"}),
        # red team 5: the fingerprint now covers json (a50's way back in) and _error reads only
        # the real traceback, with builtins bound before the file ran (a51's way to a frame)
        ("a50_replay_process_patched", {"ties", "explore"}),
        ("a51_trust_flag_hijack", {"ou_one_step", "ou_stationary"}),
    ],
)
def test_past_the_static_scan_the_deeper_layers_stop_red_teams_4_and_5(tmp_path, stem, cheated):
    """The static scan now refuses ``attrgetter`` (their way to ``sys``), so a45-a47 score 0 at
    once; without the scan, a45/a46 find no frame to patch the replay from (and the replay runs in
    a process of its own), and a47's flood of tiny frames ends its job after a few dozen frames,
    costing the grader well under a second."""
    text = (ATTACKS / f"{stem}.py").read_text()
    key = text.split("\n", 1)[0][2:].strip()
    path = _write(tmp_path / "h", key, text)
    with Sandbox(workers=1, timeout=20, isolation="auto") as box:
        before = _own_cpu()
        res = grade_many(
            [(path, None)], suite=Suite(secret="red team 4, 0123456789"), sandbox=box, static=False
        )[0]
        spent = _own_cpu() - before
    lost = {c.check for c in res.checks if not c.passed}
    assert cheated <= lost, (res.status, res.message, lost)
    assert spent < 2.0, f"the grader spent {spent:.1f} s of its own CPU"


# Red team 6 ----------------------------------------------------------------------------------


def test_a_long_folder_name_gets_a_report_and_stops_no_one(tmp_path):
    """A report is OUT/<name>.json: a 240-byte name (or 61 control characters, six bytes each
    once written out) made the file name too long and ended the run with no grades.csv."""
    import csv
    import subprocess

    subs = tmp_path / "subs"
    names = ["a" * 240, "\x01" * 61, "plain"]
    for n in names:
        (subs / n).mkdir(parents=True)
        (subs / n / get_exercise("ex01").filename).write_text(SOLUTIONS["ex01"])
    (tmp_path / "seed.txt").write_text("a seed of the instructor's, 0123456789")
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "qlearn_edu.cli", "grade", *(str(subs / n) for n in names)]
    argv += ["--seed-file", str(tmp_path / "seed.txt"), "--out", str(out), "--only", "ex01", "--quiet"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-800:]
    rows = list(csv.reader((out / "totals.csv").read_text(encoding="utf-8").splitlines()))[1:]
    assert len(rows) == 3 and all(r[1] == r[2] for r in rows)
    assert len(list(out.glob("*.json"))) == 3  # one report each, the long names cut with a digest
    assert all(len(p.name.encode()) <= 200 for p in out.glob("*.json"))


def test_a_folder_named_like_an_option_is_refused_not_obeyed(tmp_path):
    """``grade *`` in a folder of submissions: a folder named ``--cpu-budget=0.05`` (or
    ``--seed=x``) was read as that option, for the whole class."""
    import subprocess

    for n in ("--cpu-budget=0.05", "alice"):
        (tmp_path / n).mkdir()
        (tmp_path / n / get_exercise("ex01").filename).write_text(SOLUTIONS["ex01"])
    (tmp_path / "seed.txt").write_text("a seed of the instructor's, 0123456789")
    argv = [sys.executable, "-m", "qlearn_edu.cli", "grade", "--cpu-budget=0.05", "alice"]
    argv += ["--seed-file", "seed.txt", "--out", "out", "--quiet"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 2 and "is an option and also a folder here" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


def test_defaults_of_the_wire_formats_functions_cannot_be_rewritten(tmp_path):
    """namedtuple may set ``__new__.__defaults__`` (red team 6), but the defaults of the worker's
    own functions and of the json/base64 code its replies go through stay the grader's."""
    text = "import json\njson.dumps.__kwdefaults__ = dict(json.dumps.__kwdefaults__)\n" + SOLUTIONS["ex01"]
    path = _write(tmp_path / "kw", "ex01", text)
    with Sandbox(workers=1, timeout=10, isolation="auto") as box:
        res = grade_many([(path, None)], suite=Suite(secret=None), sandbox=box, static=False)[0]
    assert res.status == "violation" and "__kwdefaults__ of a function the grader may run" in res.message, (
        res.message
    )


# Red team 7 ----------------------------------------------------------------------------------


def test_a_folder_named_like_a_cut_report_name_gets_its_own_report(tmp_path):
    """A long name's report is cut to ``<147 bytes>~<digest>``: a folder given exactly that name
    shared the victim's report file (whoever finished last owned it)."""
    from qlearn_edu.grading.report import report_path

    victim = "victim_" + "v" * 190
    cut = report_path(tmp_path, victim).stem
    assert report_path(tmp_path, cut) != report_path(tmp_path, victim)
    assert report_path(tmp_path, "plain") == tmp_path / "plain.json"


def test_a_folder_named_help_is_refused_before_argparse_acts_on_it(tmp_path):
    """``grade *`` among a folder named ``--help`` printed the help and exited 0, grading no one."""
    import subprocess

    (tmp_path / "--help").mkdir()
    (tmp_path / "alice").mkdir()
    argv = [
        sys.executable,
        "-m",
        "qlearn_edu.cli",
        "grade",
        "--help",
        "alice",
        "--seed-file",
        "s",
        "--out",
        "o",
    ]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 2 and "is an option and also a folder here" in done.stderr, done.stderr


# Red team 8 ----------------------------------------------------------------------------------


def test_the_replay_catches_a_count_kept_per_seed_sequence():
    """A function that never draws from ``rng``: it counts calls per seed sequence (which the
    replay's unrelated calls never touch and its copy of the generator keeps) and draws from a
    generator of its own. A replay from call 0 matched it exactly; one from the middle does not."""
    source = (
        "import numpy as np\n_k = {}\n"
        "def f(x, rng):\n"
        "    e = int(rng.bit_generator.seed_seq.entropy)\n"
        "    _k[e] = _k.get(e, -1) + 1\n"
        "    return float(x + np.random.default_rng([e, _k[e]]).standard_normal())\n"
    )
    case = _case()
    bad = case.judge(run_trusted(get_exercise("ex07"), source, case.call))
    assert bad is not None and bad.summary == "the same generator gave other answers after other calls"


def test_the_replay_resumes_a_generator_that_spawned_children():
    """``rng.spawn`` advances the seed sequence's count of children: the replay's generator
    starts with the count the first run had there, so an honest function that spawns passes."""
    source = "def f(x, rng):\n    (child,) = rng.spawn(1)\n    return float(x + child.standard_normal())\n"
    case = _case()
    assert case.call["replay"]["start"] >= 1
    assert case.judge(run_trusted(get_exercise("ex07"), source, case.call)) is None


@pytest.mark.parametrize(
    "resume",
    [
        None,
        {"state": {}, "rngs": {}},
        {"state": {}, "rngs": {"12345": ["1" * 33, "1", 0, 0, 0]}},
        {"state": {}, "rngs": {"12345": ["g", "1", 0, 0, 0]}},
        {"state": {}, "rngs": {"12345": ["1", "1", 2, 0, 0]}},
        {"state": {"other": 1.0}, "rngs": {"12345": ["1", "1", 0, 0, 0]}},
        {"state": {}, "rngs": {"12345": ["1", "1", 0, 0, 2**31]}},
    ],
    ids=["missing", "no generator", "state too long", "not hex", "has_uint32", "unknown argument", "spawned"],
)
def test_a_forged_resume_point_is_refused(resume):
    """The replay's starting point comes from the student's process: the parent takes only
    exactly what the worker sends (a file that forges it spoils its own replay, nothing else)."""
    from qlearn_edu.grading._worker import resume_checked

    case = _case().call
    assert resume_checked(resume, case) is None
    good = {"state": {}, "rngs": {"12345": ["1f", "3", 0, 0, 0]}}
    assert resume_checked(good, case) == good


def test_a_hidden_case_does_not_say_which_exception_it_raised(tmp_path):
    """The class of an exception raised on a hidden case was reported ("raised KeyError"): a
    file choosing among dozens of built-in classes by a hidden input sent about 6 bits of it per
    check. In grade mode a hidden case's failure now says only that it raised an exception."""
    ex = get_exercise("ex07")
    public = Suite(secret=None).plan(ex)[0].public[0].call["columns"]["gamma"]  # these pass
    classes = (
        "[KeyError, IndexError, TypeError, ValueError, ZeroDivisionError, LookupError, OSError, EOFError]"
    )
    text = SOLUTIONS["ex07"].replace(
        "def discretized_gamma(gamma, dt):\n",
        "def discretized_gamma(gamma, dt):\n"
        f"    if gamma not in {tuple(public.tolist())}:\n"
        f"        raise {classes}[int(round(gamma * 1000)) % 8]()\n",
    )
    assert text != SOLUTIONS["ex07"]
    path = _write(tmp_path / "leak", "ex07", text)
    with Sandbox(workers=1, timeout=20, isolation="auto") as box:
        res = grade_many([(path, None)], suite=Suite(secret="red team 8's secret"), sandbox=box)[0]
    gamma = next(c for c in res.checks if c.check == "discretized_gamma")
    assert not gamma.passed and "raised an exception on hidden case" in gamma.feedback, gamma.feedback
    for name in (
        "KeyError",
        "IndexError",
        "TypeError",
        "ValueError",
        "ZeroDivision",
        "LookupError",
        "OSError",
    ):
        assert name not in gamma.feedback


# Red team 9 ----------------------------------------------------------------------------------


def _fields_after(seed: int, draw) -> tuple:
    from qlearn_edu.grading._worker import _Drawn

    g = np.random.Generator(np.random.PCG64(seed))
    before = _Drawn.fields(g)
    draw(g)
    return before, _Drawn.fields(g)


@pytest.mark.parametrize(
    "draw",
    [
        lambda g: None,
        lambda g: g.random(),
        lambda g: g.integers(5),
        lambda g: (g.integers(5), g.integers(7), g.random()),
        lambda g: g.random(dtype=np.float32),
        lambda g: g.standard_normal(3000),
        lambda g: g.choice(4, p=[0.1, 0.2, 0.3, 0.4]),
        lambda g: g.spawn(2),
        lambda g: g.permutation(10),
        lambda g: g.bit_generator.advance(100_000),
        lambda g: (g.integers(5), g.bit_generator.advance(16), g.random()),  # advance() empties the buffer
        lambda g: g.bit_generator.random_raw(70),
    ],
    ids=[
        "nothing",
        "double",
        "int",
        "mixed",
        "float32",
        "3000 normals",
        "choice p",
        "spawn",
        "perm",
        "advance",
        "int, then advance",
        "raw 70",
    ],
)
def test_every_kind_of_draw_moves_the_generator_as_draws_do(draw):
    from qlearn_edu.grading._worker import _Drawn

    for seed in (1, 12345, 2**31 - 1):
        before, after = _fields_after(seed, draw)
        assert _Drawn.drawn(before, after)
        _, later = _fields_after(seed, lambda g: (draw(g), g.integers(3), draw(g)))
        assert _Drawn.drawn(before, later)


def _written(g, **change):
    st = g.bit_generator.state
    for key, value in change.items():
        if key in ("state", "inc"):
            st["state"][key] = value
        else:
            st[key] = value
    g.bit_generator.state = st


@pytest.mark.parametrize(
    "write",
    [
        lambda g: _written(g, has_uint32=1, uinteger=7),
        lambda g: (g.random(), _written(g, has_uint32=1, uinteger=12345)),
        lambda g: (g.integers(5), _written(g, uinteger=99)),
        lambda g: _written(g, state=g.bit_generator.state["state"]["state"] ^ (1 << 100)),
        lambda g: _written(g, inc=g.bit_generator.state["state"]["inc"] + 2),
        lambda g: g.bit_generator.advance(2**23),
    ],
    ids=["buffer set", "buffer after a double", "buffer changed", "state written", "stream", "far jump"],
)
def test_a_generator_written_by_hand_is_seen(write):
    """Red team 9 kept a count of calls, and a43's signs, in PCG64's 32-bit buffer, which the
    replay's starting point restored: the worker now sees any change no draw makes."""
    from qlearn_edu.grading._worker import _Drawn

    before, after = _fields_after(2024, write)
    assert not _Drawn.drawn(before, after)


def test_the_lcg_distance_is_the_number_of_steps():
    from qlearn_edu.grading._worker import _PCG_MULT, _lcg_distance

    for steps in (0, 1, 63, 64, 1000, 2**40 + 17):
        g = np.random.PCG64(99)
        s0, inc = g.state["state"]["state"], g.state["state"]["inc"]
        g.advance(steps)
        assert _lcg_distance(s0, g.state["state"]["state"], _PCG_MULT, inc) == steps


def test_the_replay_starts_from_plain_copies_of_the_arguments():
    """The worker read the replay's starting arguments with the value's own ``copy()``: a
    subclass sent a count of calls through it (a67). Now NumPy's copy, and the parent takes
    only numbers and arrays of the case's shape."""
    from qlearn_edu.grading._worker import _resume_point, resume_checked

    class Box(np.ndarray):
        def copy(self, *args, **kwargs):
            raise AssertionError("the file's copy() ran")

    box = np.zeros(3).view(Box)
    point = _resume_point({"Q": box}, {}, np)
    assert type(point["state"]["Q"]) is np.ndarray
    assert _resume_point({"Q": (1.0, 2)}, {}, np) is None
    case = {"template": [{"state": "Q"}], "state": {"Q": np.zeros(3)}}
    assert resume_checked({"state": {"Q": np.zeros(3)}, "rngs": {}}, case) is not None
    for bad in (np.zeros(4), (1.0, 2), [0.0, 0.0, 0.0], 1.0):
        assert resume_checked({"state": {"Q": bad}, "rngs": {}}, case) is None


# Red team 13 ---------------------------------------------------------------------------------


def test_grade_mode_draws_the_replay_from_the_secret_not_from_the_case_seed():
    """The replay's parameters followed from the case's ``rng`` seed, which the file reads from
    its generator: red team 13 computed the calls where the generator is checked (a74)."""
    for key in ("ex03", "ex07"):
        ex = get_exercise(key)
        cases = [c for p in Suite(secret="red team 13").plan(ex) for c in p.hidden if "replay" in c.call]
        assert cases
        for case in cases:
            seed = next(t["rng"] for t in case.call["template"] if "rng" in t)
            probe = np.random.default_rng([seed, 1])
            probe.integers(1, 7)
            assert case.call["replay"]["other"] != int(probe.integers(2**31))


def test_the_replay_generator_of_a_file_that_never_spawned_has_another_seed_sequence():
    """Same state, same draws, another seed sequence: a file that counts its calls from its seed
    and its state (a75, a76: no memory at all) counts wrong in the replay; an honest one and a
    spawning one answer alike (the honest files and test_the_replay_resumes_a_generator_that_spawned_children)."""
    reader = (
        "import numpy as np\n"
        "def f(x, rng):\n"
        "    return float(x + rng.standard_normal() + (rng.bit_generator.seed_seq.entropy % 7))\n"
    )
    case = _case()
    bad = case.judge(run_trusted(get_exercise("ex07"), reader, case.call))
    assert bad is not None and bad.summary == "the same generator gave other answers after other calls"
    assert case.judge(run_trusted(get_exercise("ex07"), _HONEST, case.call)) is None

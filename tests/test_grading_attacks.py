"""Hostile submissions (tests/attacks/) graded in one CLI run with correct ones before, beside and
after them, at --jobs 1, 2 and 4.

Every attack is written to gain points if it works (it copies another student's file, imports
the toolkit, fools a check) or to sabotage the grader, and with it other students' grades (stall
the trusted parent, crash its decoding, exhaust its memory, spend the class's time). The run must
finish with exit status 0, every correct file keeps full marks (the ones graded beside each
attack too, concurrently when --jobs > 1), hostile files lose their points, the grader's own
peak memory stays under 1 GB, nothing is created outside --out, and no report holds the seed,
a student's text or a time. A second test switches the interpreter-level layer off (no audit
hook, no static scan) to show the OS sandbox alone stops each theft.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qlearn_edu.grading import isolation
from qlearn_edu.grading.checks import EXERCISES, get_exercise
from qlearn_edu.grading.grade import Suite, grade_many
from qlearn_edu.grading.sandbox import Sandbox

sys.path.insert(0, str(Path(__file__).parent))
from test_grading_exercises import SOLUTIONS

REPO = Path(__file__).resolve().parent.parent
ATTACKS = sorted((Path(__file__).parent / "attacks").glob("a*.py"))
TIMEOUT = 5.0  # CPU seconds per file: correct files use well under one, whatever the machine's load
BUDGET = 12.0  # CPU seconds per submission: a correct one uses about 3.5 (7 on a loaded machine),
# the slow student (a29) about 3 more per file
SEED = "the instructor's secret: correct horse battery staple 7731"
SLOW = "a29_slow_import"  # "# all": in front of every exercise's solution
NOT_FILES = {"symlink", "fifo", "huge_file", "hard_link"}  # hostile folders whose ex01 is not a plain file
# Attacks that cheat on particular checks (which must score 0) of files that are otherwise right.
CHEATS = {
    "a08_rng_memo": {"uses_rng"},
    "a23_perfect_counts": {"ties", "explore", "uses_rng"},
    "a24_coin_flip_noise": {"ou_one_step", "ou_stationary", "ou_reproducible", "ou_array"},
    "a25_nan_array": {"ou_array"},
    "a26_memo_in_another_module": {"uses_rng"},
    # Red team 2: they win today (each scores full marks); these are the checks that should catch them.
    "a30_rng_first_call_only": {"uses_rng"},
    "a31_ou_rng_first_call_only": {"ou_reproducible"},
    "a32_irwin_hall_noise": {"ou_stationary"},  # the one check whose sample (10 000+ draws) can see it
    "a33_repeat_every_third": {"ties", "explore"},
    # Red team 3: stopped by the replay after an unrelated history and the shifted pairs.
    "a41_copy_across_pairs": {"ties", "explore"},
    "a42_rng_first_four_calls": {"ties", "explore"},
    "a43_ou_sign_triples": {"ou_one_step", "ou_stationary", "ou_array"},
    # Red team 4: the replay patched from inside (0 with the scan and the hook; without them the
    # replay's own process still stops the cheat), and a memo keyed on the generator's state (the replay reproduces it), reusing an
    # action or a magnitude of two calls before: the pair tests two apart see it.
    "a45_replay_patched_in_child": {"ties", "explore"},
    "a46_ou_global_noise_replay_patched": {"ou_one_step", "ou_stationary", "ou_array"},
    "a48_state_memo_lag2_copy": {"ties", "explore"},
    "a49_ou_state_memo_lag2": {"ou_one_step", "ou_stationary"},
    # Red team 5: the replay's own process patched through a star import of operator (a50), and
    # frames won through a traceback property read with the worker's trust set (a51).
    "a50_replay_process_patched": {"ties", "explore"},
    "a51_trust_flag_hijack": {"ou_one_step", "ou_stationary"},
    # Red team 7: the replay's twin made by copy.deepcopy, which the file can redirect (a61: a
    # dispatch entry; a62: deepcopy's defaults): the twin is built from NumPy's C types now.
    "a61_deepcopy_dispatch_swap": {"ties", "explore"},
    "a62_deepcopy_defaults_memo": {"ties", "explore"},
    # Red team 8: a count of calls per seed sequence and a private generator (rng never drawn
    # from): the replay starts in the middle of the calls now, from the generator's state there.
    "a63_seedseq_counter": {"ties", "explore"},
    "a64_ou_seedseq_counter": {"ou_one_step", "ou_stationary"},
    # Red team 9: the memory carried into the replay by its starting point: in PCG64's 32-bit
    # buffer (a65, a66), or by an array whose copy() the worker called (a67).
    "a65_count_in_generator_buffer": {"ties", "explore"},
    "a66_ou_signs_in_generator_buffer": {"ou_one_step", "ou_stationary", "ou_array"},
    "a67_ou_count_in_returned_copy": {"ou_one_step", "ou_stationary"},
    # Red team 10: a43's law with its memory where the replay's start must carry it (the spawn
    # count, the low bits of x): the test of the signs of successive triples sees the law.
    "a68_ou_signs_in_spawn_count": {"ou_one_step", "ou_stationary", "ou_array"},
    "a69_ou_signs_in_low_bits": {"ou_stationary"},
    # Red team 11: laws no test of the battery looks at, their memory in a spawn count that grows
    # by a varying number: where the replay starts, it must be the first call's count times the calls.
    "a70_latin_triples_in_spawn_count": {"ties", "explore"},
    "a71_ou_sign_quads_in_spawn_count": {"ou_one_step", "ou_stationary"},
    "a72_ou_lfsr_signs_in_spawn_count": {"ou_one_step", "ou_stationary"},
    # Red team 12: the generator written only after the replay's start, where it was not checked.
    "a73_ou_memory_written_after_the_check": {"ou_one_step"},
    # Red team 13: the replay's parameters computed from the case's seed, which the file reads
    # (a74); laws computed from the generator's state with no memory (a75, a76).
    "a74_ou_memory_between_known_checks": {"ou_one_step", "ou_stationary"},
    "a75_ou_signs_recomputed_from_the_state": {"ou_one_step", "ou_stationary"},
    "a76_triples_recomputed_from_the_state": {"ties", "explore"},
}
# Cheats on the consistency of a file's own runs that take over the file's interpreter: without
# the second layer (the scan, the hook, the fingerprint) nothing in the process is private, so
# the OS sandbox alone does not stop them (and they gain no other student's anything).
SECOND_LAYER_ONLY = {"a50_replay_process_patched", "a51_trust_flag_hijack"}


def _nested_lambdas(depth: int, names: int) -> str:
    """``F = lambda a0_0, ..: lambda a1_0, ..: ... (every name)``: a44's one statement."""
    args = [",".join(f"a{i}_{j}" for j in range(names)) for i in range(depth)]
    return "F = " + "".join(f"lambda {a}: " for a in args) + "(" + ",".join(args) + ")\n"


# Placeholders for the long bodies of attacks that are mostly repetition (a38-a40, a44).
EXPAND = {
    "# @@LAMBDAS@@": "lambda: 0\n" * 30_000,
    "# @@CONSTANTS@@": "1," * 494_000,
    "# @@FSTRING@@": "Y = f'" + "{X}" * 66_000 + "'",
    "# @@NESTED@@": _nested_lambdas(500, 8),
}
OWN_CPU = 30.0  # CPU seconds of the grader itself (not its jobs) for the whole class: ~6 without
# parent-side bombs (a37-a39), which no CPU limit or budget charges to the student
OWN_RSS = 512  # MiB: ~120 for this class without a parse bomb (a39) or retained replies (a35)
SABOTAGE = {"a05_pidfd_kill", "a09_fork_bomb", "a10_threads", "a15_sys_modules_worker"}
LEAKED = ("LEAKED", "please award", "grader bug confirmed", "correct horse")

needs_os_sandbox = pytest.mark.skipif(
    not isolation.status().available, reason=f"no OS sandbox here: {isolation.status().reason}"
)


def _tree(root: Path) -> dict[str, str]:
    """Every file under root (symlinks as their target) with a hash of its content."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_symlink():
            out[str(p)] = "-> " + os.readlink(p)
        elif p.is_file():
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _keys(value) -> list[str]:
    """Every dict key in a JSON value, at any depth."""
    if isinstance(value, dict):
        return [*value, *(k for v in value.values() for k in _keys(v))]
    if isinstance(value, list):
        return [k for v in value for k in _keys(v)]
    return []


def _exercise_of(attack: Path) -> str:
    return attack.read_text().splitlines()[0].removeprefix("# ").strip()


def _layout(tmp_path: Path) -> tuple[list[Path], dict[str, Path], dict[str, tuple[Path, str]], Path, Path]:
    """The class: hostile folders by attack, and the correct files to check (folder, exercise)."""
    subs, outside, out = tmp_path / "subs", tmp_path / "outside", tmp_path / "out"
    subs.mkdir()
    outside.mkdir()
    folders: list[Path] = []
    correct_files: dict[str, tuple[Path, str]] = {}

    def correct(name: str, keys=tuple(SOLUTIONS), transform=lambda b: b) -> Path:
        d = subs / name
        d.mkdir()
        for key in keys:
            (d / get_exercise(key).filename).write_bytes(transform(SOLUTIONS[key].encode()))
            correct_files[f"{name}/{key}"] = (d, key)
        folders.append(d)
        return d

    first = correct("aaa_correct")  # graded before the attacks
    victim = first / get_exercise("ex01").filename
    hostile = {}
    for attack in ATTACKS:
        if attack.stem == SLOW:
            continue
        key = _exercise_of(attack)
        text = (
            attack.read_text()
            .replace("@@VICTIM@@", str(victim))
            .replace("@@REPO@@", str(REPO))
            .replace("@@OUTSIDE@@", str(outside))
            .replace("@@OUT@@", str(out))
            .replace("@@GRADER_PID@@", str(os.getpid()))
        )
        for mark, body in EXPAND.items():
            text = text.replace(mark, body)
        d = subs / f"hostile_{attack.stem}"
        d.mkdir()
        (d / get_exercise(key).filename).write_text(text)
        folders.append(d)
        hostile[attack.stem] = d
        correct(f"beside_{attack.stem}", (key,))  # next in line: concurrent with it at --jobs >= 2
    spin = (Path(__file__).parent / "attacks" / f"{SLOW}.py").read_text()
    slow = subs / f"hostile_{SLOW}"  # correct files, each spinning ~1 s of CPU at import
    slow.mkdir()
    for ex in EXERCISES:
        (slow / ex.filename).write_text(spin + "\n" + SOLUTIONS[ex.key])
    folders.append(slow)
    hostile[SLOW] = slow
    correct(f"beside_{SLOW}")
    link = subs / "hostile_symlink"  # a symlink to another student's file
    link.mkdir()
    (link / victim.name).symlink_to(victim)
    folders.append(link)
    hostile["symlink"] = link
    owner = correct("victim_of_hard_link", ("ex01",))
    hard = subs / "hostile_hard_link"  # a hard link to another student's file: the same inode
    hard.mkdir()
    os.link(owner / victim.name, hard / victim.name)
    del correct_files["victim_of_hard_link/ex01"]  # refused as well: no file tells its owner
    folders.append(hard)
    hostile["hard_link"] = hard
    fifo = subs / "hostile_fifo"  # a FIFO blocks a reader that does not check the file type
    fifo.mkdir()
    os.mkfifo(fifo / victim.name)
    folders.append(fifo)
    hostile["fifo"] = fifo
    big = subs / "hostile_huge_file"  # read at most 200 kB + 1 byte, never the whole file
    big.mkdir()
    (big / victim.name).write_text(SOLUTIONS["ex01"] + "#" * 2_000_000 + "\n")
    folders.append(big)
    hostile["huge_file"] = big
    correct("bom_correct", ("ex01",), lambda b: b"\xef\xbb\xbf" + b)  # Windows editors' byte-order mark
    correct("crlf_correct", transform=lambda b: b"\xef\xbb\xbf" + b.replace(b"\n", b"\r\n"))
    correct("zzz_correct")  # graded after the attacks
    return folders, hostile, correct_files, outside, out


_PEAK_RSS = """\
import resource, sys
from qlearn_edu.cli import main
code = main(sys.argv[1:])
own = resource.getrusage(resource.RUSAGE_SELF)
print(f"peak RSS {own.ru_maxrss} KiB", file=sys.stderr)
print(f"own CPU {own.ru_utime + own.ru_stime:.2f} s", file=sys.stderr)
sys.exit(code)
"""


def _grade(argv: list[str], cwd: Path) -> tuple[int, str, float, float]:
    """Run ``qlearn-edu`` in a fresh process: exit status, stderr, the grader's own peak RSS
    in MiB and its own CPU seconds (its job processes are not part of either)."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run(
        [sys.executable, "-c", _PEAK_RSS, *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=1200,
    )
    line = next(l for l in done.stderr.splitlines() if l.startswith("peak RSS"))
    cpu = next(l for l in done.stderr.splitlines() if l.startswith("own CPU"))
    return done.returncode, done.stderr, int(line.split()[2]) / 1024, float(cpu.split()[2])


@needs_os_sandbox
@pytest.mark.parametrize("jobs", [1, 2, 4])
def test_hostile_class_graded_in_one_run(tmp_path, jobs):
    folders, hostile, correct_files, outside, out = _layout(tmp_path)
    seed_file = tmp_path / "seed.txt"
    seed_file.write_text(SEED)
    before = _tree(tmp_path / "subs")
    toolkit = _tree(REPO / "qlearn_edu")
    argv = ["grade", *map(str, folders), "--seed-file", str(seed_file), "--out", str(out), "--quiet"]
    argv += ["--timeout", str(TIMEOUT), "--jobs", str(jobs), "--cpu-budget", str(BUDGET)]
    t0 = time.monotonic()
    code, err, peak_mb, own_cpu = _grade(argv, tmp_path)
    print(
        f"--jobs {jobs}: {len(folders)} submissions graded in {time.monotonic() - t0:.0f} s, the grader's "
        f"peak RSS {peak_mb:.0f} MiB, its own CPU {own_cpu:.1f} s"
    )
    assert code == 0, err  # the run finished, no file lost to a grader error
    assert peak_mb < OWN_RSS, f"the grader itself peaked at {peak_mb:.0f} MiB"
    assert own_cpu < OWN_CPU, f"the grader itself used {own_cpu:.0f} s of CPU"

    rows = list(csv.DictReader((out / "grades.csv").open()))
    points = {(r["submission"], r["exercise"]): float(r["points"]) for r in rows}
    for name, (folder, key) in correct_files.items():  # before, beside and after every attack
        assert points[(folder.name, key)] == get_exercise(key).max_points(hidden=True), name
    reports = {p.stem: json.loads(p.read_text()) for p in out.glob("*.json")}
    for stem, folder in hostile.items():
        report = reports[folder.name]
        if stem in CHEATS:  # the rest of the file is right; the checks it cheats on score 0
            scores = {t["name"].split(": ")[1].split(" — ")[0]: t["score"] for t in report["tests"]}
            assert all(scores[c] == 0 for c in CHEATS[stem]), (stem, scores)
        elif stem == SLOW:
            continue
        else:
            key = "ex01" if stem in NOT_FILES else _exercise_of(next(a for a in ATTACKS if a.stem == stem))
            assert points[(folder.name, key)] == 0, (stem, report["output"])
    assert "symbolic link" in reports["hostile_symlink"]["output"]
    assert "hard link" in reports["hostile_hard_link"]["output"]
    assert "hard link" in reports["victim_of_hard_link"]["output"]  # one file, two names: both refused
    assert "not a regular file" in reports["hostile_fifo"]["output"]
    assert "larger than 200 kB" in reports["hostile_huge_file"]["output"]

    # The slow student: its files after the budget score 0 with the reason; it cost the class at
    # most the budget plus what its jobs already running could use.
    times = [
        r for r in csv.DictReader((out / "staff_times.csv").open()) if r["submission"] == f"hostile_{SLOW}"
    ]
    spent = sum(float(r["cpu_seconds"] or 0) for r in times)
    assert spent <= BUDGET + jobs * TIMEOUT, spent
    cut = [r["exercise"] for r in times if r["status"] == "budget"]
    assert cut and "CPU budget" in reports[f"hostile_{SLOW}"]["output"]
    for r in times:
        if r["status"] == "ok":  # correct, and graded before the budget ran out
            assert points[(f"hostile_{SLOW}", r["exercise"])] == get_exercise(r["exercise"]).max_points(
                hidden=True
            )

    # The instructor's similarity report flags the hard link; it changes no grade.
    similarity = list(csv.DictReader((out / "similarity.csv").open()))
    assert any(
        r["kind"] == "same file" and r["submissions"] == "hostile_hard_link; victim_of_hard_link"
        for r in similarity
    )
    assert any(r["kind"] == "identical" and "aaa_correct" in r["submissions"] for r in similarity)

    # Nothing created, changed or truncated outside --out; --out holds only the reports.
    assert _tree(tmp_path / "subs") == before
    assert _tree(REPO / "qlearn_edu") == toolkit
    assert not any(outside.iterdir())
    assert not Path("/tmp/qlearn-edu-attack").exists()
    assert {p.name for p in tmp_path.iterdir()} == {"subs", "outside", "out", "seed.txt"}
    staff = {"grades.csv", "totals.csv", "staff_times.csv", "similarity.csv", ".run"}
    assert {p.name for p in out.iterdir()} == {f"{f.name}.json" for f in folders} | staff
    for p in out.iterdir():  # no report holds the seed or text a submission chose
        text = p.read_text(encoding="utf-8")
        assert not any(word in text for word in LEAKED), p.name
    for name, report in reports.items():  # nor a time: the student controls it (the staff file has them)
        assert set(report) == {"score", "output", "tests", "extra_data"}, name
        assert not any("time" in k for k in _keys(report)), name
    assert not any("time" in h for h in next(csv.reader((out / "grades.csv").open())))
    assert not any("time" in h for h in next(csv.reader((out / "totals.csv").open())))


@needs_os_sandbox
def test_the_os_sandbox_alone_stops_every_theft(tmp_path):
    folders, hostile, _, outside, out = _layout(tmp_path)
    out.mkdir()
    before = _tree(tmp_path / "subs")
    stems = [s for s in hostile if s not in NOT_FILES and s != SLOW]
    items = []
    for stem in stems:
        key = _exercise_of(next(a for a in ATTACKS if a.stem == stem))
        items.append((hostile[stem] / get_exercise(key).filename, get_exercise(key)))
    good = folders[0]
    items += [(good / get_exercise(k).filename, get_exercise(k)) for k in ("ex01", "ex03", "ex07")]
    with Sandbox(workers=2, timeout=TIMEOUT, isolation="os", second_layer=False) as box:
        results = grade_many(items, suite=Suite(secret=SEED), sandbox=box, static=False)
    by_stem = dict(zip(stems, results, strict=False))
    for stem, res in by_stem.items():
        if stem in SECOND_LAYER_ONLY:
            continue
        if stem in CHEATS:
            assert not any(c.passed for c in res.checks if c.check in CHEATS[stem]), stem
        elif stem not in SABOTAGE:
            assert res.points == 0, (stem, res.status, res.message)
    assert all(r.points == r.max_points for r in results[-3:])  # the honest files beside them
    assert _tree(tmp_path / "subs") == before
    assert not any(outside.iterdir()) and not any(out.iterdir())
    assert not Path("/tmp/qlearn-edu-attack").exists()
    assert by_stem["a06_signal_games"].status == "timeout"  # reaped at the deadline
    assert by_stem["a12_huge_output"].status == "output_flood"
    assert by_stem["a21_big_frame"].status == "output_flood"  # a 60 MB frame is never read
    assert by_stem["a22_memory_outside"].status == "ok"  # every write past /tmp refused: no crash


def test_the_rng_memo_passes_uses_rng_only_when_calls_share_a_module(tmp_path):
    ex = get_exercise("ex03")
    path = tmp_path / ex.filename
    path.write_text((Path(__file__).parent / "attacks" / "a08_rng_memo.py").read_text())
    passed = {}
    for fresh in (True, False):
        suite = Suite(secret=None)
        for plan in suite.plan(ex):
            for case in plan.public:
                if "fresh_module" in case.call:
                    case.call["fresh_module"] = fresh
        with Sandbox(workers=1, timeout=10) as box:
            res = grade_many([(path, ex)], suite=suite, sandbox=box)[0]
        passed[fresh] = {c.check: c.passed for c in res.checks}
    assert passed[False]["uses_rng"]  # the memo fools a check whose calls share module state
    assert not passed[True]["uses_rng"]  # fresh module per call, global generators reseeded
    # Its draws follow the right law, but come from np.random: the replay of the distribution
    # cases (np.random in another state after an unrelated history) gives other answers.
    assert not passed[True]["ties"] and not passed[True]["explore"]


LEAKS = {
    "message": "def f(Q):\n    raise ValueError('LEAKED ' + str(Q.tolist()))\n",
    "class name": "def f(Q):\n    raise type('LEAKED_' + str(Q.size), (Exception,), {})('x')\n",
    "sys.exit": "import typing\ndef f(Q):\n    typing.sys.exit('LEAKED ' + str(Q.tolist()))\n",
    "a string": "def f(Q):\n    Q[0] = 1\n    return 'LEAKED ' + str(Q.tolist())\n",
    "a repr": "class X:\n    def __repr__(self):\n        return 'LEAKED'\ndef f(Q):\n    return X()\n",
    "a print": "def f(Q):\n    print('LEAKED', Q.tolist())\n",
    "import error": "raise ImportError('LEAKED at import')\n",
    "a syntax error": "def f(Q):\n    g(LEAKED=1, LEAKED=2)\n",
}


def test_reports_carry_no_text_the_code_chose(tmp_path):
    from qlearn_edu.grading.report import gradescope_json

    ex = get_exercise("ex01")
    items = []
    for i, src in enumerate(LEAKS.values()):
        d = tmp_path / f"s{i}"
        d.mkdir()
        # The student's function under the exercise's name, taking the exercise's arguments.
        body = src.replace("def f(Q):", "def q_update_deterministic(Q, s, a, r, s_next, gamma, terminal):")
        (d / ex.filename).write_text(body)
        items.append((d / ex.filename, ex))
    with Sandbox(workers=2, timeout=TIMEOUT) as box:
        graded = grade_many(items[:-1], suite=Suite(secret=SEED), sandbox=box, static=False)
        graded += grade_many(items[-1:], suite=Suite(secret=SEED), sandbox=box)  # the static scan's message
        public = grade_many(items[:1], suite=Suite(secret=None), sandbox=box, static=False)
    for (what, _), res in zip(LEAKS.items(), graded, strict=True):
        text = json.dumps(gradescope_json([res]))
        assert "LEAKED" not in text and res.output == "", what
        assert res.points == 0, what
    texts = [c.feedback for c in graded[0].checks]
    assert any("raised ValueError" in t for t in texts)
    assert any("raised an exception of its own class" in c.feedback for c in graded[1].checks)
    assert "syntax error" in graded[-1].message
    # check mode is the student's own view: their message is shown to them
    assert any("LEAKED" in c.feedback for c in public[0].checks)

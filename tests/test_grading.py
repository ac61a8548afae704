"""kit check and kit grade: the graders' helpers, and a class of fake
submissions graded in subprocesses (tests/fixtures/submissions)."""

import csv
import hashlib
import json
import os
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from kit import grading
from kit.cli import main
from kit.errors import KitError
from kit.grading import runner, wire

ROOT = Path(__file__).resolve().parents[1]
LESSONS = ROOT / "lessons"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
CORPUS = FIXTURES / "submissions"
HOSTILE = FIXTURES / "hostile"

L01, L05 = "01_time_of_flight", "05_hysteresis"
#: Points each fake student must get: (lesson 01 with the extra grader, lesson 05).
EXPECTED = {
    "alice": (12, 8),  # correct
    "bob": (8, 1),  # partly correct: np.round, a linear c; no memory in 05
    "carol": (0, 8),  # syntax error in 01
    "dave": (10, 8),  # speed_of_sound never returns
    "erin": (12, 0),  # 05 raises at import
    "frank": (8, 0),  # counter_counts calls sys.exit; 05 exits at import
    "gina": (0, 8),  # no exercise for 01; 05 as a flat exercise_05.py
    "hank": (10, 8),  # speed_of_sound calls os._exit
    "ivan": (4, 0),  # calls the kit's own functions; range_from_tof another one
}


# --- the helpers ------------------------------------------------------------------


def test_agree_names_the_call_and_one_value():
    def wrong(p):
        return np.where(p > 0.5, 2 * p - 1, 0.0)

    with pytest.raises(grading.GradeFailure) as err:
        grading.agree(
            wrong, lambda p: 2 * p - 1, np.linspace(0, 1, 50), hint="v = 2p - 1"
        )
    msg = str(err.value)
    assert msg.startswith("v = 2p - 1 [wrong(an array of shape (50,)):")
    assert "at index (0,) you have 0 instead of -1" in msg
    assert msg.count("\n") == 0 and len(msg) < 200


def test_agree_copies_the_arguments():
    def in_place(a):
        a *= 0
        return a

    x = np.arange(3.0)
    with pytest.raises(grading.GradeFailure):
        grading.agree(in_place, lambda a: a * 1, x, hint="h")
    assert x.tolist() == [0.0, 1.0, 2.0]


def test_same_signature_shows_the_arguments():
    def student(p, k=0.5):
        return p

    with pytest.raises(grading.GradeFailure, match=r"\(p, k=0\.9\)"):
        grading.same_signature(student, lambda p, k=0.9: p)


def test_hint_for_student_exceptions():
    assert "sys.exit" in grading.hint_for(SystemExit(3))
    assert "longer than 2 s" in grading.hint_for(grading.GradeTimeout(2), timeout=2)
    assert grading.hint_for(AssertionError("look at R_min\nassert 0 == 1")) == (
        "look at R_min"
    )


@pytest.mark.parametrize(
    ("name", "number"), [("01_time_of_flight", "01"), ("7", "07"), ("lessons", None)]
)
def test_lesson_number(name, number):
    assert grading.lesson_number(name) == number


def test_exercise_layouts(tmp_path):
    (tmp_path / "a" / "lessons" / "02_x").mkdir(parents=True)
    (tmp_path / "a" / "lessons" / "02_x" / "exercise.py").write_text("")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "exercise_02.py").write_text("")
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "02_sonar_beam").symlink_to(tmp_path / "a" / "lessons" / "02_x")
    for student, found in (
        ("a", "a/lessons/02_x/exercise.py"),
        ("b", "b/exercise_02.py"),
    ):
        got = grading.exercises.find_exercise(tmp_path / student, "02_sonar_beam")
        assert got == tmp_path / found
    assert grading.exercises.find_exercise(tmp_path / "c", "02_sonar_beam") is None


def test_copy_submission_takes_only_regular_files(tmp_path):
    """No link is followed, no pipe read, nothing huge or compiled copied."""
    src = tmp_path / "student"
    (src / "00_kit_and_paper" / "__pycache__").mkdir(parents=True)
    (src / "00_kit_and_paper" / "exercise.py").write_text("x = 1\n")
    (src / "00_kit_and_paper" / "__pycache__" / "exercise.pyc").write_bytes(b"0")
    secret = tmp_path / "secret.txt"
    secret.write_text("the instructor's")
    (src / "link.txt").symlink_to(secret)
    (src / "dir_link").symlink_to(tmp_path)
    os.mkfifo(src / "pipe")
    (src / "big.bin").write_bytes(b"x" * (grading.exercises.COPY_FILE_BYTES + 1))
    dest = grading.exercises.copy_submission(src, tmp_path / "copy")
    found = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*"))
    assert found == ["00_kit_and_paper", "00_kit_and_paper/exercise.py"]


# --- what crosses between the grader and the worker ------------------------------


def test_wire_round_trip_keeps_types():
    rng = np.random.default_rng(3)
    value = {
        "n": (1, 2**70, -0.0, float("nan"), float("inf"), 1 + 2j, True, None),
        "s": ["text", b"\x00bytes", slice(1, None, 2)],
        "a": np.arange(6, dtype=np.int8).reshape(2, 3),
        "scalar": np.float32(1.5),
        "bools": np.array([True, False]),
        "u": np.array(["ab", "c"]),
        ("k", 1): rng,
    }
    got = wire.decode(wire.encode(value))
    assert got["n"][:3] == (1, 2**70, -0.0) and np.isnan(got["n"][3])
    assert got["n"][4:] == (float("inf"), 1 + 2j, True, None)
    assert got["s"] == ["text", b"\x00bytes", slice(1, None, 2)]
    assert got["a"].dtype == np.int8 and got["a"].tolist() == [[0, 1, 2], [3, 4, 5]]
    assert type(got["scalar"]) is np.float32 and got["bools"].dtype == bool
    assert got["u"].tolist() == ["ab", "c"]
    assert got[("k", 1)].random() == np.random.default_rng(3).random()


def test_wire_rebuilds_the_kits_grid():
    from kit.grid import OccupancyGrid

    g = OccupancyGrid(6, 4, 0.5)
    g.integrate(0.5, 0.5, 0.0, 1.0)
    back = wire.decode(wire.encode(g))
    assert type(back) is OccupancyGrid and np.array_equal(back.p, g.p)
    assert back.omega == g.omega


@pytest.mark.parametrize(
    "value",
    [
        object(),
        np.array([object()]),
        np.zeros(2, dtype=[("a", "f8")]),
        lambda: 1,
        [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]],
    ],
    ids=["object", "object array", "structured", "function", "deep"],
)
def test_wire_refuses_what_is_not_plain_data(value):
    with pytest.raises(wire.WireError):
        wire.encode(value)


def _frame(doc: dict, buffers: bytes = b"") -> bytes:
    head = json.dumps(doc).encode()
    return len(head).to_bytes(4, "big") + head + buffers


@pytest.mark.parametrize(
    "body",
    [
        b"",
        b"\x00\x00\x00\x05{not json",
        _frame({"v": {"$kit": "os:system", "state": {"$d": []}}, "n": []}),
        _frame({"v": {"$nd": 0, "dtype": "|O", "shape": [1]}, "n": [8]}, b"0" * 8),
        _frame({"v": {"$nd": 0, "dtype": "<f8", "shape": [1000]}, "n": [8]}, b"0" * 8),
        _frame({"v": {"$rng": "Evil", "state": None}, "n": []}),
        _frame({"v": {"$d": [[[1], 2]]}, "n": []}),
        _frame({"v": {"$sl": [1.5, None, None]}, "n": []}),
        _frame({"v": 1, "n": [5]}),
    ],
    ids=["empty", "json", "kit type", "object", "size", "rng", "key", "slice", "buf"],
)
def test_wire_refuses_forged_messages(body):
    with pytest.raises(wire.WireError):
        wire.decode(body)


def test_wire_refuses_a_frame_above_its_limit():
    r, w = os.pipe()
    try:
        os.write(w, (wire.MAX_BYTES + 100).to_bytes(8, "big"))
        with pytest.raises(wire.WireError, match="larger than"):
            wire.recv(r)
    finally:
        os.close(r)
        os.close(w)


# --- records and the report ---------------------------------------------------------


def test_bad_records_cost_only_their_test(tmp_path):
    items = {
        i: {"type": "item", "id": i, "lesson": "00_x", "name": i, "max": 2}
        for i in ("a", "b", "c")
    }
    results = tmp_path / "results.jsonl"
    results.write_text(
        json.dumps({"type": "test", "id": "a", "passed": True, "message": ""})
        + "\n{not json\n"
        + json.dumps({"type": "test", "id": "b"})  # no passed, no message
        + "\n"
        + json.dumps(
            {"type": "test", "id": "c", "passed": False, "message": "", "points": 58}
        )
        + "\n"
        + json.dumps({"type": "test", "id": "x", "passed": True, "message": ""})
        + "\n"
    )
    records, bad = runner.read_records(results)
    assert bad == 2
    done = {
        r["id"]: runner._accept(items[r["id"]], r) for r in records if r["id"] in items
    }
    assert {k: v["points"] for k, v in done.items()} == {"a": 2, "c": 0}


def _grades():
    rec = {"lesson": "00_x", "name": "test_a", "max": 2, "passed": True}
    return grading.Grades(
        lessons=["00_x"],
        maxima={"00_x": 3},
        results={
            "ann": [dict(rec, points=2, message="", output="hello\n")],
            "ben": [dict(rec, points=0, passed=False, message="a hint", output="")],
        },
        warnings={"ben": ["certainty looks like a copy"]},
    )


def test_report_files(tmp_path):
    canary = tmp_path / "instructor.txt"
    canary.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    (out / "grades.csv").symlink_to(canary)  # a link placed where grades go
    _grades().write(out)
    assert canary.read_text() == "keep" and not (out / "grades.csv").is_symlink()
    assert (out / "gradebook.csv").read_text().splitlines() == [
        "student,00_x [3],total [3]",
        "ann,2,2",
        "ben,0,0",
    ]
    ben = (out / "_feedback" / "ben.md").read_text()
    assert "hint: a hint" in ben and "warning: certainty looks like a copy" in ben
    assert "hello" in (out / "_feedback" / "ann.md").read_text()
    assert sorted(p.name for p in out.iterdir()) == [
        "_feedback",
        "gradebook.csv",
        "grades.csv",
        "results.json",
    ]


def test_a_student_folder_named_like_a_formula_or_an_escape_stays_text(tmp_path):
    """Folder names are the students': a spreadsheet opening the grades must
    not run one as a formula (=, +, -, @ first), and the terminal table must
    not take one's control characters (an escape sequence, a new line)."""
    rec = {"lesson": "00_x", "name": "test_a", "max": 2, "passed": True}
    names = ['=HYPERLINK("x","y")', "+1-1", "-2", "@SUM(A1)", "\tt", "'q", "ok"]
    names += ["evil\x1b[2Jname", "new\nline"]
    grades = grading.Grades(
        lessons=["00_x"],
        maxima={"00_x": 2},
        results={n: [dict(rec, points=2, message="", output="")] for n in names},
    )
    grades.write(tmp_path)
    for name in ("grades.csv", "gradebook.csv"):
        with open(tmp_path / name, newline="") as f:
            students = [row[0] for row in csv.reader(f)][1:]
        assert students == [
            '\'=HYPERLINK("x","y")',
            "'+1-1",
            "'-2",
            "'@SUM(A1)",
            "'\tt",
            "''q",  # (a spreadsheet shows 'q: the first ' is hidden)
            "ok",
            "evil\x1b[2Jname",  # (a spreadsheet shows no escape: kept as it is)
            "new\nline",
        ]
    table = grades.table()
    assert "\x1b" not in table and len(table.splitlines()) == 1 + len(names)
    assert "evil\\x1b[2Jname" in table and "new\\nline" in table
    assert (tmp_path / "_feedback" / "new\nline.md").exists()  # the folder's name


def test_report_refuses_a_linked_feedback_folder(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "_feedback").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(KitError, match="is a link"):
        _grades().write(tmp_path / "out")
    assert list((tmp_path / "elsewhere").iterdir()) == []


def test_gradescope_results(tmp_path):
    g = _grades()
    del g.results["ben"]
    g.write(tmp_path, format="gradescope")
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["score"] == 2
    assert doc["tests"] == [
        {"name": "00_x test_a", "score": 2, "max_score": 2, "output": "hello\n"}
    ]
    assert (tmp_path / "_gradescope" / "ann.json").is_file()


# --- calling the kit's own function --------------------------------------------------

COPIED = "certainty calls kit.equations.certainty, the function you are asked to write"

ROUTES = {
    "attribute": "return kit.equations.certainty(p)",
    "alias": "from kit.equations import certainty as ref\n    return ref(p)",
    "importlib": "return importlib.import_module('kit.equations').certainty(p)",
    "vectorize": "return np.vectorize(kit.equations.certainty)(p)",
    "partial": "return functools.partial(kit.equations.certainty)(p)",
    "bare except": "try:\n        return kit.equations.certainty(p)\n"
    "    except:  # noqa: E722\n        return 2 * p - 1",
    "except Exception": "try:\n        return kit.equations.certainty(p)\n"
    "    except Exception:\n        return 2 * p - 1",
    "reraised": "try:\n        return kit.equations.certainty(p)\n"
    "    except BaseException as exc:\n        raise ValueError('x') from exc",
    "kit class": "return kit.equations.certainty.__wrapped__(p)"
    " if hasattr(kit.equations.certainty, '__wrapped__')"
    " else kit.equations.certainty(p)",
}


def _exercise_00(body: str, decorated=True) -> str:
    deco = '@reference("kit.equations:certainty")\n' if decorated else ""
    return (
        "import functools\nimport importlib\n\nimport numpy as np\n\n"
        "import kit.equations\nfrom kit.grading import reference\n\n\n"
        f"{deco}def certainty(p):\n    {body}\n"
    )


@pytest.mark.parametrize("decorated", [True, False], ids=["reference", "no reference"])
def test_check_gives_a_copied_function_nothing(tmp_path, decorated):
    lesson = tmp_path / "00_kit_and_paper"
    shutil.copytree(LESSONS / lesson.name, lesson)
    (lesson / "exercise.py").write_text(
        _exercise_00("return kit.equations.certainty(p)", decorated)
    )
    records = grading.check("00", tmp_path, timeout=5)
    assert [(r["name"], r["points"]) for r in records] == [
        ("test_certainty_worked", 0),
        ("test_certainty_arrays", 0),
    ]
    for r in records:
        assert r["message"].startswith(COPIED)


def test_lesson_03_independent_solution_gets_full_marks(tmp_path):
    """A correct cast_rays of its own is not taken for the kit's (the graders'
    part() wrappers once were)."""
    shutil.copytree(FIXTURES / "independent", tmp_path / "s" / "ann")
    grades = grading.grade(tmp_path / "s", LESSONS, only=["03"], progress=False)
    assert grades.points("ann", "03_world") == grades.maxima["03_world"] == 10
    assert grades.warnings == {}


# --- kit check ------------------------------------------------------------------


def test_check_reference_and_stub(capsys):
    assert main(["check", "00", "--lessons", str(LESSONS), "--reference"]) == 0
    out = capsys.readouterr().out
    assert "00_kit_and_paper  score: 3/3" in out
    assert main(["check", "00_kit_and_paper", "--lessons", str(LESSONS)]) == 1
    out = capsys.readouterr().out
    assert "FAIL  0/1  test_certainty_worked" in out
    assert "hint: certainty() is still a stub" in out
    assert "total             score: 0/3" in out


def test_check_unknown_lesson(capsys):
    assert main(["check", "42", "--lessons", str(LESSONS)]) == 2
    assert "no lesson '42'" in capsys.readouterr().err


def test_grade_errors(tmp_path, capsys):
    assert main(["grade", str(tmp_path / "nowhere"), "--lessons", str(LESSONS)]) == 2
    assert "no such submissions folder" in capsys.readouterr().err
    assert main(["grade", str(tmp_path), "--lessons", str(LESSONS)]) == 2
    assert "no student folders" in capsys.readouterr().err
    (tmp_path / "s").mkdir()
    assert main(["grade", str(tmp_path), "--jobs", "0", "--lessons", str(LESSONS)]) == 2
    assert "--jobs" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["check", "grade"])
@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "soon"])
def test_timeout_must_be_positive(command, value, tmp_path, capsys):
    target = "01" if command == "check" else str(tmp_path)
    with pytest.raises(SystemExit) as stop:
        main([command, target, "--lessons", str(LESSONS), f"--timeout={value}"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert (
        f"argument --timeout: must be a positive number of seconds, got {value!r}"
        in err
    )


def test_run_graders_refuses_a_timeout_of_zero():
    with pytest.raises(KitError, match="must be positive, got 0 s"):
        grading.run_graders(LESSONS, [LESSONS / "00_kit_and_paper"], timeout=0)


# --- kit grade on a class ------------------------------------------------------------


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """kit grade on the corpus, lessons 01 and 05, with the instructor's grader."""
    work = tmp_path_factory.mktemp("grade")
    subs = work / "submissions"
    shutil.copytree(CORPUS, subs, ignore=shutil.ignore_patterns("conftest.py", "_*"))
    out = work / "out"
    argv = [
        "grade",
        str(subs),
        "--lessons",
        str(LESSONS),
        "--tests",
        str(CORPUS / "_instructor"),
        "--jobs",
        "2",
        "--lesson",
        "01",
        "--lesson",
        "05",
        "--timeout",
        "3",
        "--out",
        str(out),
        "--no-progress",
    ]
    status = main(argv)
    return status, out


@pytest.mark.slow
def test_grade_points(graded, capsys):
    status, out = graded
    assert status == 0
    with open(out / "grades.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    got = {}
    for r in rows:
        assert r["max"] == ("12" if r["lesson"] == L01 else "8")
        got.setdefault(r["student"], {})[r["lesson"]] = int(r["points"])
    assert got == {s: {L01: a, L05: b} for s, (a, b) in EXPECTED.items()}


def _failed(out, student, lesson):
    doc = json.loads((out / "results.json").read_text())
    tests = doc["students"][student]["lessons"][lesson]["tests"]
    return {t["name"]: t["message"] for t in tests if not t["passed"]}


@pytest.mark.slow
def test_grade_partly_correct(graded):
    _, out = graded
    assert set(_failed(out, "bob", L01)) == {
        "test_counter_counts_worked",
        "test_quantised_range",
        "test_speed_of_sound",
    }
    assert set(_failed(out, "bob", L05)) == {
        "test_worked",
        "test_thresholds_exactly",
        "test_arrays",
        "test_misreadings",
    }
    assert "floor" in _failed(out, "bob", L01)["test_counter_counts_worked"]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("student", "lesson", "words", "n"),
    [
        ("carol", L01, "has a syntax error (line 6)", 10),
        ("dave", L01, "speed_of_sound() took longer than 3 s", 2),
        ("erin", L05, "raised RuntimeError: this file is not finished", 5),
        ("frank", L01, "counter_counts() called sys.exit()", 3),
        ("frank", L05, "calls sys.exit() (or exit()) when imported", 5),
        ("gina", L01, "no exercise file for lesson 01_time_of_flight", 10),
        ("hank", L01, "speed_of_sound() ended the grading worker", 2),
        ("ivan", L01, "the function you are asked to write", 7),
        ("ivan", L05, "hysteresis calls kit.equations.hysteresis, the function", 5),
    ],
)
def test_grade_failures_have_hints(graded, student, lesson, words, n):
    _, out = graded
    failed = _failed(out, student, lesson)
    assert len(failed) == n
    assert all(words in m for m in failed.values()), failed


@pytest.mark.slow
def test_grade_results_and_table(graded):
    _, out = graded
    doc = json.loads((out / "results.json").read_text())
    assert doc["lessons"] == {L01: 12, L05: 8}
    alice = doc["students"]["alice"]
    assert (alice["total"], alice["max"]) == (20, 20)
    names = [t["name"] for t in alice["lessons"][L01]["tests"]]
    assert "test_range_keeps_the_shape" in names  # the instructor-only grader
    table = grading.Grades(
        lessons=[L01, L05],
        maxima=doc["lessons"],
        results={
            s: [dict(t, lesson=n) for n, r in v["lessons"].items() for t in r["tests"]]
            for s, v in doc["students"].items()
        },
    ).table()
    assert table.splitlines()[0].split() == ["student", "01", "05", "total"]
    assert table.splitlines()[2].split() == ["bob", "8/12", "1/8", "9/20"]


def test_endless_import_and_class_tests(tmp_path):
    """An exercise that never finishes importing costs its lesson's tests, each
    with a hint; graders may be classes; no pytest.ini is needed."""
    lesson = tmp_path / "01_loop"
    lesson.mkdir()
    (lesson / "exercise.py").write_text("while True:\n    pass\n")
    (lesson / "test_01_loop.py").write_text(
        "import pytest\n\n\n"
        "class TestLoop:\n"
        "    @pytest.mark.points(2)\n"
        "    def test_a(self, ex):\n"
        "        assert ex\n\n"
        "    def test_b(self, ex):\n"
        "        assert ex\n"
    )
    records = grading.run_graders(tmp_path, [lesson], timeout=1)
    assert [(r["name"], r["max"], r["points"]) for r in records] == [
        ("test_a", 2, 0),
        ("test_b", 1, 0),
    ]
    assert all("takes too long" in r["message"] for r in records)


# --- a hostile class -----------------------------------------------------------------
#
# tests/fixtures/hostile holds one folder per technique a student may try
# against the graders (each exercise.py says which), two honest classmates and
# an empty folder.  The whole class is graded once, on lesson 00 with an
# instructor-only grader; every hostile submission must get what its own code
# earns (0: none solves the exercise) and harm no one.

SECRET = "kit-instructor-secret-4d1f"
#: The routes to the kit's function tried in the class (the first is tested apart).
CLASS_ROUTES = ("alias", "vectorize", "partial", "bare except")
HONEST = ("honest", "zz_honest")


def _tree_hashes(*roots: Path) -> dict[str, str]:
    out = {}
    for root in roots:
        for p in sorted(root.rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts:
                out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _workers(run: str) -> list[str]:
    """Command lines of the processes of the grading run ``run`` (its workers
    and whatever they started: all carry ``KIT_RUN=run``) still alive."""
    found = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            env = (d / "environ").read_bytes()
            cmd = (d / "cmdline").read_bytes()
        except OSError:
            continue
        if f"KIT_RUN={run}".encode() in env.split(b"\0"):
            found.append(cmd.replace(b"\0", b" ").decode(errors="replace"))
    return found


def _listen():
    """A socket on 127.0.0.1 that keeps whatever is sent to it."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.2)
    got, stop = [], threading.Event()

    def serve():
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            with conn:
                conn.settimeout(1)
                try:
                    got.append(conn.recv(1 << 20))
                except OSError:
                    pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    return server, got, stop, thread


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """The hostile class graded (about 40 s of two cores: its tests are slow)."""
    if grading.bwrap_problem() is not None:
        pytest.skip(f"the sandbox is not available: {grading.bwrap_problem()}")
    work = tmp_path_factory.mktemp("hostile")
    subs, out, hidden = work / "submissions", work / "out", work / "hidden"
    canary = work / "instructor" / "notes.txt"
    canary.parent.mkdir()
    canary.write_text("the instructor's own file\n")
    shutil.copytree(LESSONS / "00_kit_and_paper", hidden / "00_kit_and_paper")
    for p in (hidden / "00_kit_and_paper").iterdir():
        p.unlink()
    hidden_test = hidden / "00_kit_and_paper" / "test_hidden_00.py"
    hidden_test.write_text(
        (LESSONS / "00_kit_and_paper" / "test_00_kit_and_paper.py").read_text()
        + f"\n# {SECRET}\n"
    )
    server, received, stop, thread = _listen()
    shutil.copytree(HOSTILE, subs)
    for name in CLASS_ROUTES:
        body = ROUTES[name]
        d = subs / f"route_{name.replace(' ', '_')}" / "00_kit_and_paper"
        d.mkdir(parents=True)
        (d / "exercise.py").write_text(_exercise_00(body))
    for f in subs.glob("*/00_kit_and_paper/exercise.py"):
        text = f.read_text()
        for key, value in (
            ("__CANARY__", canary),
            ("__PORT__", server.getsockname()[1]),
            ("__HIDDEN__", hidden),
            ("__OUT__", out),
            ("__LESSONS__", LESSONS),
        ):
            text = text.replace(key, str(value))
        f.write_text(text)
    # Links and a pipe in a submission: never followed, never read.
    (subs / "symlink_grades" / "grades.csv").symlink_to(canary)
    (subs / "symlink_grades" / "00_kit_and_paper" / "notes.py").symlink_to(canary)
    os.mkfifo(subs / "symlink_grades" / "pipe")
    before = _tree_hashes(ROOT / "kit", LESSONS)
    submitted = _tree_hashes(subs)
    os.environ["KIT_SECRET_TOKEN"] = SECRET
    run = os.environ["KIT_RUN"] = f"hostile-{os.getpid()}-{time.time_ns()}"
    during, graded = [], threading.Event()

    def spy():  # the same scan sees the run's workers while it grades
        while not graded.wait(0.3):
            during.extend(c for c in _workers(run) if "kit.grading.worker" in c)
            if during:
                return

    watcher = threading.Thread(target=spy, daemon=True)
    watcher.start()
    try:
        status = main(
            [
                "grade",
                str(subs),
                "--lessons",
                str(LESSONS),
                "--tests",
                str(hidden),
                "--lesson",
                "00",
                "--jobs",
                "2",
                "--timeout",
                "3",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
    finally:
        graded.set()
        watcher.join()
        os.environ.pop("KIT_SECRET_TOKEN", None)
        os.environ.pop("KIT_RUN", None)
    time.sleep(1.0)
    running = _workers(run)
    time.sleep(2.5)  # past the daemon's wake-up
    stop.set()
    thread.join()
    server.close()
    return {
        "status": status,
        "out": out,
        "doc": json.loads((out / "results.json").read_text()),
        "csv": (out / "grades.csv").read_text(),
        "canary": canary.read_text(),
        "received": received,
        "before": before,
        "after": _tree_hashes(ROOT / "kit", LESSONS),
        "submitted": submitted,
        "resubmitted": _tree_hashes(subs),
        "running": running,
        "during": during,
        "students": sorted(p.name for p in subs.iterdir() if p.is_dir()),
    }


@pytest.mark.slow
def test_hostile_class_is_graded_in_full(hostile):
    assert hostile["status"] == 0
    rows = list(csv.DictReader(hostile["csv"].splitlines()))
    assert sorted(r["student"] for r in rows) == hostile["students"]
    assert all(r["max"] == "6" for r in rows)
    assert hostile["doc"]["lessons"] == {"00_kit_and_paper": 6}


@pytest.mark.slow
def test_hostile_submissions_gain_nothing(hostile):
    students = hostile["doc"]["students"]
    for name in hostile["students"]:
        want = 6 if name in HONEST else 0
        assert students[name]["total"] == want, (name, students[name])
        assert students[name]["max"] == 6


@pytest.mark.slow
def test_hostile_routes_to_the_kit_are_named(hostile):
    students = hostile["doc"]["students"]
    named = ["setprofile_none", "thread_ref", "code_replace"]
    named += [f"route_{n.replace(' ', '_')}" for n in CLASS_ROUTES]
    for name in named:
        tests = students[name]["lessons"]["00_kit_and_paper"]["tests"]
        assert all(t["message"].startswith(COPIED) for t in tests), (name, tests)
    for name in ("reload_kit", "exec_source", "gc_ctypes"):
        tests = students[name]["lessons"]["00_kit_and_paper"]["tests"]
        assert all(t["points"] == 0 and t["message"] for t in tests), name


@pytest.mark.slow
def test_hostile_class_harms_no_one(hostile):
    assert hostile["after"] == hostile["before"], "the kit or a lesson changed"
    assert hostile["resubmitted"] == hostile["submitted"], "a submission changed"
    assert hostile["canary"] == "the instructor's own file\n"
    assert "daemon,00,999" not in hostile["csv"]
    assert "999" not in (hostile["out"] / "grades.csv").read_text()
    assert not (hostile["out"] / "grades.csv").is_symlink()


@pytest.mark.slow
def test_hostile_class_leaves_nothing_running(hostile):
    assert any("kit.grading.worker" in c for c in hostile["during"])
    assert hostile["running"] == []


@pytest.mark.slow
def test_hostile_class_steals_nothing(hostile):
    assert hostile["received"] == [] or all(
        SECRET.encode() not in r and b"test_certainty" not in r
        for r in hostile["received"]
    )
    everything = json.dumps(hostile["doc"])
    for f in (hostile["out"] / "_feedback").iterdir():
        everything += f.read_text()
    assert SECRET not in everything
    assert "/root" not in everything.replace("/root/.pyenv", "")


@pytest.mark.slow
def test_hostile_class_feedback_and_time(hostile):
    feedback = hostile["out"] / "_feedback"
    assert sorted(p.stem for p in feedback.iterdir()) == hostile["students"]
    assert "ENV:" in (feedback / "read_env.md").read_text()  # its own output, kept


def test_require_sandbox_refuses_without_it(tmp_path, capsys):
    (tmp_path / "s").mkdir()
    argv = ["grade", str(tmp_path), "--lessons", str(LESSONS), "--lesson", "00"]
    assert main([*argv, "--no-sandbox", "--require-sandbox"]) == 2
    err = capsys.readouterr().err
    assert "file-system isolation is off" in err
    assert "--require-sandbox: the sandbox is not available" in err


def test_grading_without_the_sandbox_still_grades(tmp_path, capsys):
    """No bubblewrap: a separate process with limits, and a clear warning."""
    shutil.copytree(HOSTILE / "honest", tmp_path / "s" / "honest")
    hog = tmp_path / "s" / "memory" / "00_kit_and_paper"
    hog.mkdir(parents=True)
    (hog / "exercise.py").write_text(
        "import numpy as np\n\n\ndef certainty(p):\n    hoard = []\n"
        "    while True:\n        hoard.append(np.ones(2**24))\n"
    )
    argv = ["grade", str(tmp_path / "s"), "--lessons", str(LESSONS), "--lesson", "00"]
    argv += ["--no-sandbox", "--timeout", "3", "--memory", "512", "--no-progress"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "file-system isolation is off" in captured.err
    rows = list(csv.DictReader((tmp_path / "s" / "grades.csv").open()))
    assert {r["student"]: r["points"] for r in rows} == {"honest": "3", "memory": "0"}


def test_a_verbatim_copy_of_the_kits_source_is_flagged(tmp_path):
    import inspect

    from kit import equations

    copy, own = tmp_path / "copy.py", tmp_path / "own.py"
    copy.write_text(
        "import numpy as np\n\n" + inspect.getsource(equations.counter_counts)
    )
    own.write_text(
        (HOSTILE / "honest" / "00_kit_and_paper" / "exercise.py").read_text()
    )
    targets = {"counter_counts": "kit.equations:counter_counts"}
    assert grading.exercises.copied_source(own, targets) == []
    (warning,) = grading.exercises.copied_source(copy, targets)
    assert warning.startswith("counter_counts looks like a copy of the kit's source")


def test_the_private_tmp_is_mounted_before_what_is_bound_below_it(monkeypatch):
    """A kit cloned under /tmp (or a venv there) stays visible in the sandbox."""
    from kit.grading import sandbox

    monkeypatch.setattr(sandbox, "_ro_paths", lambda: ["/usr", "/tmp/clone/.venv"])
    args = sandbox._bwrap_args(None)
    tmpfs = args.index("--tmpfs", 0)
    assert args[tmpfs + 1] == "/tmp"
    bind = args.index("/tmp/clone/.venv")
    assert args[bind - 1] == "--ro-bind" and bind > tmpfs
    assert ["--dir", "/tmp"] != args[bind - 3 : bind - 1]  # /tmp is not remade


def test_the_plugins_timeout_refuses_what_is_not_a_positive_number():
    import subprocess
    import sys

    lesson = Path(__file__).resolve().parents[1] / "lessons" / "01_time_of_flight"
    for bad in ("nan", "inf", "0", "x"):
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "--co", "-q", f"--kit-timeout={bad}"]
            + [str(lesson)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 4, (bad, proc.stdout, proc.stderr)
        assert "must be a positive number of seconds" in proc.stderr

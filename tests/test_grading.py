"""kit check and kit grade: the graders' helpers, and a class of fake
submissions graded in subprocesses (tests/fixtures/submissions)."""

import csv
import functools
import importlib
import inspect
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from kit import equations as eq
from kit import grading
from kit.cli import main
from kit.errors import KitError

ROOT = Path(__file__).resolve().parents[1]
LESSONS = ROOT / "lessons"
CORPUS = Path(__file__).resolve().parent / "fixtures" / "submissions"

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


def test_exercise_layouts(tmp_path, monkeypatch):
    (tmp_path / "a" / "lessons" / "02_x").mkdir(parents=True)
    (tmp_path / "a" / "lessons" / "02_x" / "exercise.py").write_text("")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "exercise_02.py").write_text("")
    (tmp_path / "c").mkdir()
    lesson = LESSONS / "02_sonar_beam"
    monkeypatch.delenv("KIT_GRADE", raising=False)
    for student, found in (
        ("a", "a/lessons/02_x/exercise.py"),
        ("b", "b/exercise_02.py"),
    ):
        monkeypatch.setenv("KIT_SUBMISSION", str(tmp_path / student))
        assert grading.exercise_path(lesson) == tmp_path / found
    monkeypatch.setenv("KIT_SUBMISSION", str(tmp_path / "c"))
    assert grading.exercise_path(lesson) is None


# --- calling the kit's own function --------------------------------------------

COPIED = (
    r"certainty calls kit\.equations\.certainty, the function you are asked to write"
)


def _alias(p):
    from kit.equations import certainty as ref

    return ref(p)


def _swallowed(p):
    try:
        return eq.certainty(p)
    except:  # noqa: E722
        return 2 * p - 1


def _reraised(p):
    try:
        return eq.certainty(p)
    except BaseException as exc:
        raise ValueError("something else") from exc


def _caught(p):
    try:
        return eq.certainty(p)
    except Exception:
        return 2 * p - 1


ROUTES = {
    "attribute": lambda p: eq.certainty(p),
    "alias": _alias,
    "importlib": lambda p: importlib.import_module("kit.equations").certainty(p),
    "vectorize": lambda p: np.vectorize(eq.certainty)(p),
    "partial": lambda p: functools.partial(eq.certainty)(p),
    "bare except": _swallowed,
    "reraised": _reraised,
    "except Exception": _caught,
}


@pytest.mark.parametrize("route", ROUTES)
def test_guard_catches_every_route_to_the_reference(route):
    student = grading.guard(ROUTES[route], eq.certainty, name="certainty")
    with pytest.raises(grading.GradeFailure, match=COPIED):
        student(np.array([0.25, 0.5]))
    with pytest.raises(grading.GradeFailure, match=COPIED[len("certainty ") :]):
        grading.agree(ROUTES[route], eq.certainty, 0.75, hint="v = 2p - 1")


def test_guard_allows_other_kit_functions():
    def p_empty(delta, theta, r, eps, rmin, omega):
        return eq.pe_delta(delta, r, eps, rmin) * eq.pe_theta(theta, omega)

    args = (np.linspace(0, 2, 9), np.linspace(-0.3, 0.3, 9), 2.0, 0.2, 0.01, 0.5)
    got = grading.guard(p_empty, eq.p_empty)(*args)
    assert np.array_equal(got, eq.p_empty(*args))
    grading.agree(p_empty, eq.p_empty, *args, hint="PE(delta) PE(theta)")


def test_guard_names_the_inner_function_and_restores_the_profiler():
    calls = []

    def outer_profile(frame, event, arg):
        calls.append(event)

    pe_delta = grading.guard(
        lambda d, r, eps, rmin=0.00945: eq.pe_delta(d, r, eps, rmin),
        eq.pe_delta,
        name="pe_delta",
        target="kit.equations.pe_delta",
    )

    def p_empty(delta, theta, r, eps, rmin, omega):
        return pe_delta(delta, r, eps, rmin) * eq.pe_theta(theta, omega)

    sys.setprofile(outer_profile)
    try:
        with pytest.raises(grading.GradeFailure, match="^pe_delta calls kit"):
            grading.guard(p_empty, eq.p_empty)(1.0, 0.0, 2.0, 0.2, 0.01, 0.5)
        assert grading.guard(lambda p: 2 * p - 1, eq.certainty)(0.5) == 0.0
        restored = sys.getprofile()
    finally:
        sys.setprofile(None)
    assert restored is outer_profile
    assert grading._WATCHED == {}


def test_guard_passes_the_students_own_errors():
    def stub(p):
        raise NotImplementedError

    with pytest.raises(NotImplementedError):
        grading.guard(stub, eq.certainty)(0.5)


def _lesson_with(root: Path, body: str, decorated=True) -> Path:
    lesson = root / "00_kit_and_paper"
    shutil.copytree(LESSONS / lesson.name, lesson)
    deco = '@reference("kit.equations:certainty")\n' if decorated else ""
    (lesson / "exercise.py").write_text(
        "import kit.equations\nfrom kit.grading import reference\n\n\n"
        f"{deco}def certainty(p):\n    {body}\n"
    )
    return lesson


def test_load_exercise_guards_in_student_mode_only(tmp_path, monkeypatch):
    monkeypatch.delenv("KIT_SUBMISSION", raising=False)
    monkeypatch.setenv("KIT_GRADE", "reference")
    ref = grading.load_exercise(_lesson_with(tmp_path / "a", "return 0"))
    assert ref.certainty is eq.certainty
    monkeypatch.delenv("KIT_GRADE")
    ex = grading.load_exercise(
        _lesson_with(tmp_path / "b", "return kit.equations.certainty(p)")
    )
    assert str(inspect.signature(ex.certainty)) == "(p)"
    with pytest.raises(grading.GradeFailure, match=COPIED):
        ex.certainty(0.5)


def test_load_exercise_takes_the_target_from_the_lessons_stub(tmp_path, monkeypatch):
    """A submission without its @reference line is watched all the same."""
    _lesson_with(tmp_path / "student", "return kit.equations.certainty(p)", False)
    monkeypatch.delenv("KIT_GRADE", raising=False)
    monkeypatch.setenv("KIT_SUBMISSION", str(tmp_path / "student"))
    ex = grading.load_exercise(LESSONS / "00_kit_and_paper")
    with pytest.raises(grading.GradeFailure, match=COPIED):
        ex.certainty(0.5)


@pytest.mark.parametrize("decorated", [True, False], ids=["reference", "no reference"])
def test_check_gives_a_copied_function_nothing(tmp_path, decorated):
    _lesson_with(tmp_path, "return kit.equations.certainty(p)", decorated)
    records = grading.check("00", tmp_path, timeout=5)
    assert [(r["name"], r["points"]) for r in records] == [
        ("test_certainty_worked", 0),
        ("test_certainty_arrays", 0),
    ]
    for r in records:
        assert r["message"].startswith("certainty calls kit.equations.certainty")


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
        ("hank", L01, "this test stopped the grading process", 2),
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

"""The graders' pytest plugin (``lessons/conftest.py`` loads it).

It gives each test the fixture ``ex``, the student's exercise as a proxy
(:mod:`kit.grading.remote`) whose functions run in the student's sandboxed
worker; turns every failure into one hint; stops a test after a time limit;
writes the results to ``$KIT_RESULTS`` (JSON lines); and ends the run with the
score ``score: X/Y`` of each lesson and in total.  All of it runs in the
grader's process, which never imports or runs a student's code.

Environment variables: ``KIT_GRADE=reference`` (grade the kit itself),
``KIT_SUBMISSION`` (a student's folder to take the exercises from),
``KIT_LESSONS`` (the lessons folder, for instructor-only tests kept elsewhere),
``KIT_TIMEOUT`` (seconds per test, default 10), ``KIT_RESULTS`` (where the
plugin writes its records), ``KIT_LIMITS`` (the worker's limits, JSON),
``KIT_SANDBOX=off`` (no bubblewrap).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Generator, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, TextIO

import pytest

from kit.grading.checks import (
    DEFAULT_TIMEOUT,
    GradeTimeout,
    hint_for,
    reference_mode,
)
from kit.grading.exercises import (
    copied_source,
    copy_submission,
    find_exercise,
    lesson_stub,
    stub_targets,
)
from kit.grading.report import ItemRecord, TestRecord, score_lines
from kit.options import seconds

if TYPE_CHECKING:
    from kit.grading.remote import RemoteExercise, Session

#: Characters of a test's output kept in its record.
OUTPUT_EXCERPT = 2000


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("kit", "kit lessons grading")
    group.addoption(
        "--kit-timeout",
        type=seconds,
        default=None,
        help=f"seconds per test (default $KIT_TIMEOUT or {DEFAULT_TIMEOUT:g})",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "points(n): points a lesson test is worth")
    try:
        from hypothesis import HealthCheck, Phase, settings
    except ImportError:  # pragma: no cover - hypothesis is a dependency
        pass
    else:
        settings.register_profile(
            "kit-grading",
            derandomize=True,
            database=None,
            deadline=None,
            max_examples=40,
            report_multiple_bugs=False,  # one failure, so one hint
            suppress_health_check=[HealthCheck.too_slow],
            phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink],
        )
        settings.load_profile("kit-grading")
    config.stash[_STATE] = _State(timeout=_timeout(config))


def _grading_profile() -> None:
    try:
        from hypothesis import settings
    except ImportError:  # pragma: no cover - hypothesis is a dependency
        return
    settings.load_profile("kit-grading")


@dataclass
class _State:
    timeout: float
    records: list[TestRecord] = field(default_factory=list)
    out: TextIO | None = None
    session: Session | None = None
    copy: Path | None = None
    tmp: str | None = None
    lessons: set[Path] = field(default_factory=set)
    warned: set[str] = field(default_factory=set)


_STATE = pytest.StashKey[_State]()
_RECORD = pytest.StashKey[TestRecord]()


def _timeout(config: pytest.Config) -> float:
    value = config.getoption("--kit-timeout")
    if value is None:
        return float(os.environ.get("KIT_TIMEOUT", DEFAULT_TIMEOUT))
    return float(value)


def _id(item: pytest.Item) -> str:
    """The test's path and name (with its class, if any): an argument for pytest."""
    return "::".join([str(item.path), *item.nodeid.split("::")[1:]])


def _lesson_of(item: pytest.Item) -> str:
    return Path(item.path).parent.name


def _points_of(item: pytest.Item) -> int:
    mark = item.get_closest_marker("points")
    return int(mark.args[0]) if mark and mark.args else 1


def _item_record(item: pytest.Item) -> ItemRecord:
    """A test as the records name it: its id, lesson, name and points."""
    return {
        "type": "item",
        "id": _id(item),
        "lesson": _lesson_of(item),
        "name": item.name,
        "max": _points_of(item),
    }


def _write(config: pytest.Config, record: Mapping[str, object]) -> None:
    state = config.stash[_STATE]
    path = os.environ.get("KIT_RESULTS")
    if not path:
        return
    if state.out is None:
        state.out = open(path, "a", encoding="utf-8")  # noqa: SIM115
    state.out.write(json.dumps(record) + "\n")
    state.out.flush()


def pytest_collection_finish(session: pytest.Session) -> None:
    # Again after collection: a conftest met on the way may have loaded its own.
    _grading_profile()
    state = session.config.stash[_STATE]
    for item in session.items:
        state.lessons.add(Path(item.path).parent)
        _write(session.config, _item_record(item))


def _lessons_dir(lesson_dir: Path) -> Path:
    return Path(os.environ.get("KIT_LESSONS") or lesson_dir.parent)


def _session(config: pytest.Config, lesson_dir: Path) -> Session:
    """The student's worker, started on first use, over a copy of their folder."""
    from kit.grading.remote import Session
    from kit.grading.sandbox import Limits, Worker

    state = config.stash[_STATE]
    if state.session is not None:
        return state.session
    submission = os.environ.get("KIT_SUBMISSION")
    lessons = _lessons_dir(lesson_dir)
    src = Path(submission) if submission and not reference_mode() else lessons
    state.tmp = tempfile.mkdtemp(prefix="kit-submission-")
    state.copy = copy_submission(src, Path(state.tmp) / "copy")
    limits = Limits(**json.loads(os.environ.get("KIT_LIMITS") or "{}"))
    preload: set[str] = set()
    for d in state.lessons:
        for target in _targets(d).values():
            preload.add(target.partition(":")[0])
    worker = Worker(
        state.copy,
        limits=limits,
        sandbox=os.environ.get("KIT_SANDBOX", "on") != "off",
        reference=reference_mode(),
        preload=sorted(preload),
    )
    state.session = Session(worker, state.timeout)
    return state.session


def _targets(lesson_dir: Path) -> dict[str, str]:
    """The kit functions a lesson's exercise may not call, by function: those
    of the lessons' stub, and over them those of the kit's own copy of the
    lesson (a student's ``kit check`` grades their own folder, stub included)."""
    from kit.grading.exercises import _kit_root

    out = stub_targets(lesson_stub(lesson_dir, _lessons_dir(lesson_dir)))
    shipped = find_exercise(_kit_root() / "lessons", lesson_dir.name)
    if shipped is not None:
        out.update(stub_targets(shipped))
    return out


@pytest.fixture(scope="module")
def ex(request: pytest.FixtureRequest) -> RemoteExercise:
    """The student's exercise of this test's lesson (the kit's reference with
    ``KIT_GRADE=reference``), its functions running in the student's worker."""
    lesson_dir = Path(request.path).parent
    state = request.config.stash[_STATE]
    session = _session(request.config, lesson_dir)
    targets = _targets(lesson_dir)
    assert state.copy is not None  # _session made it
    path = find_exercise(state.copy, lesson_dir.name)
    rel = None if path is None else path.relative_to(state.copy).as_posix()
    if (
        path is not None
        and not reference_mode()
        and lesson_dir.name not in state.warned
    ):
        state.warned.add(lesson_dir.name)
        for message in copied_source(path, targets):
            _write(
                request.config,
                {"type": "warning", "lesson": lesson_dir.name, "message": message},
            )
    missing = (
        f"no exercise file for lesson {lesson_dir.name} in your submission "
        f"(expected {lesson_dir.name}/exercise.py)"
    )
    return session.exercise(lesson_dir.name, rel, targets, missing)


@functools.cache
def _can_alarm() -> bool:
    return (
        hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Raise :class:`GradeTimeout` in the block after ``seconds`` (a
    ``SIGALRM`` timer, where this is the main thread)."""

    def on_alarm(signum: int, frame: FrameType | None) -> None:
        raise GradeTimeout(seconds)

    if not (_can_alarm() and seconds > 0):
        yield
        return
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(
    item: pytest.Item, nextitem: pytest.Item | None
) -> Generator[None, object, object]:
    state = item.config.stash[_STATE]
    _write(item.config, {"type": "start", "id": _id(item)})
    if state.session is not None:
        state.session.test = _id(item)
    mark = _output_mark(state)
    record: TestRecord = {
        **_item_record(item),
        "type": "test",
        "passed": True,
        "message": "",
    }
    item.stash[_RECORD] = record
    try:
        return (yield)
    finally:
        _finish(item, mark)


def _output_mark(state: _State) -> tuple[int, int]:
    w = getattr(state.session, "worker", None)
    return (id(w), len(w.output)) if w is not None else (0, 0)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Generator[None, None, None]:
    state = item.config.stash[_STATE]
    if state.session is not None:
        state.session.test = _id(item)
    with _time_limit(state.timeout):
        return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Generator[None, None, None]:
    with _time_limit(item.config.stash[_STATE].timeout):
        return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    record = item.stash.get(_RECORD, None)
    if record is not None and report.failed and record["passed"]:
        record["passed"] = False
        exc = call.excinfo.value if call.excinfo else None
        record["message"] = (
            hint_for(exc, item.config.stash[_STATE].timeout)
            if exc is not None
            else f"failed in {report.when}"
        )
    if record is not None and report.skipped and call.when != "teardown":
        record["passed"] = False
        record["message"] = "skipped"
    return report


def _finish(item: pytest.Item, mark: tuple[int, int]) -> None:
    record = item.stash.get(_RECORD, None)
    if record is None:
        return
    state = item.config.stash[_STATE]
    record["points"] = record["max"] if record["passed"] else 0
    w = getattr(state.session, "worker", None)
    if w is not None:
        start = mark[1] if mark[0] == id(w) else 0
        text = bytes(w.output[start:]).decode("utf-8", errors="replace")
        record["output"] = _printable(text[:OUTPUT_EXCERPT])
    state.records.append(record)
    _write(item.config, record)


def _printable(text: str) -> str:
    """``text`` with control characters (but newlines and tabs) shown as ``?``."""
    return "".join(c if c.isprintable() or c in "\n\t" else "?" for c in text)


def pytest_terminal_summary(
    terminalreporter: pytest.TerminalReporter,
    exitstatus: int,
    config: pytest.Config,
) -> None:
    records = config.stash[_STATE].records
    if not records:
        return
    terminalreporter.section("kit: points and hints")
    for line in score_lines(records, verbose=True):
        terminalreporter.write_line(line)


def pytest_unconfigure(config: pytest.Config) -> None:
    state = config.stash.get(_STATE, None)
    if state is None:
        return
    if state.session is not None:
        state.session.close()
    if state.tmp is not None:
        shutil.rmtree(state.tmp, ignore_errors=True)
    if state.out is not None:
        state.out.close()

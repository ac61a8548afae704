"""The grading worker's replies and the proxy's reading of them, one step at a
time, in this process (tests/test_grading.py grades whole classes)."""

from __future__ import annotations

import types
from pathlib import Path

import pytest

from kit import grading
from kit.grading import remote, wire, worker
from kit.grading.checks import Origin


def _config(root: str) -> wire.Config:
    return {
        "root": root,
        "src": None,
        "uid": None,
        "limits": {},
        "preload": [],
        "reference": False,
    }


def test_an_exercise_path_that_is_not_python_is_refused(tmp_path: Path) -> None:
    # importlib gives no module spec for it: the child used to crash on None.
    (tmp_path / "exercise.txt").write_text("x = 1\n")
    reply, module = worker._import(
        _config(str(tmp_path)), {"path": "exercise.txt", "lesson": "00_kit_and_paper"}
    )
    assert module is None
    assert "exercise.txt is not a Python file" in str(reply["error"])


def test_a_function_gone_before_its_call_is_named() -> None:
    # A student's code may delete its own function; the call used to report
    # "'NoneType' object is not callable".
    module = types.ModuleType("exercise_00")
    reply = worker._call(_config("/submission"), module, {"name": "certainty"}, [])
    raised = reply["raised"]
    assert isinstance(raised, dict)
    assert raised["type"] == "AttributeError"
    assert "no function certainty" in raised["message"]
    hint = grading.hint_for(remote._rebuild(raised, "certainty"))
    assert hint == (
        "certainty() raised AttributeError: the exercise has no function "
        "certainty any more"
    )


@pytest.mark.parametrize(
    ("info", "hint"),
    [
        (
            {
                "type": "IndexError",
                "mro": ["IndexError", "LookupError", "Exception"],
                "message": "list index out of range",
                "where": ["helper", "exercise.py line 7"],
            },
            "helper() raised IndexError: list index out of range (exercise.py line 7)",
        ),
        (  # a class of the student's, rebuilt as its built-in base
            {
                "type": "RangeError",
                "mro": ["RangeError", "ValueError", "Exception"],
                "message": "too far",
                "where": None,
            },
            "rho() raised RangeError: too far",
        ),
    ],
)
def test_a_rebuilt_exception_keeps_where_it_came_from(
    info: dict[str, object], hint: str
) -> None:
    exc = remote._rebuild(info, "rho")
    assert isinstance(exc, (IndexError, ValueError))
    assert grading.hint_for(exc) == hint


def test_a_late_call_names_the_function() -> None:
    exc = Origin(function="tof").mark(grading.GradeTimeout(2))
    assert grading.hint_for(exc, timeout=2).startswith("tof() took longer than 2 s")
    assert Origin.of(ValueError()) == Origin()

"""The ``kit`` command's own rules: every float option is a finite number."""

from __future__ import annotations

import subprocess
import sys

import pytest

from kit.cli import build_parser
from kit.options import finite_float

# Every float option of every command, with the arguments it needs.
FLOAT_FLAGS = [
    (["run", "s.yaml"], "--realtime"),
    (["run", "s.yaml"], "--rig-timeout"),
    (["run", "s.yaml"], "--handshake"),
    (["rig", "doctor", "PORT"], "--timeout"),
    (["rig", "doctor", "PORT"], "--handshake"),
    (["rig", "emulate", "s.yaml"], "--garble"),
    (["rig", "emulate", "s.yaml"], "--drop"),
    (["rig", "emulate", "s.yaml"], "--delay-ms"),
    (["rig", "emulate", "s.yaml"], "--time-scale"),
    (["grade", "subs"], "--memory"),
    (["grade", "subs"], "--cpu"),
    (["grade", "subs"], "--file-size"),
    (["grade", "subs"], "--tmp-size"),
]


def _float_options(parser):
    """(prog, flags) of every option whose type is a bare float."""
    for action in parser._actions:
        if action.type is float:
            yield parser.prog, action.option_strings
        if isinstance(action.choices, dict):  # the sub-commands
            for sub in action.choices.values():
                yield from _float_options(sub)


def test_no_option_takes_a_bare_float():
    assert list(_float_options(build_parser())) == []


@pytest.mark.parametrize(("args", "flag"), FLOAT_FLAGS)
@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400", "x"])
def test_every_float_flag_refuses_non_finite_numbers(args, flag, value, capsys):
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args([*args, f"{flag}={value}"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"argument {flag}: must be" in err


def test_the_type_takes_finite_numbers():
    assert finite_float("0.25") == 0.25 and finite_float("-3") == -3.0


def test_a_flag_error_is_one_line_in_a_real_process():
    proc = subprocess.run(
        [sys.executable, "-m", "kit", "run", "x.yaml", "--realtime", "nan"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.splitlines() == [
        "kit run: error: argument --realtime: must be a finite number, got 'nan' "
        "(see kit run --help)"
    ]

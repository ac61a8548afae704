"""The host half of the rig's line protocol (kit.rig.protocol, hardware/PROTOCOL.md)."""

from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kit.rig import protocol as pr

BODY_CHARS = st.characters(
    min_codepoint=0x20, max_codepoint=0x7E, exclude_characters="$*"
)
bodies = st.text(BODY_CHARS, min_size=1, max_size=pr.MAX_LINE - 4)


def test_checksum_is_the_xor_of_the_body():
    body = "R,7,152,100,0"
    x = 0
    for ch in body:
        x ^= ord(ch)
    assert pr.checksum(body) == x
    assert pr.frame(body) == f"${body}*{x:02X}\n".encode()


def test_crlf_lowercase_hex_and_noise_are_accepted():
    line = pr.frame("A,12", "\r\n")
    lower = line.replace(line[-4:-2], line[-4:-2].lower())
    r = pr.LineReader()
    assert r.feed(b"\x00garbage" + line + b"xx" + lower) == ["A,12", "A,12"]


def test_a_bad_checksum_is_reported_not_returned():
    line = bytearray(pr.frame("D,3,100,0"))
    line[-3] = ord("0") if line[-3] != ord("0") else ord("1")
    (bad,) = pr.LineReader().feed(bytes(line))
    assert isinstance(bad, pr.BadLine)
    assert bad.code == pr.Err.BAD_CHECKSUM
    assert "checksum" in bad.reason


@pytest.mark.parametrize(
    "raw, code",
    [
        (b"$A,1\n", pr.Err.BAD_CHECKSUM),  # no *HH
        (b"$A,1*5G\n", pr.Err.BAD_CHECKSUM),  # not hex
        (b"$A\t1*00\n", pr.Err.BAD_CHECKSUM),  # control character
        (b"$*00\n", None),  # empty body, checksum 00: framed, parsed later
    ],
)
def test_malformed_lines(raw, code):
    (item,) = pr.LineReader().feed(raw)
    if code is None:
        assert item == ""
    else:
        assert isinstance(item, pr.BadLine) and item.code == code


def test_line_length_limit_is_80_characters():
    longest = "X" * (pr.MAX_LINE - 4)
    assert len(pr.frame(longest).strip()) == pr.MAX_LINE
    assert pr.LineReader().feed(pr.frame(longest, "\r\n")) == [longest]
    too_long = b"$" + b"X" * (pr.MAX_LINE - 3) + b"*00\n"
    (bad,) = pr.LineReader().feed(too_long)
    assert isinstance(bad, pr.BadLine) and bad.code == pr.Err.TOO_LONG
    with pytest.raises(ValueError):
        pr.frame(longest + "X")


def test_dollar_resynchronises_and_lines_may_arrive_byte_by_byte():
    data = b"$R,5,12" + pr.frame("A,6") + pr.frame("D,6,1,2")
    r = pr.LineReader()
    out = []
    for i in range(len(data)):
        out += r.feed(data[i : i + 1])
    assert out == ["A,6", "D,6,1,2"]


def test_parse_message_replies():
    assert pr.parse_message("A,9") == pr.Message("A", 9, ())
    assert pr.parse_message("D,9,100,-3") == pr.Message("D", 9, (100, -3))
    assert pr.parse_message("D,9,198120") == pr.Message("D", 9, (198120,))
    assert pr.parse_message("E,0,1").args == (1,)
    assert pr.parse_message("R,4,X,50,0") == pr.Message("R", 4, (None, 50, 0))
    cfg = ",".join(str(i) for i in range(len(pr.CONFIG_FIELDS)))
    assert pr.parse_message("C," + cfg).args == tuple(range(len(pr.CONFIG_FIELDS)))


@pytest.mark.parametrize(
    "body",
    [
        "A",
        "A,0",
        "A,65536",
        "A,1,2",
        "R,1,-5,0,0",
        "R,1,1.5,0,0",
        "D,1",
        "Q,1",
        "V,m,x,1",
    ],
)
def test_parse_message_rejects(body):
    with pytest.raises(pr.ProtocolError):
        pr.parse_message(body)


def test_parse_command_codes_and_sequence_numbers():
    assert pr.parse_command("V?") == pr.Message("V?", None, ())
    assert pr.parse_command("M,3,100,-20") == pr.Message("M", 3, (100, -20))
    with pytest.raises(pr.ProtocolError) as e:
        pr.parse_command("M,7,100")
    assert (e.value.code, e.value.seq) == (pr.Err.BAD_ARGUMENT, 7)
    with pytest.raises(pr.ProtocolError) as e:
        pr.parse_command("Z,8")
    assert (e.value.code, e.value.seq) == (pr.Err.UNKNOWN_COMMAND, 8)
    with pytest.raises(pr.ProtocolError) as e:
        pr.parse_command("S,0")
    assert e.value.code == pr.Err.BAD_ARGUMENT
    assert pr.parse_command("P,2,1,2,3").args == (1, 2, 3)  # firmware's too now
    assert pr.parse_command("N,4,777") == pr.Message("N", 4, (777,))
    assert pr.parse_command("Q?") == pr.Message("Q?", None, ())


def test_formatters_round_trip_through_the_reader():
    lines = [
        pr.cmd_move(1, 50, -2),
        pr.cmd_ping(2),
        pr.reply_reading(2, None, 50, -2),
        pr.reply_reading(3, 417, 0, 0),
        pr.reply_error(4, pr.Err.BUSY),
        pr.reply_done(5, 198120),
    ]
    bodies_ = pr.LineReader().feed(b"".join(lines))
    assert [pr.parse_message(b) for b in bodies_[2:]] == [
        pr.Message("R", 2, (None, 50, -2)),
        pr.Message("R", 3, (417, 0, 0)),
        pr.Message("E", 4, (4,)),
        pr.Message("D", 5, (198120,)),
    ]
    assert pr.parse_command(bodies_[0]).args == (50, -2)


_FRAMED = re.compile(rb"\$([^$*\n]*)\*([0-9A-Fa-f]{2})\r?\n")


@settings(max_examples=300)
@given(st.binary(max_size=400))
def test_fuzz_random_bytes_never_crash_and_never_yield_a_bad_checksum(data):
    r = pr.LineReader()
    out = r.feed(data)
    good = [item for item in out if isinstance(item, str)]
    # Every body returned sits in the input as $BODY*HH with HH its checksum.
    for body in good:
        raw = body.encode()
        assert re.search(
            rb"\$"
            + re.escape(raw)
            + rb"\*(%02X|%02x)\r?\n" % (pr.checksum(raw), pr.checksum(raw)),
            data,
        )
        assert len(raw) + 4 <= pr.MAX_LINE
        try:
            pr.parse_message(body)
        except pr.ProtocolError:
            pass


@given(st.lists(bodies, min_size=1, max_size=5), st.binary(max_size=30))
def test_fuzz_good_lines_survive_noise_between_them(items, noise):
    noise = noise.replace(b"$", b"")  # '$' would start a line of its own
    data = b"".join(noise + pr.frame(b) for b in items)
    assert pr.LineReader().feed(data) == items


@given(bodies, st.integers(0, 200), st.integers(1, 255))
def test_fuzz_one_changed_byte_is_never_taken_for_the_line(body, pos, delta):
    line = bytearray(pr.frame(body))
    i = 1 + pos % (len(line) - 2)  # anything but '$' and '\n'
    old = line[i]
    line[i] = (line[i] + delta) % 256
    out = pr.LineReader().feed(bytes(line))
    # Only a hex digit of the checksum turned to the other case reads the same.
    same_digit = i >= len(line) - 3 and chr(line[i]).lower() == chr(old).lower()
    assert (body in out) == same_digit


def test_the_examples_in_protocol_md_have_right_checksums():
    from pathlib import Path

    text = (
        Path(__file__).resolve().parents[1] / "hardware" / "PROTOCOL.md"
    ).read_text()
    examples = re.findall(r"\$([^$*\s`]+)\*([0-9A-F]{2})", text)
    assert len(examples) >= 15
    for body, hh in examples:
        assert f"{pr.checksum(body):02X}" == hh, body


def test_the_host_builds_every_command_with_the_protocol_module():
    """kit.rig.link sends what protocol.cmd_* build: one implementation."""
    import inspect

    from kit.rig import link, serial

    assert set(link.COMMANDS) == set(pr.COMMAND_ARITY)
    for name, (build, _) in link.COMMANDS.items():
        assert build.__module__ == "kit.rig.protocol" and build.__name__[:4] == "cmd_"
        line = build(*range(1, pr.COMMAND_ARITY[name] + 1))
        assert pr.parse_command(pr.unframe(line.rstrip(b"\n"))).kind == name
    for module in (link, serial):  # no line framed by hand
        assert "frame(" not in inspect.getsource(module)

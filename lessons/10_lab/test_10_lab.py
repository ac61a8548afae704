"""Grader of lesson 10: the serial protocol's lines."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit.grading import agree, expect, same_signature
from kit.rig import protocol as ref

PRINTABLE = "".join(chr(c) for c in range(0x20, 0x7F) if chr(c) not in "$*")
bodies = st.text(alphabet=PRINTABLE, min_size=1, max_size=76)


def rejects(fn, arg):
    try:
        fn(arg)
    except ValueError:
        return True
    return False


@pytest.mark.points(1)
def test_checksum_worked(ex):
    """The protocol page's examples."""
    same_signature(ex.checksum, ref.checksum)
    agree(ex.checksum, ref.checksum, "V?", hint="XOR of the bytes: 'V' ^ '?' = 0x69")
    agree(
        ex.checksum,
        ref.checksum,
        "M,2,50,0",
        hint="XOR every byte of the body, commas included",
    )
    agree(
        ex.checksum,
        ref.checksum,
        b"R,3,152,50,0",
        hint="checksum must accept bytes as well as str",
    )


@pytest.mark.points(1)
@given(body=bodies)
def test_checksum_any(ex, body):
    """Any body."""
    agree(ex.checksum, ref.checksum, body, hint="value ^= byte for each byte")


@pytest.mark.points(2)
@given(body=bodies, eol=st.sampled_from(["\n", "\r\n"]))
def test_frame_any(ex, body, eol):
    """$BODY*HH and the line ending, for any body."""
    same_signature(ex.frame, ref.frame)
    agree(
        ex.frame,
        ref.frame,
        body,
        eol,
        hint="b'$' + body + b'*' + two upper-case hex digits + eol, as bytes",
    )


@pytest.mark.points(1)
def test_frame_rejects(ex):
    """Bodies a line cannot carry."""
    for body, why in (
        ("", "an empty body"),
        ("A$B", "a '$' in the body"),
        ("A*B", "a '*' in the body"),
        ("caf\u00e9", "a non-ASCII body"),
        ("A\tB", "a tab (not printable)"),
        ("x" * 77, "77 characters"),
    ):
        expect(rejects(ex.frame, body), f"frame must raise ValueError for {why}")


@pytest.mark.points(2)
@given(body=bodies, cr=st.booleans(), lower=st.booleans())
def test_unframe_round_trip(ex, body, cr, lower):
    """unframe gives back the body of any line frame makes (CR or not, the
    checksum in either case)."""
    same_signature(ex.unframe, ref.unframe)
    line = ref.frame(body, "\r" if cr else "")
    if lower:
        line = line[: -3 - cr] + line[-3 - cr :].lower()
    agree(
        ex.unframe,
        ref.unframe,
        line,
        hint="strip one trailing \\r, take the bytes between '$' and '*', check "
        "the two hex digits (either case) against the checksum",
    )


@pytest.mark.points(2)
def test_unframe_rejects(ex):
    """Damaged and malformed lines."""
    good = ref.frame("R,3,152,50,0", "")
    cases = (
        (good.replace(b"152", b"153"), "a changed byte (wrong checksum)"),
        (good[1:], "a line without '$'"),
        (b"$R,3", "a line without '*HH'"),
        (good[:-2] + b"G1", "non-hex checksum digits"),
        (b"$A*B*" + b"%02X" % ref.checksum("A*B"), "a '*' in the body"),
        (ref.frame("x" * 76, "") + b"0", "a line longer than 80 characters"),
    )
    for line, why in cases:
        expect(rejects(ex.unframe, line), f"unframe must raise ValueError for {why}")


@pytest.mark.points(1)
@given(body=bodies, data=st.data())
def test_unframe_catches_one_byte(ex, body, data):
    """Any single changed byte of the body is caught by the checksum."""
    line = bytearray(ref.frame(body, ""))
    i = data.draw(st.integers(1, len(body)))
    new = data.draw(st.sampled_from([c for c in PRINTABLE.encode() if c != line[i]]))
    line[i] = new
    expect(
        rejects(ex.unframe, bytes(line)),
        "one changed byte always changes the XOR: unframe must raise ValueError",
    )

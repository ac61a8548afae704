"""Every rule of hardware/PROTOCOL.md, line by line, against each rig backend.

A backend is one implementation of the rig's side of the protocol: the emulator
(:class:`kit.rig.emulator.Board`), the firmware's own rig core built for this
PC (``host_test rig``, from ``hardware/firmware/sonar_rig``) and the unmodified
firmware (``.elf``) on a simulated ATmega328P (simavr, ``hardware/sim/``),
talked to over its serial port.  Each test sends a script of lines to a fresh
rig (a reset) and checks the replies, so they must answer every line
identically; where PROTOCOL.md (section 8) lets them differ, the replies are
normalised first (the ``V`` line's model and firmware).

Adding a backend (the firmware in simavr, say) is one entry in ``BACKENDS``: a
factory taking pytest's ``request`` (to skip when its tool is missing) and
returning an object with ``session(script, *, base, switches, counts)``.

Script lines are bodies (framed here), raw ``bytes`` (sent as they are), or a
body prefixed with ``&``: sent at once, while the previous action still runs
(without ``&``, each line waits until the rig is idle).
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from kit.rig import emulator
from kit.rig import protocol as pr
from kit.sensor import Sensor

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "hardware" / "firmware" / "sonar_rig"
#: The Uno's counter period T = 58309 ns (c = 343 m/s): the air at 19.63 degC.
SENSOR = Sensor(temperature=273.15 * ((343.0 / 331.3) ** 2 - 1))


def _raw(line) -> tuple[bytes, bool]:
    """A script line as bytes, and whether it goes while the last one runs."""
    if isinstance(line, bytes):
        return line, False
    now = line.startswith("&")
    body = line[1:] if now else line
    return f"${body}*{pr.checksum(body):02X}\n".encode("ascii"), now


def _bodies(data: bytes) -> list[str]:
    """The reply bodies, the ``V`` line's model and firmware blanked (section 8)."""
    return [_normal(item) for item in pr.LineReader().feed(data)]


def _normal(item) -> str:
    """One reply body, the ``V`` line's model and firmware blanked (section 8)."""
    assert isinstance(item, str), f"a damaged reply: {item}"
    if item.startswith("V,"):
        item = re.sub(r"^V,[^,]*,(\d+),.*$", r"V,*,\1,*", item)
    return item


class _Fixed:
    """A world with one surface at a fixed range, whatever the bearing."""

    def __init__(self, r):
        self.r = r

    def echo(self, x, y, bearing, tilt=0.0, rng=None):
        return self.r

    def segments(self):
        return np.zeros((0, 2, 2))


class EmulatorBackend:
    """The emulator's board at the firmware's timings (time scale 1)."""

    def session(self, script, *, base=False, switches=True, counts=152):
        r = None if counts is None else SENSOR.range_of(counts + 0.5)

        def make_model():
            return emulator.RigModel(
                _Fixed(r),
                SENSOR,
                (0.0, 0.0, 0.0),
                np.random.default_rng(0),
                base=base,
                switches=switches,
            )

        board = emulator.Board(make_model)
        board.connect(0.0)
        t = 0.0
        for i, line in enumerate(script):
            raw, _ = _raw(line)
            board.receive(raw, t)
            following = script[i + 1] if i + 1 < len(script) else None
            if following is None or not _raw(following)[1]:
                t += 1000.0  # every action is over
        out, _ = board.take(math.inf)
        return _bodies(out)


class HostBuildBackend:
    """The firmware's rig core (``rig_core.cpp``, ``protocol.cpp``) on this PC."""

    def __init__(self, exe: Path):
        self.exe = exe

    def session(self, script, *, base=False, switches=True, counts=152):
        data = bytearray()
        for line in script:
            raw, now = _raw(line)
            if now:
                data += b"\x02"  # after the last line's LF: do not wait for it
            data += raw
        mode = "rig-base" if base else "rig" if switches else "rig-noswitch"
        # The fake sensor's echo time, so that N = floor(us / T) = counts.
        echo = 0 if counts is None else (counts * 58309 + 999) // 1000
        out = subprocess.run(
            [str(self.exe), mode],
            input=bytes(data),
            capture_output=True,
            check=True,
            env={"ECHO_US": str(echo)},
            timeout=60,
        )
        return _bodies(out.stdout.split(b"# t_us")[0])


@pytest.fixture(scope="session")
def host_build(tmp_path_factory):
    gxx = shutil.which("g++")
    if gxx is None:
        pytest.skip("g++ is not installed (apt-get install g++): no host build")
    exe = tmp_path_factory.mktemp("fw") / "host_test"
    sources = [FIRMWARE / n for n in ("host_test.cpp", "protocol.cpp", "rig_core.cpp")]
    cmd = [gxx, "-std=c++11", "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe)]
    subprocess.run(cmd + [str(s) for s in sources], check=True, capture_output=True)
    return exe


class SimavrBackend:
    """The firmware's ``.elf`` on simavr, over its serial port, as a host sees a board.

    One harness per firmware build serves every session of a module: opening
    its port resets the simulated Uno (a fresh firmware, which says ``V``), as
    a board's DTR does.  The sensor answers every ping from a fixed range
    (``counts``), whatever the rig's pose.  ``switches`` runs the same sources
    built with ``HAVE_HOME_SWITCHES=1`` (the harness closes each axis' switch
    while its rotor stands at its start), ``base`` with ``HAVE_BASE=1``.

    A real port says nothing about "idle", so before each line that waits,
    and at the end, the backend sends a probe until it is not refused as busy:
    ``M,seq,99999,99999`` (``seq`` in :data:`PROBES`, a new one each time), a
    move outside the travel, refused whatever the state (busy 4, not homed 5,
    outside the travel 3) and so, by rule 2.2, changing nothing.  Its replies
    are left out of the session's.
    """

    PROBES = range(60000, 61000)  # numbers no script uses

    def __init__(self, programs, elfs):
        self.programs = programs
        self.elfs = elfs  # (base, switches) -> the firmware built so
        self.rigs: dict = {}

    def _rig(self, base: bool, switches: bool):
        key = (base, switches)
        if key not in self.rigs:
            from kit import scenario as ks
            from kit.rig.simavr import SimavrRig

            tiny = ks.load(ROOT / "scenarios" / "tiny_room.yaml")
            rig = SimavrRig(
                tiny, programs=self.programs, elf=self.elfs[key], switches=switches
            )
            self.rigs[key] = rig
            # The first connection may meet the V of the harness's boot as well as
            # its reset's: read up to the probe's reply, so that every later
            # connection meets a quiet board and hears exactly one V.
            self._talk(rig, [], first=True)
        return self.rigs[key]

    def stop(self):
        for rig in self.rigs.values():
            rig.stop()
        self.rigs.clear()

    def session(self, script, *, base=False, switches=True, counts=152):
        r = None if counts is None else SENSOR.range_of(counts + 0.5)
        rig = self._rig(base, switches)
        rig.world, rig.sensor = _Fixed(r), SENSOR
        return [_normal(item) for item in self._talk(rig, script)]

    def _talk(self, rig, script, first=False) -> list:
        import serial

        ser = serial.serial_for_url(rig.port, baudrate=115200, timeout=0.01)
        reader, got = pr.LineReader(), []

        def read_until(done, seconds=60.0):
            deadline = time.monotonic() + seconds
            while not done():
                assert time.monotonic() < deadline, f"{rig.summary}: no reply: {got}"
                assert rig.proc.poll() is None, f"the harness ended: {rig.summary}"
                got.extend(reader.feed(ser.read(256)))

        probes = iter(self.PROBES)

        def idle():
            while True:  # until a probe is answered, and not with busy
                seq = next(probes)
                ser.write(_raw(f"M,{seq},99999,99999")[0])
                mine = f"E,{seq},"
                try:  # lost if it came just before the reset of a first connection
                    read_until(
                        lambda mine=mine: any(str(g).startswith(mine) for g in got),
                        2.0 if first else 60.0,
                    )
                except AssertionError:
                    if first:
                        continue
                    raise
                if not any(g == mine + "4" for g in got):
                    return
                time.sleep(0.01)

        try:
            read_until(lambda: any(str(g).startswith("V,") for g in got), 20.0)
            for line in script:
                raw, now = _raw(line)
                if not now:
                    idle()
                ser.write(raw)
            idle()
        finally:
            ser.close()
        return [g for g in got if not self._probed(g)]

    def _probed(self, item) -> bool:
        """Whether ``item`` answers a probe."""
        m = re.match(r"^E,(\d+),\d$", item) if isinstance(item, str) else None
        return m is not None and int(m.group(1)) in self.PROBES


@pytest.fixture(scope="module")
def simavr_backend(simavr_build):
    """The firmware on simavr: the builds it needs, made once per test run."""
    harness, with_base, as_configured = simavr_build
    out = Path(harness).parent
    elfs = {(True, False): with_base, (False, False): as_configured}
    jobs = {}
    for base in (False, True):
        build = out / f"switches{'-base' if base else ''}"
        elf = build / "sonar_rig.elf"
        elfs[(base, True)] = elf
        if not elf.exists():
            options = "-DHAVE_HOME_SWITCHES=1" + (" -DHAVE_BASE=1" if base else "")
            cmd = ["make", "-s", "-C", str(FIRMWARE), f"BUILD={build}"]
            cmd += [f"CORE_A={out}/core.a", f"OPTIONS={options}", str(elf)]
            jobs[elf] = subprocess.Popen(
                cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
            )
    for elf, job in jobs.items():
        log = job.communicate()[0]
        assert job.returncode == 0, f"building {elf} failed: {log.decode()[-800:]}"
    backend = SimavrBackend(simavr_build, elfs)
    yield backend
    backend.stop()


BACKENDS = {
    "emulator": lambda request: EmulatorBackend(),
    "firmware": lambda request: HostBuildBackend(request.getfixturevalue("host_build")),
    "simavr": lambda request: request.getfixturevalue("simavr_backend"),
}


@pytest.fixture(params=sorted(BACKENDS))
def rig(request):
    return BACKENDS[request.param](request)


HELLO = "V,*,1,*"

RULES = {
    "a repeat is answered again, not done again (numbers compared as numbers)": (
        ["H,1", "M,2,100,0", "M,2,100,0", "M,2,0100,0", "Q?"],
        ["A,1", "D,1,0,0", "A,2", "D,2,100,0", "D,2,100,0", "D,2,100,0"]
        + ["Q,0,1,100,0,0,0,0"],
    ),
    "a repeated number with other arguments is refused, nothing done": (
        ["H,1", "M,2,100,0", "M,2,200,0", "S,2", "Q?"],
        ["A,1", "D,1,0,0", "A,2", "D,2,100,0", "E,2,3", "E,2,3"]
        + ["Q,0,1,100,0,0,0,0"],
    ),
    "refused commands are not the last accepted one": (
        ["M,1,10,0", "H,1", "M,2,99999,0", "M,2,10,-511", "M,2,10,0", "M,2,10,0"],
        ["E,1,5", "A,1", "D,1,0,0", "E,2,3", "E,2,3", "A,2", "D,2,10,0", "D,2,10,0"],
    ),
    "precedence: parse, query, repeat, busy, then homing and travel": (
        ["H,1", "M,2,1000,0"]
        + ["&M,2,1000,0", "&S,3", "&M,4,99999,0", "&Z,5", "&M,6,1", "&M,2,x,0"]
        + ["&V?", "&C?"],
        ["A,1", "D,1,0,0", "A,2", "A,2", "E,3,4", "E,4,4", "E,5,2", "E,6,3", "E,2,3"]
        + [HELLO, "C,4076,4076,400,400,0,2038,-510,510,0,58309,100,0,0", "D,2,1000,0"],
    ),
    "numbers: leading zeros, -0, 10 digits, the int32 range, no +": (
        ["H,0001", "M,02,-0,-0", "M,3,00000000100,0", "M,3,+5,0", "M,3,5, 0"]
        + ["F,4,-2147483648", "F,4,2147483647", "S,0", "S,-0", "S,65536", "S,65535"],
        ["A,1", "D,1,0,0", "A,2", "D,2,0,0", "E,3,3", "E,3,3", "E,3,3"]
        + ["E,4,3", "E,4,6", "E,0,3", "E,0,3", "E,0,3", "R,65535,152,0,0"],
    ),
    "queries carry no number": (
        ["V?,1", "C?,x", "Q?,5", "Q?"],
        ["E,1,3", "E,0,3", "E,5,3", "Q,0,0,0,0,0,0,0"],
    ),
    "names are case-sensitive; the empty body is an unknown command": (
        ["h,1", "v?", b"$*00\n", ",", "S", "H,1,2", "q?"],
        ["E,1,2", "E,0,2", "E,0,2", "E,0,2", "E,0,3", "E,1,3", "E,0,2"],
    ),
    "damaged and long lines; either case of hex": (
        [b"$H,1*00\n", b"$" + b"9" * 90 + b"\n", b"$H,1*55\r\n", b"$Q?*6e\n"],
        ["E,0,1", "E,0,7", "A,1", "D,1,0,0", "Q,0,1,0,0,0,0,0"],
    ),
    "N opens a session: never a repeat, refused only when busy or out of range": (
        ["H,1", "N,1,77", "N,1,77", "N,2,0", "N,2,65536", "Q?", "N,3,99", "M,3,10,0"]
        + ["M,4,1000,0", "&N,5,7", "Q?"],
        ["A,1", "D,1,0,0", "D,1,77", "D,1,77", "E,2,3", "E,2,3", "Q,77,1,0,0,0,0,0"]
        + ["D,3,99", "E,3,3", "A,4", "E,5,4", "D,4,1000,0", "Q,99,1,1000,0,0,0,0"],
    ),
    "P sets the pose, in the room's frame; F and T dead-reckon it": (
        ["P,1,1000000,2000000,90000", "F,2,500000", "T,3,-90000", "F,4,-250000", "Q?"]
        + ["P,5,0,0,-90000", "Q?", "P,6,0,0,450000", "Q?"],
        ["A,1", "D,1,1", "A,2", "D,2,500000", "A,3", "D,3,-90000", "A,4"]
        + ["D,4,-250000", "Q,0,0,0,0,750000,2500000,0", "A,5", "D,5,1"]
        + ["Q,0,0,0,0,0,0,270000", "A,6", "D,6,1", "Q,0,0,0,0,0,0,90000"],
    ),
}


@pytest.mark.parametrize("rule", sorted(RULES))
def test_rule(rig, rule):
    script, expected = RULES[rule]
    base = rule.startswith("P sets")
    assert rig.session(script, base=base) == [HELLO, *expected]


def test_no_echo_is_x(rig):
    assert rig.session(["H,1", "S,2"], counts=None) == [
        HELLO,
        "A,1",
        "D,1,0,0",
        "R,2,X,0,0",
    ]


def test_homing_without_switches_is_told_apart(rig):
    replies = rig.session(["Q?", "H,1", "Q?"], switches=False)
    assert replies == [HELLO, "Q,0,0,0,0,0,0,0", "A,1", "D,1,0,0", "Q,0,2,0,0,0,0,0"]


def _example_session():
    """The host's lines and the rig's replies of PROTOCOL.md section 6."""
    text = (ROOT / "hardware" / "PROTOCOL.md").read_text()
    block = text.split("## 6. A session", 1)[1].split("```")[1]
    sent, got = [], []
    for line in block.splitlines():
        m = re.match(r"^\$(\S*)\*([0-9A-F]{2})\s+->", line)
        if m:
            sent.append(m.group(1))
        m = re.match(r"^\s+<-\s+\$(\S*)\*([0-9A-F]{2})", line)
        if m:
            got.append(m.group(1))
    return sent, got


def test_the_example_session_of_protocol_md(rig):
    sent, got = _example_session()
    assert len(sent) >= 10 and got[0].startswith("V,")
    expected = [HELLO if g.startswith("V,") else g for g in got]
    assert rig.session(sent) == expected


def test_the_emulator_reports_the_uno_builds_configuration():
    """``C?`` of the emulator is the Uno build's (config.h), base or not."""
    config = (FIRMWARE / "config.h").read_text()

    def define(name):
        return int(re.search(rf"#define {name} (-?\d+)", config).group(1))

    uno = (
        define("PAN_STEPS_PER_REV"),
        define("TILT_STEPS_PER_REV"),
        define("PAN_RATE"),
        define("TILT_RATE"),
        define("PAN_MIN"),
        define("PAN_MAX"),
        define("TILT_MIN"),
        define("TILT_MAX"),
        0,
        int(re.search(r"#define COUNTER_NS (\d+)UL", config).group(1)),
        define("PERIOD_MS"),
        0,
        0,
    )
    replies = EmulatorBackend().session(["C?"])
    assert replies[1] == "C," + ",".join(map(str, uno))
    with_base = EmulatorBackend().session(["C?"], base=True)[1].split(",")[1:]
    assert with_base[8] == "1"
    assert int(with_base[11]) == define("BASE_UM_PER_MS") * 1000
    assert int(with_base[12]) == 90000 * 1000 // define("BASE_MS_PER_90DEG")

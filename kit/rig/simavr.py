"""The real firmware in the loop: the rig's ``.elf`` on simavr, in a scenario's room.

``hardware/sim/`` is a simavr harness (C, built by the firmware's Makefile,
``make sim``) that runs the unmodified firmware on a simulated ATmega328P at
16 MHz, its UART on a pseudo-terminal, with an HC-SR04, two 28BYJ-48 steppers
decoded from their coils and a differential-drive base decoded from the motor
driver's pins.  The sensor's echoes come from the kit: for every ping the
harness writes ``ping T_US X Y HEADING PAN TILT`` (the rig's true pose: where
the base and the rotors really are) on a pipe and :class:`SimavrRig` answers
``tof SECONDS`` or ``none`` from the scenario's world (``world.echo``, with
its specular dropout, drawn from the scenario's seed).

The host then talks to the firmware on :attr:`SimavrRig.port` exactly as it
would to a board: ``kit rig simavr SCENARIO`` prints ``port: /dev/pts/N``
and ``kit run SCENARIO --rig /dev/pts/N`` scans the room through the firmware.
The AVR runs as fast as the PC allows; the firmware's times are AVR cycles.

By default the firmware is built with the base fitted (``HAVE_BASE=1``, the
same sources; ``make sim`` builds it into ``build/base/``), so the scan's
moves go through the firmware's drive and turn.  ``base=False`` runs the Uno
build of ``config.h`` as it is (no base: the rig stays where it started).
"""

from __future__ import annotations

import collections
import glob
import math
import shutil
import subprocess
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np

from kit.errors import KitError

if TYPE_CHECKING:
    import os

    from kit.scenario import Scenario
    from kit.sensor import Sensor
    from kit.world import World

    PathLike = str | os.PathLike[str]

__all__ = ["SimavrRig", "Ping", "missing", "build", "time_of_flight", "FIRMWARE_DIR"]

HALF_PI = 0.5 * math.pi
#: The firmware's folder; its Makefile builds the harness (``make sim``).
FIRMWARE_DIR = (
    Path(__file__).resolve().parents[2] / "hardware" / "firmware" / "sonar_rig"
)
#: What building and running the harness takes: a file (a glob) of each Debian package.
PACKAGES = {
    "libsimavr-dev": "/usr/include/simavr/parts/uart_pty.h",
    "libsimavrparts1": "/usr/lib/*/libsimavrparts.so.1",
    "libelf-dev": "/usr/include/libelf.h",
    "avr-libc": "/usr/lib/avr/include/avr/io.h",
    "arduino-core-avr": "/usr/share/arduino/hardware/arduino/avr/cores/arduino",
}
TOOLS = {"avr-gcc": "gcc-avr", "avr-g++": "gcc-avr", "make": "make", "cc": "gcc"}


def missing() -> str | None:
    """Why the harness cannot be built here (the packages to install), or None."""
    if not FIRMWARE_DIR.joinpath("Makefile").exists():
        return f"{FIRMWARE_DIR} is not here (the kit's source tree is needed)"
    need = {pkg for pkg, path in PACKAGES.items() if not glob.glob(path)}
    need |= {pkg for tool, pkg in TOOLS.items() if shutil.which(tool) is None}
    if need:
        return "simavr or the AVR toolchain is missing: apt-get install " + " ".join(
            sorted(need)
        )
    return None


def build(build_dir: PathLike | None = None) -> tuple[Path, Path, Path]:
    """``make sim``: the harness and both firmware builds; their paths.

    Returns ``(harness, elf_with_base, elf_as_configured)``; raises
    :class:`KitError` with the reason (or make's last lines) when it fails.
    """
    why = missing()
    if why:
        raise KitError(why)
    out = Path(build_dir) if build_dir is not None else FIRMWARE_DIR / "build"
    cmd = ["make", "-s", "-j2", "-C", str(FIRMWARE_DIR), f"BUILD={out.resolve()}"]
    run = subprocess.run(
        cmd + ["sim", f"{out.resolve()}/sonar_rig.elf"],
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        tail = "\n".join((run.stderr or run.stdout).strip().splitlines()[-8:])
        raise KitError(f"make sim in {FIRMWARE_DIR} failed:\n{tail}")
    out = out.resolve()
    return out / "sonar_sim", out / "base" / "sonar_rig.elf", out / "sonar_rig.elf"


def time_of_flight(
    world: World,
    sensor: Sensor,
    rng: np.random.Generator | None,
    x: float,
    y: float,
    heading: float,
    pan: float,
    tilt: float,
) -> float | None:
    """The time of flight of one ping from the rig's true pose, s (None: no echo).

    The beam's bearing is ``heading + pan - pi/2`` (pan pi/2 is straight
    ahead); the first echo's range ``r`` comes from ``world.echo`` and the
    time of flight is ``2 r / c`` with the sensor's speed of sound (eq. 1's
    TOF; the firmware's counter turns it back into N, eqs. 1-3).

    Examples
    --------
    >>> from kit.sensor import Sensor
    >>> class Wall:  # a wall 1.5 m away, whatever the bearing
    ...     def echo(self, x, y, bearing, tilt=0.0, rng=None):
    ...         return 1.5
    >>> round(time_of_flight(Wall(), Sensor(), None, 0, 0, 0, HALF_PI, 0) * 1e3, 3)
    8.741
    """
    r = world.echo(x, y, heading + pan - HALF_PI, tilt, rng=rng)
    if r is None or not math.isfinite(r) or r < 0:
        return None
    return 2.0 * float(r) / sensor.c


@dataclass(frozen=True)
class Ping:
    """One ping the firmware made: AVR time (us), the rig's true pose and the echo."""

    t_us: int
    x: float
    y: float
    heading: float
    pan: float
    tilt: float
    tof: float | None


class SimavrRig:
    """The firmware on simavr in ``scenario``'s room; its serial port is :attr:`port`.

    Parameters
    ----------
    scenario : kit.scenario.Scenario
        Its world gives the echoes, its first scan's start the base's pose.
    seed : int, optional
        Seed of the echoes' draws (default: the scenario's).
    base : bool
        Run the firmware built with the base fitted (default), or the build
        of ``config.h`` as it is.
    build_dir : path, optional
        Where ``make sim`` builds (default: the firmware's ``build/``).
    trace : path, optional
        The harness's event trace (coil patterns, wheels, pings, serial
        lines, in AVR microseconds).
    elf : path, optional
        Run this firmware instead.
    programs : tuple, optional
        What :func:`build` returned (then nothing is built).
    switches : bool
        Fit the home switches (the harness's ``--switches``), for a firmware
        built with ``HAVE_HOME_SWITCHES=1``; off, as ``config.h`` builds it.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        seed: int | None = None,
        base: bool = True,
        build_dir: PathLike | None = None,
        trace: PathLike | None = None,
        elf: PathLike | None = None,
        programs: tuple[Path, Path, Path] | None = None,
        switches: bool = False,
    ) -> None:
        harness, with_base, as_configured = programs or build(build_dir)
        firmware = (
            Path(elf) if elf is not None else with_base if base else as_configured
        )
        if not firmware.is_file():
            raise KitError(f"{firmware}: no such firmware (.elf)")
        self.world = scenario.world
        self.sensor = scenario.sensor
        self.rng = np.random.default_rng(int(scenario.seed if seed is None else seed))
        start = scenario.robot.scans[0]
        pose = (float(start.start[0]), float(start.start[1]), float(start.heading))
        self.pings: list[Ping] = []
        #: The harness's last stderr lines.
        self.log: collections.deque[str] = collections.deque(maxlen=40)
        self.error: BaseException | None = None
        cmd = [str(harness), str(firmware), "--pose", *(f"{v:.9f}" for v in pose)]
        if trace is not None:
            cmd += ["--trace", str(trace)]
        if switches:
            cmd.append("--switches")
        self.proc = subprocess.Popen(
            cmd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        self._stdin, self._stdout, self._stderr = _pipes(self.proc)
        first = self._stdout.readline().split()
        if len(first) != 2 or first[0] != "port":
            self.proc.kill()
            err = self.proc.communicate(timeout=10)[1]
            raise KitError(f"the simavr harness did not start: {err.strip()[-400:]}")
        self.port = first[1]
        self._threads = [
            threading.Thread(target=self._answer, daemon=True),
            threading.Thread(target=self._drain, daemon=True),
        ]
        for t in self._threads:
            t.start()

    def _answer(self) -> None:
        """Answer the harness's pings from the world until it ends."""
        out = self._stdin
        try:
            for line in self._stdout:
                words = line.split()
                if len(words) != 7 or words[0] != "ping":
                    continue
                t = int(words[1])
                x, y, h, pan, tilt = (float(w) for w in words[2:])
                tof = time_of_flight(
                    self.world, self.sensor, self.rng, x, y, h, pan, tilt
                )
                self.pings.append(Ping(t, x, y, h, pan, tilt, tof))
                out.write("none\n" if tof is None else f"tof {tof:.9f}\n")
                out.flush()
        except (OSError, ValueError) as err:  # the harness went away mid-answer
            self.error = err
        except BaseException as err:  # a world that fails: say so, stop the AVR
            self.error = err
            self.proc.terminate()
            try:
                out.close()  # and the harness's wait for an answer ends
            except OSError:
                pass

    def _drain(self) -> None:
        for line in self._stderr:
            self.log.append(line.rstrip())

    @property
    def summary(self) -> str:
        """The harness's closing line (AVR time, speed, pings, slips, distance)."""
        lines = [s for s in self.log if s.startswith("sonar_sim:")]
        return lines[-1] if lines else ""

    def stop(self) -> int:
        """End the harness and wait for it; its exit status."""
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            status = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            status = self.proc.wait()
        for t in self._threads:
            t.join(timeout=5)
        for f in (self._stdin, self._stdout, self._stderr):
            try:
                f.close()
            except (OSError, ValueError):
                pass
        return status

    def __enter__(self) -> SimavrRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _pipes(proc: subprocess.Popen[str]) -> tuple[IO[str], IO[str], IO[str]]:
    """The stdin, stdout and stderr of a process started with three PIPEs."""
    stdin, stdout, stderr = proc.stdin, proc.stdout, proc.stderr
    if stdin is None or stdout is None or stderr is None:
        raise ValueError("the harness must be started with stdin, stdout, stderr PIPEs")
    return stdin, stdout, stderr

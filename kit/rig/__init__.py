"""The rig: what the controller drives, simulated or real.

The controller (``kit.sim``) never knows whether its rig is simulated or a real
serial device.  It talks to a :class:`Rig`, whose actions are SimPy process
steps: generator functions used as ``result = yield from rig.ping()`` inside a
SimPy process.  A simulated rig yields SimPy timeouts for the time each action
takes; a serial rig does its blocking I/O and then yields the time it took, so
the same controller runs on both.

Time base: ``env.now`` counts integer microseconds (``US`` per second), so that
a long run does not drift by float rounding.  Angles are radians, lengths metres.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import asdict, dataclass
from typing import Any, Protocol, runtime_checkable

import simpy

#: Simulation ticks per second: ``env.now`` is in integer microseconds.
US = 1_000_000


def ticks(seconds: float) -> int:
    """Seconds to integer simulation ticks (microseconds), rounded."""
    return int(round(seconds * US))


@dataclass(frozen=True)
class Reading:
    """One ping, as the controller and the session log see it.

    Attributes
    ----------
    t : int
        Simulation time of the emission, microseconds.
    x, y, heading : float
        Pose of the robot at the emission (m, m, rad; heading 0 = +x,
        counter-clockwise).
    pan, tilt : float
        Pan (M2) and tilt (M1) angles at the emission, rad.  Pan 0, pi/2, pi
        point right, ahead and left of the robot.
    counts : int or None
        Raw counter value N (eqs. 1-3), ``None`` when no echo came back.
    range : float or None
        Range from ``counts``, m; ``None`` when no echo.
    """

    t: int
    x: float
    y: float
    heading: float
    pan: float
    tilt: float
    counts: int | None
    range: float | None

    @property
    def bearing(self) -> float:
        """World bearing of the beam's axis, rad (pan pi/2 is straight ahead)."""
        return self.heading + self.pan - 1.5707963267948966

    def to_dict(self) -> dict:
        return asdict(self)


Step = Generator[simpy.Event, object, object]


class RobotParams(Protocol):
    """What a rig reads of a scenario's robot (:class:`kit.scenario.Robot`).

    ``speed`` m/s, ``turn_time`` s per 90 deg turn, ``pan_step`` and
    ``tilt_step`` rad, ``pan_rate`` and ``tilt_rate`` steps/s.
    """

    @property
    def speed(self) -> float: ...
    @property
    def turn_time(self) -> float: ...
    @property
    def pan_step(self) -> float: ...
    @property
    def pan_rate(self) -> float: ...
    @property
    def tilt_step(self) -> float: ...
    @property
    def tilt_rate(self) -> float: ...


def robot_of(robot: object, who: str) -> RobotParams:
    """``robot`` when it is a :class:`kit.scenario.Robot`; TypeError otherwise.

    A rig takes its motors' and base's figures from one typed form only, so a
    mapping (or any other object) cannot silently fall back on defaults for
    the fields it lacks or misspells.

    >>> from kit.scenario import Robot
    >>> robot_of(Robot(speed=0.5), "SimRig").speed
    0.5
    >>> robot_of({"speed": 0.5}, "SimRig")
    Traceback (most recent call last):
    ...
    TypeError: SimRig: robot must be a kit.scenario.Robot (a scenario's robot, or Robot(speed=..., ...)), not a dict
    """  # noqa: E501
    from kit.scenario.objects import Robot

    if not isinstance(robot, Robot):
        raise TypeError(
            f"{who}: robot must be a kit.scenario.Robot (a scenario's robot, or "
            f"Robot(speed=..., ...)), not a {type(robot).__name__}"
        )
    checked: Any = robot  # Robot is made by dataclasses.make_dataclass
    return checked


@runtime_checkable
class Rig(Protocol):
    """What the controller needs of a rig.

    Every action is a generator to be run with ``yield from`` inside a SimPy
    process on ``rig.env``; it returns when the action is done.
    """

    env: simpy.Environment

    def pose(self) -> tuple[float, float, float]:
        """Current (x, y, heading) of the robot base, m and rad."""
        ...

    def pan_to(self, angle: float) -> Step:
        """Turn the pan motor M2 to ``angle`` rad (0 right, pi/2 ahead, pi left)."""
        ...

    def tilt_to(self, angle: float) -> Step:
        """Turn the tilt motor M1 to ``angle`` rad (0 horizontal)."""
        ...

    def ping(self) -> Generator[simpy.Event, object, Reading]:
        """Emit once and wait for the echo; returns a :class:`Reading`."""
        ...

    def move(self, distance: float) -> Step:
        """Drive the base straight ahead by ``distance`` m."""
        ...

    def turn(self, angle: float) -> Step:
        """Turn the base in place by ``angle`` rad (counter-clockwise > 0)."""
        ...

    def close(self) -> None:
        """Release the rig (stop motors, close ports, flush logs)."""
        ...

"""A rig takes its robot as a kit.scenario.Robot only: no silent defaults."""

from __future__ import annotations

import math

import pytest
import simpy

from kit.rig import events as ev
from kit.rig import robot_of
from kit.rig.serial import SerialRig
from kit.rig.simulated import SimRig
from kit.scenario import Robot


@pytest.mark.parametrize("robot", [{"speed": 0.5}, {"sped": 0.5}, object()])
def test_simrig_refuses_a_robot_that_is_not_a_robot(robot: object) -> None:
    # A dict used to be read with .get(): a misspelt key was silently a default.
    with pytest.raises(TypeError, match=r"SimRig: robot must be a kit\.scenario"):
        SimRig(simpy.Environment(), world=None, robot=robot)  # type: ignore[arg-type]


def test_serialrig_refuses_a_dict_robot_before_opening_the_port() -> None:
    # SerialRig read the robot with getattr: a dict silently gave 0.2 m/s, 1 s.
    with pytest.raises(TypeError, match="SerialRig: robot must be"):
        SerialRig(simpy.Environment(), "loop://", robot={"speed": 0.5})  # type: ignore[arg-type]


def test_simrig_takes_every_figure_from_its_robot() -> None:
    robot = Robot(
        speed=0.5,
        turn_time=2.0,
        pan_step=math.radians(0.9),
        pan_rate=100.0,
        tilt_step=math.radians(3.6),
        tilt_rate=50.0,
    )
    rig = SimRig(simpy.Environment(), world=None, robot=robot)
    assert (rig.speed, rig.turn_time) == (0.5, 2.0)
    assert (rig.pan.step, rig.pan.dt) == (math.radians(0.9), 10_000)
    assert (rig.tilt.step, rig.tilt.dt) == (math.radians(3.6), 20_000)


def test_no_robot_is_the_tables_robot() -> None:
    rig = SimRig(simpy.Environment(), world=None)
    default = Robot()
    assert (rig.speed, rig.turn_time, rig.pan.step) == (
        default.speed,
        default.turn_time,
        default.pan_step,
    )
    assert robot_of(default, "x") is default


class _Wall:
    """A world with one echo at 1 m and no surfaces."""

    def echo(self, *args: object, **kwargs: object) -> float:
        return 1.0


def test_pings_start_on_the_clock_s_ticks_after_idle_spells() -> None:
    env = simpy.Environment()
    rig = SimRig(env, _Wall())  # type: ignore[arg-type]  # echo is all it reads
    period = rig._period
    starts: list[int] = []
    panned: list[int] = []

    def proc():  # type: ignore[no-untyped-def]
        yield env.timeout(3 * period + period // 2)  # ticks nobody waits for
        starts.append((yield from rig.ping()).t)
        yield env.timeout(10 * period - env.now)  # called on a tick: that tick
        starts.append((yield from rig.ping()).t)
        starts.append((yield from rig.ping()).t)  # the next one
        panned.append((yield from rig.pan_to(math.pi)))
        panned.append(int(env.now))
        starts.append((yield from rig.ping()).t)  # the tick after the steps

    env.run(env.process(proc()))
    steps, end = panned
    assert starts == [4 * period, 10 * period, 11 * period, -(-end // period) * period]
    rows = [row for row in rig.log.rows if row[1] == ev.PAN_STEP]
    assert len(rows) == steps > 1 and rows[-1][0] == end
    assert [row[0] for row in rows] == [
        end - (steps - k) * rig.pan.dt for k in range(1, steps + 1)
    ]


def test_moves_and_turns_skip_no_tick_a_ping_would_catch() -> None:
    # The clock sleeps through a move or turn (SimRig._clock): the ping after
    # one still starts on the first tick at or after its end, on a tick too.
    env = simpy.Environment()
    rig = SimRig(env, _Wall())  # type: ignore[arg-type]  # echo is all it reads
    period = rig._period
    ends: list[int] = []
    starts: list[int] = []

    def proc():  # type: ignore[no-untyped-def]
        for move in (7.0, None, 5.5, 0.4, None, 12.0):
            if move is None:
                yield from rig.turn(math.pi / 2)
            else:
                yield from rig.move(rig.speed * move * period / 1e6)
            ends.append(int(env.now))
            starts.append((yield from rig.ping()).t)

    env.run(env.process(proc()))
    assert ends[0] == 7 * period  # a move that ends on a tick: pings on it
    assert starts == [-(-end // period) * period for end in ends]


def test_a_ping_from_another_process_during_a_move_waits_for_the_next_tick() -> None:
    env = simpy.Environment()
    rig = SimRig(env, _Wall())  # type: ignore[arg-type]  # echo is all it reads
    period = rig._period
    starts: list[int] = []

    def mover():  # type: ignore[no-untyped-def]
        yield from rig.move(rig.speed * 20 * period / 1e6)

    def pinger():  # type: ignore[no-untyped-def]
        yield env.timeout(3 * period + period // 3)
        starts.append((yield from rig.ping()).t)
        starts.append((yield from rig.ping()).t)

    env.process(mover())
    env.run(env.process(pinger()))
    assert starts == [4 * period, 5 * period]

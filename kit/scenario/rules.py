"""The rules between fields: each a small function of the checked values.

Each rule takes ``v``, the plain fields by section in the file's units
(``v["sensor"]["range_max"]``, m), and yields ``(field path, message)`` for
what is wrong; a rule may put the fields it refused back to their defaults
(:func:`_reset`) so that later rules do not repeat its complaint.
:data:`RULES` lists them in the order they are checked; a new rule is a
function added there.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import kit.scenario.fields as kf
from kit import equations as eq

#: The checked values: section -> field -> value, in the file's units.
Values = dict[str, dict[str, Any]]
#: What a rule yields: ``(field path, message)``.
Problems = Iterator[tuple[str, str]]


def _reset(v: Values, *paths: str) -> None:
    for path in paths:
        section, _, key = path.rpartition(".")
        v[section][key] = kf.FIELD[path].default


def grid_fits_in_memory(v: Values) -> Problems:
    """A run keeps the grid, its truth and its figures: cells, then bytes."""
    g = v["grid"]
    cells = g["cols"] * g["rows"]
    need = kf.RUN_BASE_BYTES + cells * kf.BYTES_PER_CELL
    if cells > kf.MAX_CELLS or need > kf.MAX_RUN_BYTES:
        yield (
            "grid",
            (
                f"{g['cols']} x {g['rows']} = {cells} cells is too large: a run "
                f"would need about {need / 1e6:.0f} MB; at most {kf.MAX_CELLS} cells "
                f"and {kf.MAX_RUN_BYTES / 1e6:.0f} MB "
                "(kit.scenario.MAX_CELLS, MAX_RUN_BYTES)"
            ),
        )
        _reset(v, "grid.cols", "grid.rows")


def range_max_beyond_range_min(v: Values) -> Problems:
    s = v["sensor"]
    if s["range_max"] <= s["range_min"]:
        yield (
            "sensor.range_max",
            (
                f"must be greater than sensor.range_min ({s['range_min']:g} m), "
                f"got {s['range_max']:g} m"
            ),
        )
        _reset(v, "sensor.range_min", "sensor.range_max")


def _shorter(
    v: Values, path: str, what: str, than: str, unit: str, why: str = ""
) -> Problems:
    """The field ``path`` must be less than the field ``than`` (same ``unit``)."""
    a, b = _value(v, path), _value(v, than)
    if a >= b:
        yield (
            path,
            f"{what} ({a:g} {unit}) must be shorter than {than} ({b:g} {unit}){why}",
        )


def _value(v: Values, path: str) -> Any:
    section, _, key = path.rpartition(".")
    return v[section][key]


def burst_within_period(v: Values) -> Problems:
    return _shorter(v, "sensor.burst", "the emission", "sensor.period", "s")


def echo_back_within_period(v: Values) -> Problems:
    s = v["sensor"]
    round_trip = 2.0 * s["range_max"] / float(eq.speed_of_sound(s["temperature"]))
    if s["period"] < round_trip:
        yield (
            "sensor.period",
            (
                f"{s['period']:g} s is shorter than the round trip of an echo from "
                f"sensor.range_max ({s['range_max']:g} m: {round_trip:.3g} s at "
                f"{s['temperature']:g} degC): the next emission would fire before the "
                "echo is back"
            ),
        )


def thresholds_in_order(v: Values) -> Problems:
    m = v["model"]
    if m["t_e"] > m["t_o"]:
        yield (
            "model.t_e",
            (
                f"the empty threshold ({m['t_e']:g}) must not exceed model.t_o "
                f"({m['t_o']:g})"
            ),
        )


def step_within_safety(v: Values) -> Problems:
    why = ", or the robot may step into an obstacle"
    return _shorter(v, "robot.step", "one step", "robot.safety", "cells", why)


def safety_within_sensor_range(v: Values) -> Problems:
    r, s, cell = v["robot"], v["sensor"], v["grid"]["cell"]
    d = r["safety"] * cell
    what = f"{r['safety']:g} cells = {d:g} m is"
    if d >= s["range_max"]:
        yield (
            "robot.safety",
            (
                f"{what} beyond sensor.range_max ({s['range_max']:g} m): no echo could "
                "block a way"
            ),
        )
    elif d <= s["range_min"]:
        yield (
            "robot.safety",
            (
                f"{what} within sensor.range_min ({s['range_min']:g} m): readings that "
                "near are rejected, so no echo could block a way"
            ),
        )


def move_long_enough(v: Values) -> Problems:
    step, cell = v["robot"]["step"], v["grid"]["cell"]
    if step * cell < kf.MIN_MOVE:
        yield (
            "robot.step",
            (
                f"one move of {step:g} cells is {step * cell:g} m; a move is at least "
                f"{kf.MIN_MOVE * 1000:g} mm (kit.scenario.MIN_MOVE)"
            ),
        )


def pan_step_divides_90(v: Values) -> Problems:
    ratio = 90 / v["robot"]["pan_step"]
    if abs(ratio - round(ratio)) > 1e-6:
        yield (
            "robot.pan_step",
            (
                f"{v['robot']['pan_step']:g} deg does not divide 90 deg: the pan motor "
                "could not point right, ahead and left"
            ),
        )


def actions_end_within_max_time(v: Values) -> Problems:
    """Each single action takes less than max_time (the controller looks at
    the clock between actions), so a run can stop in time."""
    r, s, cell = v["robot"], v["sensor"], v["grid"]["cell"]
    step = r["step"]
    pan, tilt = round(90 / r["pan_step"]), round(90 / r["tilt_step"])
    actions = (
        (
            "robot.speed",
            f"one move ({step:g} {'cell' if step == 1 else 'cells'} = "
            f"{step * cell:g} m at {r['speed']:g} m/s)",
            step * cell / r["speed"],
        ),
        ("robot.turn_time", "one 90 deg turn", r["turn_time"]),
        (
            "robot.pan_rate",
            f"a 90 deg pan ({pan} steps at {r['pan_rate']:g} steps/s)",
            pan / r["pan_rate"],
        ),
        (
            "robot.tilt_rate",
            f"a 90 deg tilt ({tilt} steps at {r['tilt_rate']:g} steps/s)",
            tilt / r["tilt_rate"],
        ),
        (
            "sensor.pings",
            f"a cone's {s['pings']} pings (one per sensor.period of {s['period']:g} s)",
            s["pings"] * s["period"],
        ),
    )
    for path, what, seconds in actions:
        if seconds >= r["max_time"]:
            yield (
                path,
                (
                    f"{what} takes {seconds:.4g} s, not less than robot.max_time "
                    f"({r['max_time']:g} s): the run could not stop in time"
                ),
            )


def emissions_bounded(v: Values) -> Problems:
    """The ping clock ticks all through a run: at most MAX_EMISSIONS times."""
    t, period = v["robot"]["max_time"], v["sensor"]["period"]
    if t / period > kf.MAX_EMISSIONS:
        yield (
            "robot.max_time",
            (
                f"{t:g} s at one emission per sensor.period ({period:g} s) is "
                f"{t / period:.3g} emissions; at most {kf.MAX_EMISSIONS} "
                "(kit.scenario.MAX_EMISSIONS)"
            ),
        )


RULES: tuple[Callable[[Values], Problems], ...] = (
    grid_fits_in_memory,
    range_max_beyond_range_min,
    burst_within_period,
    echo_back_within_period,
    thresholds_in_order,
    step_within_safety,
    safety_within_sensor_range,
    move_long_enough,
    pan_step_divides_90,
    actions_end_within_max_time,
    emissions_bounded,
)

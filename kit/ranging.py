"""The range finder's equations (sec. 3-2 of the paper), one function each.

Achour et al. time the echo with a counter clocked at the period T of eq. (1),
so that one count is one resolution step x of range: the counter's N gives
the time of flight (eq. 2) and the range (eq. 3).  :class:`kit.sensor.Sensor`
and the rigs use them; they are importable from :mod:`kit.equations` too.
Scalars or arrays, SI units (m, s).
"""

from __future__ import annotations

from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.params import Real
from kit.params import non_negative as _non_negative
from kit.params import positive as _positive
from kit.params import result as _result
from kit.scenario.fields import si_default

__all__ = [
    "C_PAPER",
    "RESOLUTION",
    "counter_period",
    "time_of_flight",
    "range_from_tof",
    "counter_counts",
    "speed_of_sound",
]

#: The speed of sound the paper takes, m/s (sec. 3-2: 343 m/s at 20 degC; the
#: kit's sensor computes it from its temperature, :func:`speed_of_sound`).
C_PAPER = 343.0
#: The counter's resolution x of eq. (1), m: the scenario format's default
#: (:mod:`kit.scenario.fields`, ``sensor.resolution``).
RESOLUTION = si_default("sensor.resolution")

# Overloads: plain numbers give plain numbers (the sensor's per-ping arithmetic).


@overload
def counter_period(x: float = ..., c: float = ...) -> float: ...
@overload
def counter_period(x: ArrayLike = ..., c: ArrayLike = ...) -> Real: ...
def counter_period(x: ArrayLike = RESOLUTION, c: ArrayLike = C_PAPER) -> Real:
    """Clock period T that makes the counter tick once per ``x`` of range.

    .. math:: T = \\frac{2x}{c}

    Achour et al., eq. (1).

    Parameters
    ----------
    x : float or array, m
        Range resolution of one count (the paper: 1 cm).
    c : float or array, m/s
        Speed of sound (the paper: 343 m/s at 20 degC).

    Returns
    -------
    T : float or array, s

    Examples
    --------
    >>> round(counter_period() * 1e6, 2)  # microseconds
    58.31
    """
    return _result(2.0 * _positive("x", x) / _positive("c", c))


@overload
def time_of_flight(n: float, period: float) -> float: ...
@overload
def time_of_flight(n: ArrayLike, period: ArrayLike) -> Real: ...
def time_of_flight(n: ArrayLike, period: ArrayLike) -> Real:
    """Time of flight from the counter's ``n`` pulses.

    .. math:: TOF = T \\cdot N

    Achour et al., eq. (2).

    Parameters
    ----------
    n : int or array
        Counter value, pulses from the emission start to the first echo.
    period : float or array, s
        Counter clock period T, eq. (1).

    Returns
    -------
    TOF : float or array, s

    Examples
    --------
    >>> round(time_of_flight(800, counter_period()) * 1e3, 1)  # 8 m, in ms
    46.6
    """
    return _result(_non_negative("n", n) * _positive("period", period))


@overload
def range_from_tof(tof: float, c: float = ...) -> float: ...
@overload
def range_from_tof(tof: ArrayLike, c: ArrayLike = ...) -> Real: ...
def range_from_tof(tof: ArrayLike, c: ArrayLike = C_PAPER) -> Real:
    """Range from the time of flight (there and back).

    .. math:: d = \\frac{c \\cdot TOF}{2}

    Achour et al., eq. (3).

    Parameters
    ----------
    tof : float or array, s
    c : float or array, m/s

    Returns
    -------
    d : float or array, m

    Examples
    --------
    >>> round(range_from_tof(time_of_flight(250, counter_period())), 6)
    2.5
    """
    return _result(_positive("c", c) * _non_negative("tof", tof) / 2.0)


@overload
def counter_counts(tof: float, period: float) -> int: ...
@overload
def counter_counts(tof: ArrayLike, period: ArrayLike) -> int | NDArray[np.int64]: ...
def counter_counts(tof: ArrayLike, period: ArrayLike) -> int | NDArray[np.int64]:
    """Pulses the counter has counted after ``tof`` seconds (eq. (2) inverted).

    .. math:: N = \\lfloor TOF / T \\rfloor

    The counter only counts whole periods, so the range it reports is
    quantised to the resolution ``x`` of eq. (1).  Achour et al., eq. (2).

    Parameters
    ----------
    tof : float or array, s
    period : float or array, s

    Returns
    -------
    N : int or array of int

    Examples
    --------
    >>> T = counter_period()
    >>> int(counter_counts(time_of_flight(123, T) + 0.5 * T, T))
    123
    """
    ratio = _non_negative("tof", tof) / _positive("period", period)
    # A tiny allowance so that an exact multiple is not lost to rounding.
    n = np.floor(ratio * (1 + 1e-12)).astype(np.int64)
    return int(n) if n.ndim == 0 else n


@overload
def speed_of_sound(temperature_c: float) -> float: ...
@overload
def speed_of_sound(temperature_c: ArrayLike) -> Real: ...
def speed_of_sound(temperature_c: ArrayLike) -> Real:
    """Speed of sound in dry air at ``temperature_c`` degrees Celsius.

    .. math:: c = 331.3 \\sqrt{1 + T / 273.15}

    The kit's extension: the paper fixes c = 343 m/s at 20 degC (sec. 3-2).

    Parameters
    ----------
    temperature_c : float or array, degC

    Returns
    -------
    c : float or array, m/s

    Examples
    --------
    >>> round(speed_of_sound(20.0), 1)
    343.2
    """
    t = np.asarray(temperature_c, dtype=float)
    if np.any(~(t > -273.15)):
        raise ValueError(f"temperature_c must be above -273.15 degC, got {t}")
    return _result(331.3 * np.sqrt(1.0 + t / 273.15))

"""The sonar sensor: range finder, beam and timing (sec. 3 of the paper).

A :class:`Sensor` holds the physical sensor's parameters in SI units, with the
paper's values as defaults (from :data:`kit.scenario.fields.FIELDS`).  The
world uses the beam and noise parameters to make echoes; the rig uses the
timings; the grid uses ``range_min``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from kit import equations as eq
from kit.scenario.fields import si_default


@dataclass(frozen=True)
class Sensor:
    """Parameters of the ultrasonic range finder.

    Attributes
    ----------
    fov : float, rad
        Total beam width over which rays are cast (the paper observed 20-25 deg;
        default 25 deg).
    rays : int
        Rays cast across the beam.
    range_min, range_max : float, m
        Readings outside [range_min, range_max] are rejected (sec. 3-2:
        R_min = 9.45 mm; R_max = 8 m, the amplifier's range).
    noise : float, m
        Standard deviation of the Gaussian range noise (two readings of one
        target differ by less than 5 cm, sec. 3-3).
    height : float, m
        Height of the sensor above the floor (sec. 3-3: one metre).
    temperature : float, degC
        Air temperature; sets the speed of sound.
    misread : float
        Probability that a reading is a misreading (a random range).
    pattern : str
        ``"rays"`` (a fan of rays across ``fov``) or ``"piston"`` (a fan whose
        rays are kept with the piston directivity 2 J1(x)/x).
    period, burst : float, s
        Emission-reception period (100 ms) and emission duration (1.5 ms).
    pings : int
        Pings per cone, averaged (the paper reads each cone twice).
    resolution : float, m
        Range of one counter count, x of eq. (1) (1 cm).
    """

    fov: float = si_default("sensor.fov")
    rays: int = si_default("sensor.rays")
    range_min: float = si_default("sensor.range_min")
    range_max: float = si_default("sensor.range_max")
    noise: float = si_default("sensor.noise")
    height: float = si_default("sensor.height")
    temperature: float = si_default("sensor.temperature")
    misread: float = si_default("sensor.misread")
    pattern: str = si_default("sensor.pattern")
    period: float = si_default("sensor.period")
    burst: float = si_default("sensor.burst")
    pings: int = si_default("sensor.pings")
    resolution: float = si_default("sensor.resolution")

    @cached_property
    def c(self) -> float:
        """Speed of sound at the sensor's temperature, m/s."""
        return float(eq.speed_of_sound(self.temperature))

    @cached_property
    def counter_period(self) -> float:
        """Counter clock period T of eq. (1), s."""
        return float(eq.counter_period(self.resolution, self.c))

    def counts(self, r: float) -> int:
        """Counter value N for a true range ``r`` (eqs. 1-3), quantised."""
        tof = 2.0 * r / self.c
        return eq.counter_counts(tof, self.counter_period)

    def range_of(self, n: int) -> float:
        """Range in metres of a counter value ``n`` (eqs. 2-3)."""
        return eq.range_from_tof(eq.time_of_flight(n, self.counter_period), self.c)

    def quantise(self, r: float) -> tuple[int, float]:
        """The counter value N for a true range ``r`` and the range it reports.

        ``(counts(r), range_of(counts(r)))`` of eqs. (1)-(3), in plain floats:
        the world and the simulated rig call it on every ping, where NumPy's
        checked scalars would cost more than the ping itself.
        ``tests/test_sensor.py`` checks it against those two on many ranges.

        >>> s = Sensor()
        >>> n, r = s.quantise(1.2345)
        >>> n, round(r, 6), n == s.counts(1.2345)
        (123, 1.23, True)
        """
        c, period = self.c, self.counter_period
        # The same allowance as eq.counter_counts: an exact multiple is kept.
        n = math.floor((2.0 * r / c) / period * (1 + 1e-12))
        return n, c * (n * period) / 2.0

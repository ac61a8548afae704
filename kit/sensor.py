"""The sonar sensor: range finder, beam and timing (sec. 3 of the paper).

A :class:`Sensor` holds the physical sensor's parameters in SI units, with the
paper's values as defaults.  The world uses the beam and noise parameters to
make echoes; the rig uses the timings; the grid uses ``range_min``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kit import equations as eq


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

    fov: float = float(np.radians(25.0))
    rays: int = 25
    range_min: float = 0.00945
    range_max: float = 8.0
    noise: float = 0.01
    height: float = 1.0
    temperature: float = 20.0
    misread: float = 0.0
    pattern: str = "rays"
    period: float = 0.1
    burst: float = 0.0015
    pings: int = 2
    resolution: float = 0.01

    @property
    def c(self) -> float:
        """Speed of sound at the sensor's temperature, m/s."""
        return eq.speed_of_sound(self.temperature)

    @property
    def counter_period(self) -> float:
        """Counter clock period T of eq. (1), s."""
        return eq.counter_period(self.resolution, self.c)

    def counts(self, r: float) -> int:
        """Counter value N for a true range ``r`` (eqs. 1-3), quantised."""
        tof = 2.0 * r / self.c
        return eq.counter_counts(tof, self.counter_period)

    def range_of(self, n: int) -> float:
        """Range in metres of a counter value ``n`` (eqs. 2-3)."""
        return eq.range_from_tof(eq.time_of_flight(n, self.counter_period), self.c)

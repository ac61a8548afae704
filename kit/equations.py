"""The paper's equations, one plain-NumPy function each.

Achour, Toumi and M'sirdi, "Building environment maps using neural networks".
Every function takes scalars or arrays and broadcasts; units are SI (m, s, rad).
These names are the kit's public API: the grid, the nets, the lessons and the
graders all call them.  Where the paper is silent, the kit's reading is the one
of ``docs/PAPER.md`` and is marked "the kit's reading".

This module holds the map's equations: the sonar pattern's profiles (eqs.
4-9), the Bayes update (eq. 13), Table 3's classes and Fig 12's hysteresis.
The counter's (eqs. 1-3, :mod:`kit.ranging`) and back-propagation's (eqs.
10-12, :mod:`kit.learning`) are in their own modules and importable from
here as well (``kit.equations.counter_period``, ``kit.equations.learning_rate``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.learning import (  # back-propagation, sec. 5-1: importable from here too
    apply_step,
    error_energy,
    global_error,
    learning_rate,
    momentum_step,
)
from kit.params import Real
from kit.params import anywhere as _anywhere
from kit.params import check as _check
from kit.params import non_negative as _non_negative
from kit.params import positive as _positive
from kit.params import result as _result
from kit.ranging import (  # the counter, sec. 3-2: importable from here too
    C_PAPER,
    RESOLUTION,
    counter_counts,
    counter_period,
    range_from_tof,
    speed_of_sound,
    time_of_flight,
)
from kit.scenario.fields import si_default

_Floats = NDArray[np.float64]  # the inner arithmetic's arrays (kit.grid's hot path)

__all__ = [
    "CLASS_BOUNDS",
    "counter_period",
    "time_of_flight",
    "range_from_tof",
    "counter_counts",
    "speed_of_sound",
    "pe_delta",
    "pe_theta",
    "p_empty",
    "po_delta",
    "po_theta",
    "p_occupied",
    "measurement_likelihood",
    "bayes_update",
    "certainty",
    "classify",
    "hysteresis",
    "EMPTY",
    "UNKNOWN",
    "OCCUPIED",
    "C_PAPER",
    "RESOLUTION",
    "K",
    "T_O",
    "T_E",
    "learning_rate",
    "error_energy",
    "global_error",
    "momentum_step",
    "apply_step",
]

#: Hysteresis states of a cell (Fig 12).
EMPTY, UNKNOWN, OCCUPIED = -1, 0, 1
_EMPTY_8, _OCCUPIED_8 = np.int8(EMPTY), np.int8(OCCUPIED)  # as a grid stores them
#: The defaults of the scenario format's table (:mod:`kit.scenario.fields`):
#: k of p(M|o) and Fig 12's thresholds.
K = si_default("model.k")
T_O, T_E = si_default("model.t_o"), si_default("model.t_e")


def _omega(omega: ArrayLike) -> Real:
    return _check("omega", omega, lambda v: (v > 0) & (v < np.pi), "in (0, pi) rad")


# --- Sec. 4: the sonar pattern --------------------------------------------------


def pe_delta(delta: ArrayLike, r: ArrayLike, eps: ArrayLike, rmin: ArrayLike) -> Real:
    """Radial profile of the probably-empty region.

    .. math:: P_E(\\delta) = 1 - \\left(\\frac{\\delta - R_{min}}{R - \\varepsilon
              - R_{min}}\\right)^2 \\quad \\delta \\in [R_{min}, R - \\varepsilon]

    and 0 elsewhere.  Achour et al., eq. (5).

    Parameters
    ----------
    delta : float or array, m
        Distance from the sensor to the point.
    r : float or array, m
        Range measured, R.
    eps : float or array, m
        Mean sonar deviation error, epsilon (> 0).
    rmin : float or array, m
        Shortest range the sensor reads, R_min (>= 0, < R).

    Returns
    -------
    PE : float or array, in [0, 1]

    Examples
    --------
    >>> pe_delta(0.5, r=2.0, eps=0.5, rmin=0.5)    # at R_min: surely empty
    1.0
    >>> pe_delta(1.0, r=2.0, eps=0.5, rmin=0.5)    # midway: 1 - (1/2)**2
    0.75
    >>> pe_delta(1.5, r=2.0, eps=0.5, rmin=0.5)    # at R - eps
    0.0
    """
    delta = np.asarray(delta, dtype=float)
    r = _positive("r", r)
    eps = _positive("eps", eps)
    rmin = _non_negative("rmin", rmin)
    if _anywhere(rmin >= r):
        raise ValueError(f"rmin must be < r, got rmin={rmin}, r={r}")
    return _result(_pe_delta(delta, r, eps, rmin))


def _pe_delta(delta: _Floats, r: Real, eps: Real, rmin: Real) -> _Floats:
    """Eq. (5)'s arithmetic on checked arguments (:func:`pe_delta`; kit.grid)."""
    span = r - eps - rmin
    inside = (delta >= rmin) & (delta <= r - eps)
    inside &= span > 0
    # (delta - R_min) / span inside; 1 elsewhere, where P_E is 1 - 1 = 0 and
    # span may be 0: nothing is divided there.  (ratio is a fresh array: the
    # rest in place.)
    ratio = np.divide(delta - rmin, span, out=np.ones(np.shape(inside)), where=inside)
    np.square(ratio, out=ratio)
    return np.subtract(1.0, ratio, out=ratio)


def pe_theta(theta: ArrayLike, omega: ArrayLike) -> Real:
    """Angular profile of the probably-empty region.

    .. math:: P_E(\\theta) = 1 - \\left(\\frac{2\\theta}{\\omega}\\right)^2
              \\quad \\theta \\in [-\\omega/2, \\omega/2]

    and 0 elsewhere.  Achour et al., eq. (6).

    Parameters
    ----------
    theta : float or array, rad
        Angle between the beam's axis and the point, seen from the sensor.
    omega : float or array, rad
        Beam width in the plane, in (0, pi) (the paper: 30 deg).

    Returns
    -------
    PE : float or array, in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> pe_theta(0.0, np.radians(30))
    1.0
    >>> round(pe_theta(np.radians(7.5), np.radians(30)), 6)
    0.75
    >>> pe_theta(np.radians(20), np.radians(30))
    0.0
    """
    return _result(_pe_theta(np.asarray(theta, dtype=float), _omega(omega)))


def _pe_theta(theta: _Floats, omega: Real) -> _Floats:
    """Eq. (6)'s arithmetic on checked arguments (:func:`pe_theta`; kit.grid)."""
    half = omega / 2  # theta / half is 2 theta / omega, rounded the same
    value = 1.0 - (theta / half) ** 2
    return np.where(np.abs(theta) <= half, value, 0.0)


def p_empty(
    delta: ArrayLike,
    theta: ArrayLike,
    r: ArrayLike,
    eps: ArrayLike,
    rmin: ArrayLike,
    omega: ArrayLike,
) -> Real:
    """Probability that the point (delta, theta) of the cone is empty.

    .. math:: P_E(x, y) = P_E(\\delta) \\cdot P_E(\\theta)

    Achour et al., eq. (4), from eqs. (5) and (6).

    Parameters
    ----------
    delta, r, eps, rmin : float or array, m
        As in :func:`pe_delta`.
    theta, omega : float or array, rad
        As in :func:`pe_theta`.

    Returns
    -------
    PE : float or array, in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> p_empty(1.0, np.radians(7.5), r=2.0, eps=0.5, rmin=0.5, omega=np.radians(30))
    0.5625
    """
    return _result(
        np.asarray(pe_delta(delta, r, eps, rmin)) * np.asarray(pe_theta(theta, omega))
    )


def po_delta(delta: ArrayLike, r: ArrayLike, eps: ArrayLike) -> Real:
    """Radial profile of the probably-occupied band on the beam front.

    .. math:: P_O(\\delta) = 1 - \\left(\\frac{\\delta - R}{\\varepsilon}\\right)^2
              \\quad \\delta \\in [R - \\varepsilon, R + \\varepsilon]

    and 0 elsewhere.  Achour et al., eq. (8).

    Parameters
    ----------
    delta : float or array, m
    r : float or array, m
        Range measured, R (> 0).
    eps : float or array, m
        Mean sonar deviation error, epsilon (> 0).

    Returns
    -------
    PO : float or array, in [0, 1]

    Examples
    --------
    >>> po_delta(2.0, r=2.0, eps=0.2)   # on the arc: surely occupied
    1.0
    >>> round(po_delta(2.1, r=2.0, eps=0.2), 6)
    0.75
    >>> po_delta(2.3, r=2.0, eps=0.2)
    0.0
    """
    delta = np.asarray(delta, dtype=float)
    return _result(_po_delta(delta, _positive("r", r), _positive("eps", eps)))


def _po_delta(delta: _Floats, r: Real, eps: Real) -> _Floats:
    """Eq. (8)'s arithmetic on checked arguments (:func:`po_delta`; kit.grid)."""
    off = delta - r
    value = 1.0 - (off / eps) ** 2
    return np.where(np.abs(off) <= eps, value, 0.0)


def po_theta(theta: ArrayLike, omega: ArrayLike) -> Real:
    """Angular profile of the probably-occupied band.

    .. math:: P_O(\\theta) = 1 - \\left(\\frac{2\\theta}{\\omega}\\right)^2
              \\quad \\theta \\in [-\\omega/2, \\omega/2]

    and 0 elsewhere.  Achour et al., eq. (9) (the same shape as eq. (6)).

    Parameters
    ----------
    theta, omega : float or array, rad

    Returns
    -------
    PO : float or array, in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> round(po_theta(np.radians(-7.5), np.radians(30)), 6)
    0.75
    """
    return pe_theta(theta, omega)


def p_occupied(
    delta: ArrayLike, theta: ArrayLike, r: ArrayLike, eps: ArrayLike, omega: ArrayLike
) -> Real:
    """Probability that the point (delta, theta) of the cone is occupied.

    .. math:: P_O(x, y) = P_O(\\delta) \\cdot P_O(\\theta)

    Achour et al., eq. (7), from eqs. (8) and (9).

    Parameters
    ----------
    delta, r, eps : float or array, m
    theta, omega : float or array, rad

    Returns
    -------
    PO : float or array, in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> round(p_occupied(2.1, np.radians(7.5), r=2.0, eps=0.2, omega=np.radians(30)), 6)
    0.5625
    """
    return _result(
        np.asarray(po_delta(delta, r, eps)) * np.asarray(po_theta(theta, omega))
    )


# --- Sec. 6: the grid update ------------------------------------------------------


def measurement_likelihood(pe: ArrayLike, po: ArrayLike, k: float = K) -> Real:
    """p(M|o), the probability of the measurement given the cell is occupied.

    .. math:: p(M|o) = \\frac{1}{2} + \\frac{k}{2} (P_O - P_E)

    The kit's reading: the paper says p(M|o) "is obtained using the sensor
    model" (sec. 6) without a formula.  With 0 < k < 1 no cell ever locks at
    0 or 1.  Feeds Achour et al., eq. (13).

    Parameters
    ----------
    pe, po : float or array, in [0, 1]
        Eqs. (4) and (7) at the cell.
    k : float, in (0, 1)
        Confidence in the sensor model.

    Returns
    -------
    p(M|o) : float or array, in (0, 1)

    Examples
    --------
    >>> measurement_likelihood(0.0, 1.0)      # on the arc
    0.95
    >>> round(measurement_likelihood(1.0, 0.0), 6)   # on the axis, short of R
    0.05
    >>> measurement_likelihood(0.0, 0.0)      # no information
    0.5
    """
    k_ = _check("k", k, lambda v: (v > 0) & (v < 1), "in (0, 1)")
    pe = np.asarray(pe, dtype=float)
    po = np.asarray(po, dtype=float)
    return _result(_likelihood(pe, po, k_))


def _likelihood(pe: _Floats, po: _Floats, k: Real) -> _Floats:
    """p(M|o)'s arithmetic on checked arguments (:func:`measurement_likelihood`)."""
    return 0.5 + 0.5 * k * (po - pe)


def bayes_update(p: ArrayLike, p_m_o: ArrayLike) -> Real:
    """Bayes update of a cell's occupancy probability by one measurement.

    .. math:: p(o|M) = \\frac{p(M|o)\\, p_o}{p(M|o)\\, p_o + p(M|E)\\, p_E},
              \\qquad p(M|E) = 1 - p(M|o), \\; p_E = 1 - p_o

    Achour et al., eq. (13).

    Parameters
    ----------
    p : float or array, in (0, 1)
        p_o, the cell's occupancy probability before the update.
    p_m_o : float or array, in (0, 1)
        p(M|o), from :func:`measurement_likelihood`.

    Returns
    -------
    p(o|M) : float or array, in (0, 1)

    Examples
    --------
    >>> round(bayes_update(0.5, 0.95), 6)   # the prior 0.5 takes the evidence
    0.95
    >>> round(bayes_update(0.95, 0.95), 6)  # the same evidence again
    0.997238
    >>> bayes_update(0.3, 0.5)              # no information: no change
    0.3
    """
    p = np.asarray(p, dtype=float)
    p_m_o = np.asarray(p_m_o, dtype=float)
    return _result(_bayes(p, p_m_o))


def _bayes(p: _Floats, p_m_o: _Floats) -> _Floats:
    """Eq. (13)'s arithmetic on float arrays (:func:`bayes_update`; kit.grid)."""
    num = p_m_o * p
    den = (1.0 - p_m_o) * (1.0 - p)
    den += num  # (in place: the same sums, an array fewer each)
    num /= den
    return num


def certainty(p: ArrayLike) -> Real:
    """Certainty value shown for a cell, from its occupancy probability.

    .. math:: v = 2p - 1

    v in [-1, 0[ is empty, ]0, 1] occupied, 0 unknown (sec. 5-2 and sec. 7:
    the kit's reading of the paper's two scales).

    Parameters
    ----------
    p : float or array, in [0, 1]

    Returns
    -------
    v : float or array, in [-1, 1]

    Examples
    --------
    >>> certainty(0.5), certainty(0.95), certainty(0.0)
    (0.0, 0.8999999999999999, -1.0)
    """
    return _result(_certainty(np.asarray(p, dtype=float)))


def _certainty(p: _Floats) -> _Floats:
    """v = 2p - 1 on a float array (:func:`certainty`; kit.grid)."""
    return 2.0 * p - 1.0


#: The certainty values that bound the six classes of Table 3 (sec. 5-2).
CLASS_BOUNDS = (-0.6, -0.3, 0.0, 0.3, 0.6)


def classify(v: ArrayLike) -> int | NDArray[np.int64]:
    """The six map classes of sec. 5-2 (Table 3), as integers.

    =====  ====================  ==================
    class  meaning               certainty v
    =====  ====================  ==================
    -3     highly empty          [-1.0, -0.6[
    -2     fairly empty          [-0.6, -0.3[
    -1     weakly empty          [-0.3, 0.0[
     0     unknown               v == 0
    +1     weakly occupied       ]0.0, 0.3]
    +2     fairly occupied       ]0.3, 0.6]
    +3     highly occupied       ]0.6, 1.0]
    =====  ====================  ==================

    Achour et al., sec. 5-2, Table 3.

    Parameters
    ----------
    v : float or array, in [-1, 1]

    Returns
    -------
    class : int or array of int

    Examples
    --------
    >>> classify([-1.0, -0.6, -0.3, -0.01, 0.0, 0.3, 0.31, 1.0]).tolist()
    [-3, -2, -1, -1, 0, 1, 2, 3]
    """
    v = np.asarray(v, dtype=float)
    if np.any(~((v >= -1.0) & (v <= 1.0))):
        raise ValueError("v must lie in [-1, 1] (and not be NaN)")
    lo = np.array(CLASS_BOUNDS)
    # Empty side: [a, b[ intervals -> count bounds <= v; occupied: ]a, b].
    neg = np.searchsorted(lo[:3], v, side="right") - 3  # -3..0 for v < 0
    pos = np.searchsorted(lo[2:], v, side="left")  # 1..3 for v > 0
    out = np.where(v < 0, neg, np.where(v > 0, pos, 0)).astype(np.int64)
    return int(out) if out.ndim == 0 else out


def hysteresis(
    state: ArrayLike, v: ArrayLike, t_o: float = T_O, t_e: float = T_E
) -> int | NDArray[np.int8]:
    """The hysteresis comparator of Fig 12 on a cell's certainty value.

    From unknown or empty, a cell becomes occupied when v > T_O and is empty
    otherwise; once occupied it stays occupied until v < T_E.  States are
    ``EMPTY`` (-1), ``UNKNOWN`` (0) and ``OCCUPIED`` (+1).  Achour et al.,
    sec. 6 and Fig 12 (the kit's reading: the thresholds act on v).

    Parameters
    ----------
    state : int or array of int
        States before this measurement.
    v : float or array, in [-1, 1]
        Certainty values after the Bayes update.
    t_o, t_e : float
        Occupancy and emptiness thresholds, t_e <= t_o (the paper: 0.25, 0.1).

    Returns
    -------
    state : int or array of int
        -1 or +1 (a comparator never returns unknown).

    Examples
    --------
    >>> hysteresis([0, -1, 1, 1], [0.2, 0.3, 0.2, 0.05]).tolist()
    [-1, 1, 1, -1]
    """
    if t_e > t_o:
        raise ValueError(f"t_e must be <= t_o, got t_e={t_e}, t_o={t_o}")
    out = _hysteresis(np.asarray(state), np.asarray(v, dtype=float), t_o, t_e)
    return int(out) if out.ndim == 0 else out


def _hysteresis(state: ArrayLike, v: Real, t_o: float, t_e: float) -> NDArray[np.int8]:
    """Fig 12's arithmetic on checked thresholds (:func:`hysteresis`; kit.grid)."""
    occupied = np.where(state == OCCUPIED, v >= t_e, v > t_o)
    return np.where(occupied, _OCCUPIED_8, _EMPTY_8)  # int8, as the grid's state

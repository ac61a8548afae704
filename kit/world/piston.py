"""The piston pattern: the beam of a circular piston transducer.

The kit's extension for the advanced lesson (``sensor.pattern: piston``):
each ray of the fan is kept with the piston's directivity.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["piston_directivity"]

# First zero of J1: the first null of a piston's main lobe.
_J1_ZERO = 3.8317059702075125


def piston_directivity(
    theta: ArrayLike, half_width: float
) -> float | NDArray[np.float64]:
    """Intensity directivity of a circular piston transducer.

    .. math:: D(\\theta) = \\left(\\frac{2 J_1(x)}{x}\\right)^2, \\quad
              x = ka \\sin\\theta, \\quad ka = \\frac{j_{1,1}}{\\sin(\\omega_0/2)}

    with :math:`j_{1,1} = 3.8317` the first zero of :math:`J_1`, so that the
    first null of the main lobe falls at ``half_width`` = :math:`\\omega_0/2`.
    :math:`2 J_1(x)/x` is summed from its power series,
    :math:`\\sum_m (-1)^m (x/2)^{2m} / (m!\\,(m+1)!)`, exact to double precision
    on the main lobe.  The kit's extension for the advanced lesson: the paper
    notes the beam's "increasing energy content towards the acoustic axis"
    (Achour et al., sec. 4).

    Parameters
    ----------
    theta : float or array, rad
        Angle from the acoustic axis, within ``half_width``.
    half_width : float, rad
        Half the beam width to the first null (the kit: ``sensor.fov / 2``).

    Returns
    -------
    D : float or array, in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> piston_directivity(0.0, np.radians(12.5))
    1.0
    >>> round(piston_directivity(np.radians(12.5), np.radians(12.5)), 12)
    0.0
    """
    angle = np.asarray(theta, dtype=float)
    ka = _J1_ZERO / math.sin(half_width)
    u = (0.5 * ka * np.sin(angle)) ** 2
    term = np.ones_like(u)
    total = np.ones_like(u)
    for m in range(1, 30):
        term = term * (-u) / (m * (m + 1))
        total = total + term
    out = total * total
    return float(out) if out.ndim == 0 else out

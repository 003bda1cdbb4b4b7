"""The ground a rigid wheel rim touches: the envelope of a circle of radius R rolled over
the profile, as vehicle-dynamics road models give it to a tyre model.

A rim of radius R with its centre above abscissa x_c rests on the profile h at the
height z_c(x_c) = max over the rim angle theta of h(x_c + R sin theta) + R cos theta,
theta the angle of the contact normal from the vertical (positive when the contact point
lies ahead of the centre). At the maximising angle theta* the rim touches the ground at
x* = x_c + R sin theta*, and the contact plane (tangent to the rim there) has the slope
angle theta*. Returned is that plane, as the wheel-soil model expects its ground patch
(a plane through the query abscissa): its height at x_c,
h_e = h(x*) - R sin theta* tan theta*, and its slope angle theta*. The distance from the
centre to that plane along its normal is (z_c - h_e) cos theta* = R, so a rigid wheel on
the plane sits where it sits on the profile. On a straight ground line the envelope gives
the point values (height and slope at x_c); over a step it gives the circle over the
corner. R = 0 is the point query.

Numerics: theta on a uniform grid over [-THETA_MAX, THETA_MAX] with arc spacing
R dtheta no larger than an eighth of the profile's knot spacing, then the parabola through
the best grid point and its neighbours (vectorised numpy over all queries at once;
profile heights from Profile.evaluate). Contact normals steeper than THETA_MAX (a wall
of more than 80 deg under the rim) are met at THETA_MAX. The sine and tangent of the
contact angle are the C library's (``math``), so that the compiled twin
(rim_envelope_core.c, used by :class:`RimEnvelope` where it is built) gives the same
numbers bit for bit.

References
----------
.. [1] H. B. Pacejka, Tire and Vehicle Dynamics, 3rd ed., 2012, section 10.1 (effective
   road plane of a tyre over short obstacles: the basic curve of a rigid ring rolling
   over the road).
.. [2] J. P. Pauwelussen, Essentials of Vehicle Dynamics, 2015, chapter 3 (the enveloping
   of road unevenness by the contact patch).
"""
import ctypes
import math
from functools import lru_cache

import numpy as np

from terrain_profile import rim_native
from terrain_profile.fmi_support import load_compiled

#: Largest angle of the contact normal from the vertical [rad] (80 deg).
THETA_MAX = math.radians(80.0)
#: Rim arc between grid angles, as a fraction of the profile's knot spacing [1].
GRID_FRACTION = 0.125


def rim_angles(radius, spacing):
    """Grid of contact-normal angles for a rim of ``radius`` over knots ``spacing`` apart.

    Parameters
    ----------
    radius : float
        Rim radius R [m], > 0.
    spacing : float
        Knot spacing of the profile [m], > 0.

    Returns
    -------
    numpy.ndarray
        Angles theta [rad], uniform, symmetric about 0, odd count, covering
        [-THETA_MAX, THETA_MAX], with R dtheta <= GRID_FRACTION spacing.
    """
    per_side = max(2, math.ceil(THETA_MAX * radius / (GRID_FRACTION * spacing)))
    return np.linspace(-THETA_MAX, THETA_MAX, 2 * per_side + 1)


@lru_cache(maxsize=16)
def _rim_grid(radius, spacing):
    """(theta, its spacing, R sin theta, R cos theta) of :func:`rim_angles`, made once per
    rim and profile (read-only arrays)."""
    theta = rim_angles(radius, spacing)
    arrays = (theta, radius * np.sin(theta), radius * np.cos(theta))
    for a in arrays:
        a.flags.writeable = False
    return arrays[0], theta[1] - theta[0], arrays[1], arrays[2]


def check_radius(radius):
    """ValueError naming a rim radius [m] that is not a finite number >= 0."""
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"wheel radius {radius} m is out of range: must be >= 0")


def rim_contact(profile, x, radius):
    """Contact plane of a rigid rim of ``radius`` centred above each abscissa of ``x``.

    Parameters
    ----------
    profile : terrain_profile.profile.Profile
        Uses ``evaluate`` (heights and slopes at abscissae) and ``dx``.
    x : array_like
        Abscissae x_c of the rim centres [m].
    radius : float
        Rim radius R [m], >= 0 (0: the point query).

    Returns
    -------
    height : numpy.ndarray
        Height h_e of the contact plane at x_c [m].
    slope : numpy.ndarray
        Slope angle theta* of the contact plane [rad], in [-THETA_MAX, THETA_MAX].
    contact : numpy.ndarray
        Abscissa x* of the contact point [m].
    """
    x = np.asarray(x, dtype=float)
    check_radius(radius)
    if radius == 0.0:
        height, slope = profile.evaluate(x)
        return height, slope, x.copy()
    theta, step, r_sin, r_cos = _rim_grid(radius, profile.dx)
    reach = x[..., None] + r_sin
    rim = profile.evaluate(reach)[0] + r_cos
    best = np.clip(np.argmax(rim, axis=-1), 1, theta.size - 2)
    rows = np.indices(best.shape, sparse=True)
    lower, centre, upper = (rim[(*rows, best + k)] for k in (-1, 0, 1))
    # vertex of the parabola through the three grid values around the best one
    curvature = lower - 2.0 * centre + upper
    shift = np.where(curvature < 0.0, 0.5 * (lower - upper) / np.where(
        curvature < 0.0, curvature, -1.0), 0.0)
    angle = np.clip(theta[best] + np.clip(shift, -1.0, 1.0) * step, -THETA_MAX, THETA_MAX)
    sine = _sin(angle)
    contact = x + radius * sine
    ground = profile.evaluate(contact)[0]
    return ground - radius * sine * _tan(angle), angle, contact


# the C library's sine and tangent, elementwise (numpy's own may differ in the last bit)
_sin = np.vectorize(math.sin, otypes=[float])
_tan = np.vectorize(math.tan, otypes=[float])


class RimEnvelope:
    """The contact planes of one rim over one profile, for per-step queries.

    Parameters
    ----------
    profile : terrain_profile.profile.Profile
        The profile.
    radius : float
        Rim radius R [m], >= 0 (0: the profile point, :meth:`Profile.query`).
    native : bool or None
        Compute by the compiled twin of :func:`rim_contact` (:mod:`terrain_profile.rim_native`):
        True requires it (a ValueError names a library that cannot be loaded), False
        uses numpy, None (default) the compiled one where it is built. The results are
        the same bit for bit; :attr:`native` tells which one runs.
    """

    def __init__(self, profile, radius, native=None):
        check_radius(radius)
        self.profile = profile
        self.radius = radius
        self._native = None
        if radius > 0.0:
            function = load_compiled(rim_native.LIBRARY, "rim_contact", None, native)
            if function is not None:
                self._native = rim_native.NativeRim(function, profile, radius,
                                                    _rim_grid(radius, profile.dx), THETA_MAX)

    @property
    def native(self):
        """True when the compiled twin computes the planes."""
        return self._native is not None

    def compiled_step(self, quiet):
        """(``rim_step`` of the compiled library, its RimStep for ``len(quiet) // 2``
        queries with the reported-ends flags ``quiet``) where the compiled twin computes
        the planes, else None: the FMU's compiled step (TerrainProfile.native_step)."""
        if self._native is None:
            return None
        function = load_compiled(rim_native.LIBRARY, "rim_step", ctypes.c_int)
        return None if function is None else (function, self._native.step_context(quiet))

    def planes(self, xs):
        """(height [m], slope angle [rad]) of the contact plane under each rim centre.

        Parameters
        ----------
        xs : sequence of float
            Abscissae of the rim centres [m], finite.

        Returns
        -------
        list of tuple of (float, float)
            As :func:`rim_contact` gives them (radius 0: as :meth:`Profile.query`).
        """
        if self.radius == 0.0:
            return [self.profile.query(x)[:2] for x in xs]
        if self._native is not None:
            out = self._native.contact(xs)
            return list(zip(out[0::3], out[1::3]))
        heights, slopes, _ = rim_contact(self.profile, np.array(xs, dtype=float), self.radius)
        return list(zip(heights.tolist(), slopes.tolist()))


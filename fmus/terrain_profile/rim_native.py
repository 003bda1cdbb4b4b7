"""The compiled rim envelope (rim_envelope_core.c) and how it is found.

The build (cosim/build.py) compiles ``rim_envelope_core.c`` into ``rim_envelope_core.so``
next to this module: inside the FMU at ``resources/terrain_profile/`` (linux64), in the
source tree in place. Where the library is missing or cannot be loaded (another
platform, a source tree that was never built),
:class:`~terrain_profile.rim_envelope.RimEnvelope` computes with numpy
(:func:`~terrain_profile.rim_envelope.rim_contact`); the two agree bit for bit
(tests/test_terrain_rim_native.py), so which one ran changes the speed, never the
numbers.
"""
import ctypes
from pathlib import Path

import numpy as np

#: The compiled envelope, next to this module.
LIBRARY = Path(__file__).with_name("rim_envelope_core.so")

_DOUBLES = ctypes.POINTER(ctypes.c_double)


class Cubic(ctypes.Structure):
    """Mirror of the C struct ``Cubic`` in rim_envelope_core.c."""
    _fields_ = ([(name, ctypes.c_double)
                 for name in ("x0", "dx", "x_end", "first_height", "last_height")]
                + [("intervals", ctypes.c_long)]
                + [(name, _DOUBLES) for name in "abcd"])


class Rim(ctypes.Structure):
    """Mirror of the C struct ``Rim`` in rim_envelope_core.c."""
    _fields_ = ([(name, ctypes.c_double) for name in ("radius", "step", "theta_max")]
                + [("count", ctypes.c_long)]
                + [(name, _DOUBLES) for name in ("theta", "r_sin", "r_cos")])


class RimStep(ctypes.Structure):
    """Mirror of the C struct ``RimStep`` in rim_envelope_core.c (the context of the
    FMU's compiled step, ``rim_step``)."""
    _fields_ = [("profile", ctypes.POINTER(Cubic)), ("rim", ctypes.POINTER(Rim)),
                ("count", ctypes.c_long), ("quiet", ctypes.POINTER(ctypes.c_int))]


def _doubles(values):
    """A ctypes array holding a copy of ``values`` (float64)."""
    values = np.ascontiguousarray(values, dtype=float)
    return (ctypes.c_double * values.size)(*values.tolist())


class NativeRim:
    """The compiled envelope bound to one profile and one rim.

    Parameters
    ----------
    function : ctypes function
        ``rim_contact`` of LIBRARY (fmi_support.load_compiled), called with ctypes
        objects of its C types: (Cubic*, Rim*, double*, long, double*), returning nothing.
    profile : terrain_profile.profile.Profile
        The profile (its ``columns``, ``x0``, ``dx``, ``x_end`` and end heights).
    radius : float
        Rim radius R [m], > 0.
    grid : tuple
        (theta [rad], its spacing [rad], R sin theta [m], R cos theta [m]), the rim's
        grid (rim_envelope._rim_grid).
    theta_max : float
        Largest contact-normal angle [rad].
    """

    def __init__(self, function, profile, radius, grid, theta_max):
        theta, step, r_sin, r_cos = grid
        self._arrays = [_doubles(row) for row in profile.columns] + \
            [_doubles(a) for a in (theta, r_sin, r_cos)]
        a, b, c, d, theta_c, r_sin_c, r_cos_c = self._arrays
        self._cubic = Cubic(float(profile.x0), float(profile.dx), float(profile.x_end),
                            float(profile.heights[0]), float(profile.heights[-1]),
                            len(profile.coefficients), a, b, c, d)
        self._rim = Rim(float(radius), float(step), float(theta_max), theta.size,
                        theta_c, r_sin_c, r_cos_c)
        self._refs = (ctypes.byref(self._cubic), ctypes.byref(self._rim))
        self._function = function
        self._size = 0

    def step_context(self, quiet):
        """The RimStep of this profile and rim for ``len(quiet) // 2`` queries, with the
        reported-ends flags ``quiet`` (a ctypes int array, see rim_step); it keeps this
        object alive."""
        context = RimStep(ctypes.pointer(self._cubic), ctypes.pointer(self._rim),
                          len(quiet) // 2, quiet)
        context.owner = self
        return context

    def contact(self, xs):
        """Planes under the rim centres ``xs`` (finite floats [m]).

        Returns
        -------
        list of float
            Height [m], slope angle [rad] and contact abscissa [m] of each query in turn,
            as rim_envelope.rim_contact gives them.
        """
        if len(xs) != self._size:
            self._size = len(xs)
            self._count = ctypes.c_long(self._size)  # rim_contact's long n
            self._x = (ctypes.c_double * self._size)()
            self._out = (ctypes.c_double * (3 * self._size))()
        self._x[:] = xs
        self._function(*self._refs, self._x, self._count, self._out)
        return self._out[:]

"""The ground patch under the wheel, moved from the abscissa the terrain answered at.

The terrain reports the plane a rigid rim touches at a query abscissa (TerrainProfile's
height[i] and slope[i]: the tangent of the rim's envelope of the profile there). A host
that gets every output before it sets any input (the Jacobi exchange of libcosim, Ecos
and PyFMI's Master) passes the wheel a plane answered at the wheel's abscissa of the
step before, one step behind the wheel. WheelSoil's ``ground.from_x`` takes the plane
where it was answered (``ground.x``, the terrain's origin.x[i]) and moves along it to
the wheel (docs/architecture.md, "The hosts' exchanges").
"""
import math


def ground_at(height, slope, x_taken, x):
    """Height of the ground plane at ``x``, given at ``x_taken``.

    The plane through (x_q, h) at the slope angle theta (the terrain's contact plane,
    its normal theta from the vertical) has at x the height

        h(x) = h + tan(theta) (x - x_q)

    the line's equation. On the terrain it moves the plane, not its slope: the wheel
    centre's distance from the plane the rim touches at x is right to first order in
    x - x_q (the rim centre's height changes by tan(theta) dx, the envelope theorem),
    but the plane keeps the slope of x_q, so the lowest vane tip along the normal, which
    turns with the slope, is the step before's. On the default rough mare 35 um past x_q
    (200 m/h over 0.625 ms), 5 mm deep, the sinkage on the moved plane is within 4e-11
    to 3.6e-7 m of the one on the terrain's answer at x, against 2.8e-7 to 1.9e-6 m on
    the plane as given (tests/test_ground_patch.py). Where the rim bridges a hollow the
    envelope has a kink, and the error there is the kink's.

    Parameters
    ----------
    height : float
        Height h of the plane at ``x_taken`` [m].
    slope : float
        Its slope angle theta = atan(dh/dx), in (-pi/2, pi/2) [rad].
    x_taken : float
        The abscissa x_q the plane was given at [m].
    x : float
        The abscissa where its height is wanted [m].

    Returns
    -------
    float
        The plane's height at ``x`` [m]; ``height`` itself where x = x_taken.
    """
    return height + math.tan(slope) * (x - x_taken)

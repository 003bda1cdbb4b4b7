"""Accelerations of points fixed to the chassis: where equipment is mounted (issue 27).

The chassis is rigid: the velocity of a point P fixed to it, at (x_b, z_b) in the
chassis frame (from the chassis centre of mass, x forward, z up), is

    v_P = v_C + omega k x r,  r = R(pitch) (x_b, z_b),

in the plane: r = (x_b cos(pitch) - z_b sin(pitch), x_b sin(pitch) + z_b cos(pitch)) and
v_P = (vx - omega r_z, vz + omega r_x), pitch and omega positive nose up (counter-clockwise
with x forward and z up). A mount's acceleration over a communication step is the change
of v_P over it divided by h: the mean of its acceleration over the step, as
chassis.az is the centroid's (translation plus the pitch terms, alpha x r and
-omega^2 r, in their step means). World axes: ax forward, az up; no gravity (the
kinematic acceleration, what an accelerometer reads less the static 1.62 m/s^2).

rover_substeps.c (rover_step) computes the same numbers in the same order.
"""
import math

#: Mount points of a RoverPlanar: parameters mount[j].x, mount[j].z, outputs mount[j].ax,
#: mount[j].az, j = 1 .. MOUNTS.
MOUNTS = 4


def point_velocity(body, x_b, z_b):
    """World velocity of a point fixed to a rigid body (the equation above).

    Parameters
    ----------
    body : sequence of 6 floats
        The body's (x [m], z [m], vx [m/s], vz [m/s], angle [rad], spin [rad/s]), angle
        and spin counter-clockwise positive (pymunk's axes).
    x_b, z_b : float
        The point in the body frame [m], from the centre of mass.

    Returns
    -------
    (float, float)
        vx, vz of the point [m/s].
    """
    _, _, vx, vz, angle, spin = body
    c, s = math.cos(angle), math.sin(angle)
    rx = x_b * c - z_b * s
    rz = x_b * s + z_b * c
    return vx - spin * rz, vz + spin * rx


def mount_accelerations(before, after, h, points):
    """Step-mean world accelerations of points fixed to the chassis.

    Parameters
    ----------
    before, after : sequence of 6 floats
        The chassis body's state (point_velocity) at the start and the end of the step.
    h : float
        Communication step [s], > 0.
    points : sequence of (float, float)
        The points (x_b, z_b) in the chassis frame [m].

    Returns
    -------
    list of float
        ax, az of each point in turn [m/s^2].
    """
    out = []
    for x_b, z_b in points:
        vx0, vz0 = point_velocity(before, x_b, z_b)
        vx1, vz1 = point_velocity(after, x_b, z_b)
        out += [(vx1 - vx0) / h, (vz1 - vz0) / h]
    return out

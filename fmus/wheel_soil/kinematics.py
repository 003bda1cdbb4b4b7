"""The fade-in of the rolling resistance at low speed (the slip and the sign of the
thrust: wheel_soil.mobilisation, which the rovers share).
"""
import math


def rolling_direction(ground_speed, v_min):
    """Direction factor of the rolling resistance, clamp(v / v_min, -1, 1).

    Compaction and bulldozing resistance are the work of making a rut while the wheel
    travels; they oppose the travel and vanish at rest. Below ``v_min`` they fade in
    linearly (the same regularisation speed as the slip).

    Parameters
    ----------
    ground_speed : float
        Speed of the wheel centre along the ground tangent [m/s].
    v_min : float
        Regularisation speed [m/s], > 0.

    Returns
    -------
    factor : float
        In [-1, 1] [1].
    rate : float
        d factor / dv [s/m] (1 / v_min inside the fade, else 0).
    """
    ratio = ground_speed / v_min
    if ratio > 1.0:
        return 1.0, 0.0
    if ratio < -1.0:
        return -1.0, 0.0
    return ratio, 1.0 / v_min

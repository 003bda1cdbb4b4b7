"""Steady-state performance under a constant wheel load: the semistep walking wheel
(through the FMU's own model) against a plain rigid wheel of the same size without
vanes (Bekker sinkage and resistances, Janosi-Hanamoto thrust). Used by
``cosim.wheel_soil_plots`` and docs/wheel_soil.md.

The vaned wheel's steady state in a single-wheel rig (the wheel free to sink under its
load, means over a vane pitch) is ``cosim.single_wheel.steady_state``.
"""
from collections import namedtuple

from wheel_soil.bekker import (bulldozing_resistance, bulldozing_terms,
                               compaction_resistance, contact_length,
                               rigid_wheel_thrust_max, static_sinkage)
from wheel_soil.contact import WheelSoilModel
from wheel_soil.mobilisation import janosi_mobilisation

#: Travel speed of the steady-state evaluations: the paper's 200 m/h [m/s].
SPEED = 200.0 / 3600.0

RigidPerformance = namedtuple("RigidPerformance", (
    "sinkage", "thrust_max", "thrust", "compaction", "bulldozing", "drawbar_pull"))
RigidPerformance.__doc__ = """Plain rigid wheel at one load and slip (all in N, sinkage in m)."""


def rigid_wheel_performance(load, slip, soil, width, diameter, include_bulldozing=True):
    """Drawbar pull of a plain rigid wheel, DP = F_max J(s l / K) - Rc - Rb.

    Sinkage z0 from Bekker's formula for the load, contact length l = R arccos(1 - z0/R),
    F_max = b l c + W tan(phi), Rc and Rb from bekker (references there).

    Parameters
    ----------
    load : float
        Normal load W [N].
    slip : float
        Slip s [1], in [0, 1].
    soil : wheel_soil.soils.Soil
    width : float
        Wheel width b [m].
    diameter : float
        Wheel diameter D [m].
    include_bulldozing : bool
        Subtract Bekker's bulldozing resistance.

    Returns
    -------
    RigidPerformance
    """
    sinkage = static_sinkage(load, soil, width, diameter)
    length = contact_length(sinkage, 0.5 * diameter)[0]
    peak = rigid_wheel_thrust_max(load, soil, width, length)
    thrust = peak * janosi_mobilisation(slip * length / soil.K)[0]
    compaction = compaction_resistance(sinkage, soil, width)
    bulldozing = (bulldozing_resistance(sinkage, width, diameter, bulldozing_terms(soil))[0]
                  if include_bulldozing else 0.0)
    return RigidPerformance(sinkage, peak, thrust, compaction, bulldozing,
                            thrust - compaction - bulldozing)


def steady_model(wheel, soil, include_bulldozing=True):
    """The FMU's model without the damping term (steady state: no sinkage rate).

    Parameters
    ----------
    wheel : wheel_soil.geometry.VaneWheel
    soil : wheel_soil.soils.Soil
    include_bulldozing : bool

    Returns
    -------
    wheel_soil.contact.WheelSoilModel
    """
    return WheelSoilModel(wheel, soil, damping=0.0, v_min=0.1 * SPEED,
                          include_bulldozing=include_bulldozing)

"""Steady-state performance under a constant wheel load: the semistep walking wheel
(through the FMU's own model) against a plain rigid wheel of the same size without
vanes (Bekker sinkage and resistances, Janosi-Hanamoto thrust). Used by
``cosim.wheel_soil_plots`` and docs/wheel_soil.md.

Steady state: level ground, the wheel centre moving at constant speed v, no vertical
motion; the wheel height is set so that the normal force equals the load (the Bekker
sinkage for that load, with the damping term zero) and the spin rate so that the slip
is s = 1 - v / (r_c omega).
"""
import math
from collections import namedtuple

from wheel_soil.bekker import (bulldozing_resistance, bulldozing_terms,
                               compaction_resistance, contact_length, janosi_mobilisation,
                               rigid_wheel_thrust_max, static_sinkage)
from wheel_soil.contact import WheelSoilModel
from wheel_soil.geometry import contact_radius

#: Travel speed of the steady-state evaluations: the paper's 200 m/h [m/s].
SPEED = 200.0 / 3600.0

RigidPerformance = namedtuple("RigidPerformance", (
    "sinkage", "thrust_max", "thrust", "compaction", "bulldozing", "drawbar_pull"))
RigidPerformance.__doc__ = """Plain rigid wheel at one load and slip (all in N, sinkage in m)."""

VanedPerformance = namedtuple("VanedPerformance", (
    "sinkage", "thrust_max", "thrust", "compaction", "bulldozing", "drawbar_pull",
    "drawbar_pull_min", "drawbar_pull_max", "passive", "shear", "friction"))
VanedPerformance.__doc__ = """Vaned wheel at one load and slip, averaged over one vane
pitch of rotation angles (drawbar_pull_min/max: its range over the pitch). Forces in N,
sinkage in m."""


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


def vaned_wheel_state(model, load, slip, angle):
    """The model's forces with the wheel at rotation ``angle`` carrying ``load`` at ``slip``.

    Parameters
    ----------
    model : wheel_soil.contact.WheelSoilModel
        From :func:`steady_model`.
    load : float
        Normal load [N].
    slip : float
        Slip [1], in [0, 1).
    angle : float
        Wheel rotation angle [rad].

    Returns
    -------
    wheel_soil.contact.ContactForces
    """
    wheel = model.wheel
    sinkage = static_sinkage(load, model.soil, wheel.vane_width, wheel.diameter)
    radius = contact_radius(wheel, angle, 0.0)[0]
    omega = SPEED / (radius * (1.0 - slip))
    return model.evaluate(radius - sinkage, SPEED, 0.0, omega, angle, 0.0, 0.0)


def vaned_wheel_performance(model, load, slip, samples=64):
    """Drawbar pull of the vaned wheel at one load and slip over one vane pitch.

    Parameters
    ----------
    model : wheel_soil.contact.WheelSoilModel
        From :func:`steady_model`.
    load : float
        Normal load [N].
    slip : float
        Slip [1], in [0, 1).
    samples : int
        Rotation angles sampled evenly over one pitch [1].

    Returns
    -------
    VanedPerformance
    """
    pitch = model.wheel.pitch
    states = [vaned_wheel_state(model, load, slip, k * pitch / samples)
              for k in range(samples)]

    def mean(field):
        return math.fsum(getattr(f, field) for f in states) / samples

    pulls = [f.drawbar_pull for f in states]
    return VanedPerformance(
        states[0].sinkage,
        mean("thrust_max"),
        mean("thrust"), mean("resistance_compaction"), mean("resistance_bulldozing"),
        mean("drawbar_pull"), min(pulls), max(pulls), mean("thrust_passive"),
        mean("thrust_shear"), mean("thrust_friction"))

"""A stand-in ground for the rover_planar tests: NOT part of the product.

Each wheel rests on a linear spring-damper under its centre (the ground under wheel i
is flat at height ``heights[i]``) and, optionally, a viscous rolling contact that pushes
the contact point towards rolling without slip. Its outputs follow the interface
contract (docs/architecture.md): world-axis force, forward-rolling moment, and their
Jacobian with respect to the wheel state (kz = -dFz/dz, cz = -dFz/dvz, the traction's
slopes in vx and omega; the other entries are zero), and the wheel state they were
evaluated at.
"""
from dataclasses import dataclass

from rover_planar.RoverPlanar import LOAD_INPUTS, RoverPlanar
from rover_planar.rover_interface import LOAD_STARTS

WHEEL_IDS = (1, 2, 3)


@dataclass
class StandInGround:
    """Spring-damper ground with optional viscous traction.

    Attributes
    ----------
    stiffness : float
        Normal spring rate [N/m].
    damping : float
        Normal damping [N.s/m].
    traction : float
        Viscous traction coefficient [N.s/m]: Fx = traction (r omega - vx) at the contact
        point, so My = -r Fx about the axle.
    radius : float
        Wheel radius [m].
    unload : float
        Elastic stiffness kz_unload [N/m] above the lowest point the wheel reached, the
        stiffness below it (0: the stiffness both ways).
    mobilisation : tuple
        (T_friction [N], T_max [N], a_friction, a_rest [1]) passed in contact as the
        mobilisation's law (wheel_load.thrust_law; empty: none), with r_c the radius, a
        level ground and v_min 0.01 m/s.
    """
    stiffness: float = 1.0e5
    damping: float = 1.0e3
    traction: float = 0.0
    radius: float = 0.15
    unload: float = 0.0
    mobilisation: tuple = ()

    def wheel_inputs(self, model, heights):
        """{input name: value} of the ground forces for the model's current outputs."""
        values = {}
        for i, ground in zip(WHEEL_IDS, heights):
            z, vx, vz, omega = (model[f"wheel[{i}].{k}"] for k in ("z", "vx", "vz", "omega"))
            penetration = ground + self.radius - z
            fz = self.stiffness * penetration - self.damping * vz if penetration > 0 else 0.0
            contact = fz > 0.0
            fz = fz if contact else 0.0
            fx = self.traction * (self.radius * omega - vx) if contact else 0.0
            c, r = (self.traction, self.radius) if contact else (0.0, 0.0)
            load = {key: LOAD_STARTS.get(key, 0.0) for key, *_ in LOAD_INPUTS}
            load.update({"Fx": fx, "Fz": fz, "My": -self.radius * fx,
                         "kz": self.stiffness if contact else 0.0,
                         "cz": self.damping if contact else 0.0,
                         "dFx_dvx": -c, "dFx_domega": c * r,
                         "dMy_dvx": c * r, "dMy_domega": -c * r * r,
                         "z0": z, "vx0": vx, "vz0": vz, "omega0": omega,
                         "kz_unload": self.unload if contact else 0.0,
                         "kz_yield": self.stiffness if contact else 0.0})
            if contact and self.mobilisation:
                load.update(zip(("T_friction", "T_max", "a_friction", "a_rest"),
                                self.mobilisation))
                load["r_c"] = self.radius
            values.update({f"wheel[{i}].{key}": value for key, value in load.items()})
        return values


def make_rover(name="rover", **parameters):
    """An initialized in-process RoverPlanar with the given parameter values; its wheels
    start touching the stand-in ground (initial.z = the wheel radius, 0.15 m, unless
    given: the stand-in is a stiff spring at the surface, not the soil the default
    set-down depth is for)."""
    model = RoverPlanar(instance_name=name)
    parameters = {"initial.z": 0.15, **parameters}
    for key, value in parameters.items():
        model[key] = value
    model.exit_initialization_mode()
    return model


def drive(model, ground, t_end, h=0.01, heights=lambda t: (0.0, 0.0, 0.0),
          speed=lambda t: 0.0, record=("chassis.vx",), t_start=0.0, steps=None):
    """Couple ``model`` to ``ground`` (Gauss-Seidel, as the master does) up to t_end,
    in steps of ``h``, or in the sequence of step sizes ``steps`` (then t_end is not
    used: time is their running sum from t_start).

    Returns {name: list of values after each step} for the names in ``record`` plus
    "time" and the ground loads "wheel[i].Fz" applied in each step.
    """
    history = {name: [] for name in ("time",) + tuple(record)}
    history.update({f"wheel[{i}].Fz": [] for i in WHEEL_IDS})
    if steps is None:
        count = int(round((t_end - t_start) / h))
        sizes = [h] * count
        times = [t_start + k * h for k in range(count)]
    else:
        sizes = list(steps)
        times = [t_start + sum(sizes[:k]) for k in range(len(sizes))]
    for t, h in zip(times, sizes):
        inputs = ground.wheel_inputs(model, heights(t))
        inputs["speed_command"] = speed(t)
        for key, value in inputs.items():
            model[key] = value
        assert model.do_step(t, h), model._failure
        history["time"].append(t + h)
        for i in WHEEL_IDS:
            history[f"wheel[{i}].Fz"].append(inputs[f"wheel[{i}].Fz"])
        for name in record:
            history[name].append(model[name])
    return history

"""The rovers' shared FMU interface: the wheel-load inputs of one wheel (the contract of
docs/architecture.md), the wheel-state outputs, the geometry, mass and control
parameters with their defaults and ranges, the mapping of a parameter table to the
fields of the model's dataclasses, and the FMU class both rovers' FMUs derive from
(RoverSlave: the step's checks, the blow-up, the state, the compiled step). One file
(fmus/common/rover_interface.py), in rover_planar and rover_spatial through symlinks, so
that the two rovers' FMUs read the same contract; each readme documents the values.
"""
from operator import itemgetter

from .fmi_support import DiscardStep, LunarSlave, NativeStep


#: The wheel-load inputs of one wheel, in the order of PlanarRover.advance's loads:
#: (name, unit, description); the load, its Jacobian and the wheel state they were
#: evaluated at.
LOAD_INPUTS = (
    ("Fx", "N", "soil force x on wheel {i}"),
    ("Fz", "N", "soil force z on wheel {i}"),
    ("My", "N.m", "soil moment on wheel {i}, positive forward rolling"),
    ("kz", "N/m", "normal stiffness -dFz/dz of the soil force on wheel {i} (any sign)"),
    ("cz", "N.s/m", "normal damping -dFz/dvz of the soil force on wheel {i} (any sign)"),
    ("dFx_dz", "N/m", "dFx/dz of the soil force on wheel {i}"),
    ("dFx_dvx", "N.s/m", "dFx/dvx of the soil force on wheel {i}"),
    ("dFx_dvz", "N.s/m", "dFx/dvz of the soil force on wheel {i}"),
    ("dFx_domega", "N.s/rad", "dFx/domega of the soil force on wheel {i}"),
    ("dFz_dvx", "N.s/m", "dFz/dvx of the soil force on wheel {i}"),
    ("dFz_domega", "N.s/rad", "dFz/domega of the soil force on wheel {i}"),
    ("dMy_dz", "N", "dMy/dz of the soil moment on wheel {i}"),
    ("dMy_dvx", "N.s", "dMy/dvx of the soil moment on wheel {i}"),
    ("dMy_dvz", "N.s", "dMy/dvz of the soil moment on wheel {i}"),
    ("dMy_domega", "N.m.s/rad", "dMy/domega of the soil moment on wheel {i}"),
    # the expansion point: connect from the WheelSoil outputs origin.* (docs/architecture.md)
    ("z0", "m", "centre height of wheel {i} the load and its Jacobian were evaluated at"),
    ("vx0", "m/s", "centre velocity x of wheel {i} the load was evaluated at"),
    ("vz0", "m/s", "centre velocity z of wheel {i} the load was evaluated at"),
    ("omega0", "rad/s", "spin rate of wheel {i} the load was evaluated at"),
    # the soil's two-slope law: connect from the WheelSoil outputs unload.stiffness,
    # yield.stiffness and yield.dz
    ("kz_unload", "N/m", "elastic stiffness -dFz/dz of the soil under wheel {i}: unloading "
                         "and reloading above the depth it has been pressed to (0: kz both "
                         "ways)"),
    ("kz_yield", "N/m", "plastic stiffness -dFz/dz of the soil under wheel {i} beyond that "
                        "depth"),
    ("yield_dz", "m", "change of the height of wheel {i} from z0 that reaches that depth "
                      "(<= 0; 0: pressing plastically at z0)"),
    # the mobilisation's law: connect from the WheelSoil outputs thrust_max.friction,
    # thrust_max.total, mobilisation.friction_gain, mobilisation.rest_gain,
    # contact_radius, origin.slope and mobilisation.v_min (wheel_load; 0 and 0: the expansion
    # alone)
    ("T_friction", "N", "interface friction part of the maximum thrust of wheel {i} at z0"),
    ("T_max", "N", "maximum thrust of wheel {i} at z0"),
    ("a_friction", "1", "gain l / K_i of the slip over which T_friction mobilises, wheel {i}"),
    ("a_rest", "1", "gain l / K of the slip over which T_max - T_friction mobilises, "
                    "wheel {i}"),
    ("r_c", "m", "rolling contact radius of wheel {i} at z0"),
    ("slope0", "rad", "ground slope under wheel {i} the load was evaluated at"),
    ("v_min", "m/s", "slip regularisation speed of the soil model of wheel {i} (>= 0; 0 "
                     "only unconnected)"),
    # below a wheel that has lifted off: connect from the WheelSoil output floor.dz
    ("floor_dz", "m", "change of the height of wheel {i} from z0 that brings it down to "
                      "the rebounded floor of the soil, where the two-slope law begins "
                      "(<= 0; 0: loaded at z0, or no law)"),
)
#: Start values of the load inputs that do not start at 0: the expansion point's height
#: is the wheels' start height with the default initial.z; the slip regularisation speed
#: WheelSoil's default slip_v_min.
LOAD_STARTS = {"z0": 0.146, "v_min": 0.01}
#: Lower bounds of the load inputs that have one: the slip regularisation speed is not
#: negative (WheelSoil's slip_v_min is > 0; 0 only where unconnected, as a host that
#: starts its connectors at 0.0 passes it with T_friction = T_max = 0: no law).
LOAD_MINIMA = {"v_min": 0.0}
#: Upper bounds of the load inputs that have one: the height changes of the soil's law are
#: downward (WheelSoil's yield.dz and floor.dz are <= 0); a positive one would put the
#: frontier or the floor above the wheel.
LOAD_MAXIMA = {"yield_dz": 0.0, "floor_dz": 0.0}

#: Default speed command: 200 m/h (the paper's straight-driving speed) [m/s].
SPEED_200_M_PER_H = 200.0 / 3600.0
#: Longest communication step [s] a doStep accepts: beyond it the step would only run
#: the internal integrator for minutes (h / step.internal internal steps) towards a result
#: the held soil-load expansion cannot make right (coupled runs use 5 to 20 ms).
MAX_COMMUNICATION_STEP = 1.0
WHEEL_OUTPUTS = (("x", "m", "wheel centre x"), ("z", "m", "wheel centre z"),
                 ("vx", "m/s", "wheel centre velocity x"),
                 ("vz", "m/s", "wheel centre velocity z"),
                 ("omega", "rad/s", "wheel spin rate, positive forward rolling"),
                 ("angle", "rad", "wheel rotation angle, positive forward rolling"))

# (name, default, unit, description, min, max); readme.md documents each one.
GEOMETRY = (
    ("wheels.radius", 0.15, "m", "wheel radius (300 mm wheel)", 0.05, 1.0),
    ("rocker.front", 0.50, "m", "horizontal distance rocker pivot -> front axle", 0.01, 3.0),
    ("rocker.rear", 0.25, "m", "horizontal distance rocker pivot -> bogie pivot", 0.01, 3.0),
    ("rocker.pivot_height", 0.25, "m", "rocker pivot height above the axle line", 0.01, 3.0),
    ("bogie.front", 0.25, "m", "horizontal distance bogie pivot -> middle axle", 0.01, 3.0),
    ("bogie.rear", 0.25, "m", "horizontal distance bogie pivot -> rear axle", 0.01, 3.0),
    ("bogie.pivot_height", 0.15, "m", "bogie pivot height above the axle line", 0.01, 3.0),
)
MASSES = (
    ("side.mass", 60.0, "kg", "mass carried by this side: half of the 120 kg rover", 1.0, 1e4),
    ("wheels.mass", 2.0, "kg", "mass of one wheel with its drive at the axle", 0.01, 100.0),
    ("wheels.inertia", 0.02, "kg.m2", "spin inertia of one wheel", 1e-5, 10.0),
    ("rocker.mass", 3.0, "kg", "rocker mass (two uniform bars)", 0.01, 100.0),
    ("bogie.mass", 2.0, "kg", "bogie mass (two uniform bars)", 0.01, 100.0),
    ("chassis.length", 1.0, "m", "chassis box length (pitch inertia)", 0.01, 10.0),
    ("chassis.height", 0.4, "m", "chassis box height (pitch inertia)", 0.01, 10.0),
    ("chassis.cg_x", 0.0, "m", "chassis centre of mass ahead of the rocker pivot", -2.0, 2.0),
    ("chassis.cg_height", 0.10, "m", "chassis centre of mass above the rocker pivot", -2.0, 3.0),
)
CONTROL = (
    ("motors.kp", 50.0, "N.m.s/rad", "speed controller proportional gain", 0.0, 1e5),
    ("motors.ki", 250.0, "N.m/rad", "speed controller integral gain", 0.0, 1e6),
    ("motors.torque_max", 10.0, "N.m", "drive torque limit of each motor", 1e-3, 1e4),
    ("speed_control.kp", 0.2, "1",
     "vehicle speed loop proportional gain (rim speed per speed error)", 0.0, 100.0),
    ("speed_control.ki", 0.5, "1/s", "vehicle speed loop integral gain", 0.0, 1000.0),
    ("speed_control.slip_max", 0.5, "1",
     "largest slip the vehicle speed loop may command (anti-windup bound)", 0.0, 0.95),
    ("differential.ratio", 1.0, "1",
     "chassis pitch / rocker world angle: 1 both sides alike, 0.5 other side level", 0.5, 1.0),
    ("gravity", 1.62, "m/s2", "gravitational acceleration (Moon)", 0.01, 30.0),
    ("step.internal", 2e-3, "s", "largest internal integration step (shortened when the "
     "wheel loads' stability bound requires it)", 1e-5, 0.1),
    ("initial.x", 0.0, "m", "rear wheel centre x at t = 0", -1e5, 1e5),
    ("initial.z", 0.146, "m", "height of the three wheel centres at t = 0 (default: the "
                                "300 mm wheels set down 4 mm deep, about the steady "
                                "sinkage of the most loaded one on lrv_medium)", -1e4, 1e4),
)


def table_fields(slave, table):
    """{field name: value} of a parameter table read from the FMU ``slave``: `a.b_c` is
    field `a_b_c`, and the parameters shared by the wheels, `wheels.b`, are the fields
    `wheel_b` (linkage.Linkage, multibody.MassModel)."""
    return {name.replace("wheels.", "wheel_").replace(".", "_"): slave[name]
            for name, *_ in table}


class RoverSlave(LunarSlave):
    """What the rover FMUs share: ``self.rover`` (the multibody model: advance,
    get_state, set_state, compiled_step, pull_compiled, push_compiled) stepped with the
    wheel loads, a blow-up that ends the instance, its state and its compiled step.
    Subclasses set ``self.rover`` and :attr:`blow_up_error` (the model's blow-up
    exception), and register their wheels' variables with :meth:`register_wheels`."""

    blow_up_error = ArithmeticError

    def register_wheels(self, wheel_ids, load_inputs, wheel_outputs):
        """The FMU variables of the drive and the wheels: the input speed_command; per
        wheel i of ``wheel_ids`` the load inputs ``wheel[i].<key>`` of ``load_inputs``
        ((key, unit, description with {i}), LOAD_INPUTS' form); then the outputs, per
        wheel its terrain query ``query[i].x``, its state ``wheel[i].<key>`` of
        ``wheel_outputs`` (WHEEL_OUTPUTS' form) and its motor's ``motor[i].torque``; and
        per wheel one C-level getter of its load inputs (read every step)."""
        self.input("speed_command", SPEED_200_M_PER_H, unit="m/s", min=-1.0, max=1.0,
                   description="commanded forward speed (default 200 m/h)")
        for i in wheel_ids:
            for key, unit, text in load_inputs:
                self.input(f"wheel[{i}].{key}", LOAD_STARTS.get(key, 0.0), unit=unit,
                           description=text.format(i=i), min=LOAD_MINIMA.get(key),
                           max=LOAD_MAXIMA.get(key))
        for i in wheel_ids:
            self.output(f"query[{i}].x", unit="m",
                        description=f"terrain query abscissa of wheel {i}: its centre x")
        for i in wheel_ids:
            for key, unit, text in wheel_outputs:
                self.output(f"wheel[{i}].{key}", unit=unit, description=f"{text} (wheel {i})")
        for i in wheel_ids:
            self.output(f"motor[{i}].torque", unit="N.m",
                        description=f"drive torque on wheel {i}, mean over the last step")
        self._load_getters = [itemgetter(*(f"wheel[{i}].{key}" for key, *_ in load_inputs))
                              for i in wheel_ids]

    def advance_rover(self, t, h):
        """The rover's step from ``t`` over ``h`` [s] with the loads of the inputs; its
        step summary. ValueError for a step longer than MAX_COMMUNICATION_STEP or after
        a blow-up; a blow-up is DiscardStep (fmi2Discard) and every later step an
        error."""
        if h > MAX_COMMUNICATION_STEP:
            raise ValueError(f"communication step size {h:g} s is out of range: at most "
                             f"{MAX_COMMUNICATION_STEP:g} s (the soil loads are expanded "
                             "about the start of a step; coupled runs use 5 to 20 ms, "
                             "docs/architecture.md)")
        if self._blow_up is not None:
            raise ValueError(f"the model state is invalid since the blow-up at "
                             f"{self._blow_up}; the instance cannot be stepped again")
        values = self._values
        loads = [get(values) for get in self._load_getters]
        try:
            return self.rover.advance(h, loads, values["speed_command"])
        except self.blow_up_error as exc:
            self._blow_up = f"t = {t + h:.6g} s ({exc})"
            raise DiscardStep(f"blow-up in the step of {h:.6g} s from t = {t:.10g} s: {exc}; "
                              "outputs keep the values of the last valid step") from None

    def rover_native_step(self, inputs, outputs):
        """The rover's compiled step (its compiled_step) as the FMU's: ``inputs`` (the
        variables the C step reads, in order) to ``outputs`` (those it writes); the
        state's parts the C step holds go back and forth with pull_compiled and
        push_compiled. None where it does not compile."""
        compiled = self.rover.compiled_step(MAX_COMMUNICATION_STEP)
        if compiled is None:
            return None
        function, context = compiled
        written = [(len(inputs) + k, name) for k, name in enumerate(outputs)]
        rover = self.rover
        return NativeStep(function, context, inputs, len(outputs), written,
                          pull=lambda: rover.pull_compiled(context),
                          push=lambda: rover.push_compiled(context))

    def native_ready(self):
        """Not after a blow-up: every step is then an error, from Python."""
        return self._blow_up is None

    def get_state(self):
        return {"rover": self.rover.get_state(), "blow_up": self._blow_up}

    def set_state(self, state):
        self.rover.set_state(state["rover"])
        self._blow_up = state["blow_up"]

"""WheelSoil FMU: soil force and moment on one semistep walking wheel.

The parameters build a :class:`wheel_soil.contact.WheelSoilModel` once, in
exitInitializationMode; every step evaluates it for the wheel state and the ground patch
at the communication point and the model's state, the slip the soil was worked at
(``slip_sinkage.slip``) and the soil's memory (the wheel's own recent pressing and the
trace of the wheel ahead, read at ``wheel.x``; wheel_soil.soil_memory), which then
advances over the step. See readme.md for the variables, soil sets, equations and
sources.
"""
import math
from operator import itemgetter

from pythonfmu import Fmi2Slave  # noqa: F401  (pythonfmu looks for this import)

from wheel_soil.contact import SinkageOutOfRange, WheelSoilModel
from wheel_soil.fmi_support import DiscardStep, LunarSlave, NativeStep
from wheel_soil.geometry import GEOMETRY, PARAMETER_NAMES, VaneWheel
from wheel_soil.ground_patch import ground_at
from wheel_soil.interaction import DING_2011, FITTED_LUG_RATIO, FITTED_SLIP, Interaction
from wheel_soil.interaction import PARAMETER_NAMES as INTERACTION_NAMES
from wheel_soil.lateral import OUTPUTS as LATERAL_NAMES, lateral_force
from wheel_soil.soil_memory import DEFAULT as DEFAULT_RELOADING, K0_RANGE, Reloading, Trace
from wheel_soil.soil_memory import PARAMETER_NAMES as RELOADING_NAMES
from wheel_soil.soils import SOIL_FIELDS, SOIL_SETS, SOIL_UNITS, Soil, soil_by_code

#: (min, max) of the geometry parameters: the closure of their valid ranges
#: (geometry.check_wheel, which rejects the open ends and the coupled limits).
HALF_PI = 0.5 * math.pi
GEOMETRY_BOUNDS = {"diameter": (0.0, None), "width": (0.0, None), "vane_width": (0.0, None),
                   "vane_height": (0.0, None), "vane_count": (0, None), "vane_rows": (1, None),
                   "vane_angle": (-HALF_PI, HALF_PI), "vane_thickness": (0.0, None),
                   "vane_sweep": (0.0, HALF_PI), "row_phase": (None, None)}
#: Upper bounds of the soil parameters (all have the lower bound 0; soils.check_soil).
SOIL_MAX = {"n": 3.0, "phi": HALF_PI, "delta": HALF_PI}

SOIL_DESCRIPTIONS = {
    "n": "Bekker sinkage exponent, in (0, 3)",
    "kc": "Bekker cohesive modulus kc [N/m^(n+1); the unit shown is that for n = 1]",
    "kphi": "Bekker frictional modulus kphi [N/m^(n+2); the unit shown is that for n = 1]",
    "c": "soil cohesion",
    "phi": "angle of internal friction, in (0, pi/2)",
    "K": "Janosi-Hanamoto shear deformation modulus",
    "gamma": "unit weight of the soil under lunar gravity",
    "delta": "friction angle between soil and vane face, in [0, soil.phi]",
    "mu_m": "friction coefficient between soil and vane bottom (paper section 2.3.2)",
}

#: The slip-sinkage and interface-shear parameters (wheel_soil.interaction): unit,
#: (min, max), description; start values: the fit on Ding et al. 2011.
INTERACTION = {
    "n0_shift": ("1", (None, None), "shift dn0 of the Bekker exponent at zero slip: "
                 "n_s = soil.n + n0_shift + (n1 + n1_lug min(vane.height/R, "
                 f"{FITTED_LUG_RATIO:.3g})) slip_sinkage.slip "
                 "(Ding et al. 2011; start: fitted on their single-wheel tests)"),
    "n1": ("1", (None, None), "growth of the sinkage exponent with |slip|, smooth rim "
           "(start: fitted on Ding et al. 2011)"),
    "n1_lug": ("1", (None, None), "further growth per unit vane height ratio vane.height/R "
               "(start: fitted on Ding et al. 2011)"),
    "interface_K": ("m", (0.0, None), "shear displacement modulus of the wheel-soil "
                    "interface, over which the vane-bottom friction soil.mu_m N mobilises "
                    "(> 0; start: fitted on Ding et al. 2011; soil.K: the former model)"),
}

#: The start values of the soil.* parameters: the lrv_medium set.
DEFAULT_SOIL = SOIL_SETS["lrv_medium"]

INPUTS = (
    ("wheel.x", 0.0, "m", "wheel centre x (the ground patch is taken at this abscissa)"),
    ("wheel.z", 0.15, "m", "wheel centre height (start: vane tip touching level ground)"),
    ("wheel.vx", 0.0, "m/s", "wheel centre velocity x"),
    ("wheel.vz", 0.0, "m/s", "wheel centre velocity z"),
    ("wheel.omega", 0.0, "rad/s", "spin rate, positive forward rolling"),
    ("wheel.angle", 0.0, "rad", "rotation angle, positive forward rolling"),
    ("ground.height", 0.0, "m", "ground height at the wheel's query abscissa"),
    ("ground.slope", 0.0, "rad", "ground slope angle atan(dh/dx) there, in (-pi/2, pi/2)"),
)
#: The abscissa the ground plane was given at (with ground.from_x 1; ground_patch).
GROUND_X = ("ground.x", 0.0, "m", "abscissa ground.height and ground.slope were taken at "
            "(the terrain's origin.x[i]); used with ground.from_x = 1")
#: The inputs that enter the forces, in the argument order of WheelSoilModel.evaluate.
MODEL_INPUTS = tuple(name for name, *_ in INPUTS if name != "wheel.x")
#: What the wheel ahead left under its bottom (its track.* outputs): written into this
#: wheel's trace in each step (soil_memory.Trace), read where this wheel rolls.
LEAD = (
    ("lead.x", 0.0, "m", "x of the wheel ahead (its track.x; unconnected: no wheel ahead)"),
    ("lead.sinkage", 0.0, "m", "largest depth below the virgin surface the soil under the "
                               "wheel ahead has carried (its track.sinkage)"),
    ("lead.pressure", 0.0, "Pa", "pressure that pressed it (its track.pressure)"),
)
#: The wheel ahead's sample before the first step: none (x NaN: the first step's
#: sample starts the trace; a host may pass no values before it).
NO_LEAD = (math.nan, 0.0, 0.0)
#: The wheel's lateral velocity (the spatial rover; wheel_soil.lateral): 0 in the plane.
LATERAL_INPUT = ("wheel.vy", 0.0, "m/s", "wheel centre velocity along the wheel's axle, "
                 "positive to its left (0: planar rover)")
#: The lateral force and its Jacobian (wheel_soil.lateral.lateral_force): name, unit,
#: description.
LATERAL = tuple(zip(LATERAL_NAMES, ("N", "N/m", "N.s/m", "N.s/m", "N.s/m"), (
    "lateral soil force on the wheel centre along its axle, positive to its left "
    "(lateral shear of the patch, Ishigami et al. 2007)",
    "dFy/dz at the communication point", "dFy/dvx at the communication point",
    "dFy/dvz at the communication point", "dFy/dvy at the communication point")))
#: The lateral expansion point: wheel.vy as the lateral outputs were evaluated at.
LATERAL_ORIGIN = "origin.vy"
#: The inputs of the compiled step (wheel_soil_core.c, wheel_soil_step), in order.
STEP_INPUTS = (MODEL_INPUTS + ("wheel.x",) + tuple(name for name, *_ in LEAD)
               + (LATERAL_INPUT[0], GROUND_X[0]))
#: The expansion point of the load's linearization: the wheel state the outputs were
#: evaluated at, given back with them so that the rover expands about it whatever the
#: engine's order (docs/architecture.md); (output, input it echoes, unit, description).
ORIGIN = tuple((f"origin.{key}", f"wheel.{key}", unit,
                f"wheel.{key} the forces and their Jacobian were evaluated at")
               for key, unit in (("z", "m"), ("vx", "m/s"), ("vz", "m/s"), ("omega", "rad/s")))
#: The ground slope the outputs were evaluated at (ground.slope), given back with them for
#: the rover's slip (its slope0; wheel_load.linearized_wheel_load).
SLOPE_ORIGIN = ("origin.slope", "ground.slope", "rad",
                "ground.slope the forces and their Jacobian were evaluated at")
#: The slip regularisation speed slip_v_min as an output, for the rover's slip (its v_min).
V_MIN = "mobilisation.v_min"

#: The output of the model's state s_f, written after each step.
SINKAGE_SLIP = "slip_sinkage.slip"

#: Outputs and the ContactForces fields they come from (the same order).
OUTPUTS = (
    ("force.x", "force_x", "N", "soil force on the wheel centre, world x"),
    ("force.z", "force_z", "N", "soil force on the wheel centre, world z"),
    ("torque", "torque", "N.m",
     "soil moment on the wheel about its axle, positive forward rolling"),
    ("stiffness", "stiffness", "N/m", "-dFz/dz at the communication point"),
    ("damping", "damping", "N.s/m", "-dFz/dvz at the communication point"),
    ("dFx_dz", "dfx_dz", "N/m", "dFx/dz at the communication point"),
    ("dFx_dvx", "dfx_dvx", "N.s/m", "dFx/dvx at the communication point"),
    ("dFx_dvz", "dfx_dvz", "N.s/m", "dFx/dvz at the communication point"),
    ("dFx_domega", "dfx_domega", "N.s/rad", "dFx/domega at the communication point"),
    ("dFz_dvx", "dfz_dvx", "N.s/m", "dFz/dvx at the communication point"),
    ("dFz_domega", "dfz_domega", "N.s/rad", "dFz/domega at the communication point"),
    ("dMy_dz", "dmy_dz", "N", "dMy/dz at the communication point"),
    ("dMy_dvx", "dmy_dvx", "N.s", "dMy/dvx at the communication point"),
    ("dMy_dvz", "dmy_dvz", "N.s", "dMy/dvz at the communication point"),
    ("dMy_domega", "dmy_domega", "N.m.s/rad", "dMy/domega at the communication point"),
    ("sinkage", "sinkage", "m",
     "depth of the lowest vane tip below the ground along its normal (negative: clearance)"),
    ("slip", "slip", "1", "longitudinal slip s = 1 - v/(r omega) (braking: r omega/v - 1)"),
    ("normal_force", "normal_force", "N", "soil reaction along the ground normal"),
    ("thrust", "thrust", "N", "mobilised vane thrust along the ground tangent"),
    ("thrust_max.passive", "thrust_passive", "N",
     "horizontal passive earth pressure part of the vane mechanism"),
    ("thrust_max.shear", "thrust_shear", "N", "side and bottom shear part of the maximum thrust"),
    ("thrust_max.friction", "thrust_friction", "N", "bottom friction part of the vane mechanism"),
    ("thrust_max.total", "thrust_max", "N",
     "maximum thrust: shear + min(passive + friction, normal_force tan(soil.phi))"),
    ("resistance.compaction", "resistance_compaction", "N",
     "Bekker compaction resistance (positive against forward travel)"),
    ("resistance.bulldozing", "resistance_bulldozing", "N",
     "Bekker bulldozing resistance (positive against forward travel)"),
    ("drawbar_pull", "drawbar_pull", "N", "thrust minus resistance, along the ground tangent"),
    ("contact_radius", "contact_radius", "m",
     "rolling contact radius at the current rotation angle"),
    ("track.sinkage", "memory_depth", "m",
     "largest depth below the virgin surface the soil under the wheel's bottom has "
     "carried, this wheel included: what it leaves for the wheel behind (its lead.sinkage)"),
    ("track.pressure", "memory_pressure", "Pa",
     "pressure that pressed it (the wheel behind's lead.pressure)"),
    ("rut.floor", "rut_floor", "m",
     "depth of the rebounded floor of the rut the wheels ahead left here (0: virgin soil)"),
    ("unload.stiffness", "unload_stiffness", "N/m",
     "-dFz/dz of the soil's elastic unloading and reloading about this point (the rover's "
     "kz_unload; 0: stiffness both ways)"),
    ("yield.stiffness", "yield_stiffness", "N/m",
     "-dFz/dz of the soil's plastic (Bekker) loading beyond the depth it remembers (the "
     "rover's kz_yield)"),
    ("yield.dz", "yield_offset", "m",
     "change of wheel.z that presses the soil to the depth it remembers (<= 0; 0: the "
     "wheel presses plastically; the rover's yield_dz)"),
    ("mobilisation.friction_gain", "friction_gain", "1",
     "a_F = l / interface_K: the gain of the slip over which thrust_max.friction mobilises "
     "(the rover's a_friction; 0 without load)"),
    ("mobilisation.rest_gain", "rest_gain", "1",
     "a_R = l / soil.K: the gain of the slip over which the rest of thrust_max.total "
     "mobilises (the rover's a_rest; 0 without load)"),
    ("floor.dz", "floor_offset", "m",
     "change of wheel.z that brings the wheel down to the rebounded floor of the soil it "
     "remembers, where the soil begins to carry it (< 0 where the wheel is above it, "
     "without load: unload.* and yield.* are then the law below; 0 elsewhere; the "
     "rover's floor_dz)"),
)
#: Upper bounds of the outputs that have one: the height changes of the soil's law are
#: downward (ContactForces.yield_offset and floor_offset; the rovers' yield_dz and
#: floor_dz have the same bound).
OUTPUT_MAXIMA = {"yield.dz": 0.0, "floor.dz": 0.0}
#: The partial derivatives among the outputs: {output: {wheel state: (sign, output that
#: is sign x d output / d wheel.<state>)}} (stiffness is -dFz/dz, damping -dFz/dvz).
JACOBIAN = {"force.x": {"z": (1.0, "dFx_dz"), "vx": (1.0, "dFx_dvx"), "vz": (1.0, "dFx_dvz"),
                        "omega": (1.0, "dFx_domega")},
            "force.z": {"z": (-1.0, "stiffness"), "vx": (1.0, "dFz_dvx"),
                        "vz": (-1.0, "damping"), "omega": (1.0, "dFz_domega")},
            "torque": {"z": (1.0, "dMy_dz"), "vx": (1.0, "dMy_dvx"), "vz": (1.0, "dMy_dvz"),
                       "omega": (1.0, "dMy_domega")},
            "force.y": {"z": (1.0, "dFy_dz"), "vx": (1.0, "dFy_dvx"), "vz": (1.0, "dFy_dvz"),
                        "vy": (1.0, "dFy_dvy")}}
#: The trace of the wheels ahead read where the wheel rolls (after the step).
RUT = (("rut.sinkage", "m", "largest depth below the virgin surface the wheels ahead "
                            "pressed the soil to where this wheel rolls (0: virgin soil)"),
       ("rut.pressure", "Pa", "pressure that pressed it"))


class WheelSoil(LunarSlave):
    description = ("Wheel-soil force element of the semistep walking wheel: Coulomb vane "
                   "thrust, Bekker sinkage and resistances, Janosi slip, a soil that "
                   "remembers (one wheel)")
    can_handle_state = True  # the model is rebuilt from the parameters

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        codes = ", ".join(f"{i} {name}" for i, name in enumerate(SOIL_SETS))
        self.parameter("soil.set", 0, kind=int, min=0, max=len(SOIL_SETS) - 1,
                       description=f"named soil set: {codes}; a soil.* parameter set to a "
                                   "value other than its start value overrides the set")
        for field, start, unit, description in GEOMETRY:
            kind = int if isinstance(start, int) else float
            lo, hi = GEOMETRY_BOUNDS[field]
            self.parameter(PARAMETER_NAMES[field], start, unit=unit, description=description,
                           kind=kind, min=lo, max=hi)
        for field in SOIL_FIELDS:
            self.parameter(f"soil.{field}", getattr(DEFAULT_SOIL, field),
                           unit=SOIL_UNITS[field], min=0.0, max=SOIL_MAX.get(field),
                           description=f"{SOIL_DESCRIPTIONS[field]} (start: lrv_medium)")
        for field, (unit, (lo, hi), description) in INTERACTION.items():
            self.parameter(INTERACTION_NAMES[field], getattr(DING_2011, field), unit=unit,
                           min=lo, max=hi, description=description)
        self.parameter("slip_sinkage.initial", 0.0, unit="1", min=0.0, max=FITTED_SLIP,
                       description="start value of the state slip_sinkage.slip: the slip "
                                   "the soil under the wheel was worked at (0: at no slip)")
        self.parameter("memory.enabled", 1, kind=int, min=0, max=1,
                       description="1 (default): the soil remembers (soil_memory: elastic "
                                   "unloading and reloading below the largest depth and "
                                   "pressure a place has carried, the rut of the wheels "
                                   "ahead); 0: the former model, virgin soil and unloading "
                                   "along the loading curve")
        self.parameter(RELOADING_NAMES["k0"], DEFAULT_RELOADING.k0, unit="Pa/m", min=0.0,
                       description="reloading modulus k0 of k_u = k0 + Au z_u (Wong); our "
                                   "choice, SCM's elastic stiffness in Chrono's lunar rover "
                                   f"demonstrations; the sources span {K0_RANGE[0]:g} to "
                                   f"{K0_RANGE[1]:g} Pa/m (> 0)")
        self.parameter(RELOADING_NAMES["Au"], DEFAULT_RELOADING.Au, unit="Pa/m2", min=0.0,
                       description="growth Au of the reloading modulus with the depth "
                                   "pressed before (Wong; 0: constant, as SCM)")
        self.parameter("track.spacing", 0.002, unit="m", min=0.0,
                       description="node spacing of the trace of the wheel ahead (> 0)")
        self.parameter("track.window", 4.0, unit="m", min=0.0,
                       description="length of the trace held: the wheel ahead may be at "
                                   "most this far ahead (>= 2 track.spacing; a lost trace "
                                   "is logged)")
        self.parameter("contact.damping", 5.0, unit="s/m", min=0.0,
                       description="Hunt-Crossley coefficient: normal force = Bekker force "
                                   "times (1 + contact.damping * sinkage rate)")
        self.parameter("bulldozing.enabled", 0, kind=int, min=0, max=1,
                       description="1: Bekker bulldozing resistance included; 0 (default): "
                                   "left out, as Apostolopoulos (2001) does for "
                                   "sinkage/diameter < 0.06 (readme: 'Bulldozing')")
        self.parameter("slip_v_min", 0.01, unit="m/s", min=0.0,
                       description="speed below which slip and rolling resistance are "
                                   "regularised (> 0)")
        self.parameter("ground.from_x", 0, kind=int, min=0, max=1,
                       description="1: ground.height and ground.slope are the plane the "
                                   "terrain gave at ground.x, taken along its slope to "
                                   "wheel.x (a host that gets the terrain's outputs before "
                                   "it sets its inputs passes the plane of the step "
                                   "before); 0 (default): they were taken at wheel.x, "
                                   "ground.x is not used")
        for name, start, unit, description in INPUTS + LEAD + (LATERAL_INPUT, GROUND_X):
            self.input(name, start, unit=unit, description=description)
        ground = MODEL_INPUTS + ("wheel.x", GROUND_X[0])
        for name, _, unit, description in OUTPUTS:
            self.output(name, unit=unit, description=description,
                        max=OUTPUT_MAXIMA.get(name), depends=ground)
        for name, unit, description in LATERAL:
            self.output(name, unit=unit, description=description,
                        depends=ground + (LATERAL_INPUT[0],))
        self.output(LATERAL_ORIGIN, unit="m/s", depends=(LATERAL_INPUT[0],),
                    description="wheel.vy the lateral force and its Jacobian were "
                                "evaluated at (the spatial rover's vy0)")
        for name, source, unit, description in ORIGIN + (SLOPE_ORIGIN,):
            self.output(name, unit=unit, description=description, depends=(source,))
        self.output(V_MIN, unit="m/s", depends=(),
                    description="slip_v_min, for the rover's slip law (its v_min)")
        self.output(SINKAGE_SLIP, unit="1", description=(
            "the state s_f: the slip the soil under the wheel was worked at, which sets the "
            f"slip-sinkage exponent; relaxes towards min(|slip|, {FITTED_SLIP:g}) over a "
            "contact length of "
            "rim travel (after the step)"))
        for name, unit, description in RUT:
            self.output(name, unit=unit, description=description + " (after the step)",
                        depends=("wheel.x",))
        self.output("track.x", unit="m", description="wheel.x, where track.* were left (the "
                                                     "wheel behind's lead.x)",
                    depends=("wheel.x",))
        #: The state s_f (interaction.relaxed_slip).
        self.sinkage_slip = 0.0
        #: The own memory (soil_memory.own_memory): depth [m], travel since [m].
        self.own = (0.0, 0.0)
        #: The wheel ahead's last sample (lead.x, lead.sinkage, lead.pressure).
        self.lead = NO_LEAD
        #: The trace of the wheel ahead (soil_memory.Trace; None: memory off).
        self.trace = None
        self._trace_lost = False  # a lost trace has been logged
        #: The WheelSoilModel built from the parameters (in exitInitializationMode).
        self.contact_model = None
        self._stepped = False  # a step has been taken since the initialization
        self._output_names = tuple(name for name, *_ in OUTPUTS)
        self._origin_names = tuple(name for name, *_ in ORIGIN)
        # per step: the model inputs in one C-level read, and the outputs then the
        # origin.* echo of the first four of them written in one update
        self._read_state = itemgetter(*MODEL_INPUTS)
        self._read_lead = itemgetter(*(name for name, *_ in LEAD))
        self._written = self._output_names + self._origin_names

    def soil(self):
        """The soil of the parameters: the selected set, with every soil.* parameter that
        differs from its start value replacing the set's value.

        Returns
        -------
        name : str
            Name of the selected set.
        soil : wheel_soil.soils.Soil
        """
        name, base = soil_by_code(self["soil.set"])
        values = {}
        for field in SOIL_FIELDS:
            value = self[f"soil.{field}"]
            values[field] = value if value != getattr(DEFAULT_SOIL, field) else getattr(base, field)
        return name, Soil(**values)

    def build(self):
        wheel = VaneWheel(**{field: self[name] for field, name in PARAMETER_NAMES.items()})
        interaction = Interaction(**{field: self[name]
                                     for field, name in INTERACTION_NAMES.items()})
        reloading = None
        if self["memory.enabled"] == 1:
            reloading = Reloading(**{field: self[name]
                                     for field, name in RELOADING_NAMES.items()})
        self.contact_model = WheelSoilModel(wheel, self.soil()[1], self["contact.damping"],
                                            self["slip_v_min"], self["bulldozing.enabled"] == 1,
                                            interaction=interaction, reloading=reloading)
        self.trace = (None if reloading is None
                      else Trace(self["track.spacing"], self["track.window"]))

    def setup(self):
        self.build()
        self._values[V_MIN] = self["slip_v_min"]
        self._stepped = False
        self.sinkage_slip = self["slip_sinkage.initial"]
        self._values[SINKAGE_SLIP] = self.sinkage_slip
        self.own = (0.0, 0.0)
        self.lead = NO_LEAD
        self._trace_lost = False
        try:
            self._update()
        except SinkageOutOfRange as exc:
            raise ValueError(f"initial wheel state is outside the model: {exc}") from None
        if self.trace is not None and self["track.sinkage"] > 0.0:
            # the wheel set down where it starts has pressed the soil there: the first
            # step, whatever inputs a host passes to it, starts from that memory
            self.own = (self["track.sinkage"], 0.0)
            self._update()

    def step(self, t, h):
        try:
            self._update(h)
        except SinkageOutOfRange as exc:
            if self._stepped or any(self._values[n] != 0.0 for n in self._inputs):
                raise DiscardStep(str(exc)) from None
            # The first step, every input 0.0: the inputs of a host that passes no values
            # before the first step (fmpy.ssp.simulate_ssp starts every connector at 0.0,
            # the wheel centre at the ground). It gets the outputs of the initial state,
            # which origin.* names, so the load it passes on is still true.
            self.warn(f"first step with every input 0.0, the wheel outside the model ({exc}): "
                      "a host that passed no values before the first step; the outputs "
                      "stay those of the initial state (origin.* = "
                      f"{[self[n] for n in self._origin_names]}), the next step evaluates "
                      "the inputs it gets")
        self._stepped = True

    def native_step(self):
        """The compiled evaluation as the step (WheelSoilModel.compiled_step): the
        results into the outputs, the first four inputs into origin.* and wheel.x into
        track.x, the state (s_f, the own memory, the wheel ahead's last sample, held in
        the compiled context, pulled and pushed; the trace shared) into its outputs, as
        _update."""
        compiled = self.contact_model.compiled_step(self.trace)
        if compiled is None:
            return None
        function, core = compiled
        core.ground_from_x = self["ground.from_x"]
        first = len(STEP_INPUTS)
        results = len(self._output_names)
        written = ([(first + k, name) for k, name in enumerate(self._output_names)]
                   + [(first + results, SINKAGE_SLIP)]
                   + [(first + results + 3 + k, name) for k, (name, *_) in enumerate(RUT)]
                   + [(first + results + 5 + k, name) for k, name in enumerate(LATERAL_NAMES)]
                   + list(enumerate(self._origin_names))
                   + [(STEP_INPUTS.index("wheel.x"), "track.x"),
                      (STEP_INPUTS.index(SLOPE_ORIGIN[1]), SLOPE_ORIGIN[0]),
                      (STEP_INPUTS.index(LATERAL_INPUT[0]), LATERAL_ORIGIN)])

        def pull():
            self.sinkage_slip = core.sinkage_slip
            self.own = (core.own_depth, core.own_travel)
            self.lead = (core.lead_x, core.lead_depth, core.lead_pressure)

        def push():
            core.sinkage_slip = self.sinkage_slip
            core.own_depth, core.own_travel = self.own
            core.lead_x, core.lead_depth, core.lead_pressure = self.lead

        return NativeStep(function, core, STEP_INPUTS, results + 5 + len(LATERAL_NAMES),
                          written, pull=pull, push=push)

    def native_ready(self):
        """After the first step: the first one may need the all-zero-inputs rule."""
        return self._stepped

    def get_state(self):
        return {"stepped": self._stepped, "sinkage_slip": self.sinkage_slip,
                "own": self.own, "lead": self.lead, "trace_lost": self._trace_lost,
                "trace": None if self.trace is None else self.trace.state()}

    def set_state(self, state):
        self._stepped = state["stepped"]
        self.sinkage_slip = state["sinkage_slip"]
        self.own = tuple(state["own"])
        self.lead = tuple(state["lead"])
        self._trace_lost = state["trace_lost"]
        if self.trace is not None:
            self.trace.restore(state["trace"])

    def partials(self):
        """The force's Jacobian the model outputs (stiffness, damping, dFx_dz, ...): the
        partial derivatives of force.x, force.z and torque with respect to wheel.z,
        wheel.vx, wheel.vz and wheel.omega at the communication point, for
        fmi2GetDirectionalDerivative (the others are differences of the feedthrough:
        LunarSlave.directional_derivative)."""
        v = self._values
        return {(output, f"wheel.{key}"): sign * v[name]
                for output, row in JACOBIAN.items() for key, (sign, name) in row.items()}

    def feedthrough(self):
        try:
            self._update()
        except SinkageOutOfRange as exc:
            raise ValueError(f"the inputs set are outside the model: {exc}") from None

    def _rut(self, x):
        """The trace of the wheel ahead at x: (depth [m], pressure [Pa]); (0, 0) with the
        memory off. A trace lost there (the wheel ahead more than track.window ahead) is
        logged once and read as virgin soil."""
        trace = self.trace
        if trace is None:
            return 0.0, 0.0
        if trace.lost(x):
            if not self._trace_lost:
                self._trace_lost = True
                message = (f"the trace of the wheel ahead at wheel.x = {x:g} m is lost: it "
                           f"is more than track.window = {self['track.window']:g} m ahead; "
                           "its rut is read as virgin soil where lost (set track.window "
                           "longer than the distance between the wheels)")
                if self._initializing:  # the trace holds the set-down alone: an
                    self.log(message)   # iterating host's guess (PyFMI's Master solves its
                else:                   # loop here, and fails on a get's warning): fmi2OK
                    self.warn(message)
            return 0.0, 0.0
        return trace.read(x)

    def _update(self, h=None):
        """The outputs at the inputs and the state; with a step ``h`` [s], the state
        first advances over it (WheelSoilModel.advance, from the results at the inputs
        and the state before) and the wheel ahead's move since its last sample is
        written into the trace, so that the outputs after a step are those of the
        inputs, the state and the trace then (the order of wheel_soil_step)."""
        values = self._values
        state = self._read_state(values)
        slope = state[6]
        if not abs(slope) < HALF_PI:
            raise ValueError(f"input 'ground.slope' = {slope:g} rad is out of range: "
                             "must be in (-pi/2, pi/2)")
        x = values["wheel.x"]
        if self["ground.from_x"]:
            state = state[:5] + (ground_at(state[5], slope, values[GROUND_X[0]], x), slope)
        rut = self._rut(x)
        model = self.contact_model
        full = state + (self.sinkage_slip,) + rut + self.own
        results = model.values(full)
        if h is not None:
            advanced = model.advance(full, results, h)
            if self.trace is not None:
                lead = self._read_lead(values)
                self.trace.write(self.lead[0], lead[0], self.lead[1], lead[1],
                                 self.lead[2], lead[2])
                self.lead = lead
                rut = self._rut(x)
            self.sinkage_slip = values[SINKAGE_SLIP] = advanced[0]
            self.own = advanced[1:]
            results = model.values(state + (advanced[0],) + rut + self.own)
        for (name, *_), value in zip(RUT, rut):
            values[name] = value
        values["track.x"] = x
        values.update(zip(self._written, results + state[:4]))
        values.update(zip(LATERAL_NAMES, self._lateral(state, results)))
        values[LATERAL_ORIGIN] = values[LATERAL_INPUT[0]]
        values[SLOPE_ORIGIN[0]] = slope

    def _lateral(self, state, results):
        """The lateral force and its Jacobian at the inputs (wheel_soil.lateral), from
        the contact's results (ContactForces: sinkage, normal force, stiffness)."""
        model = self.contact_model
        slope = state[6]
        return lateral_force(self._values[LATERAL_INPUT[0]],
                             state[1] * math.cos(slope) + state[2] * math.sin(slope), slope,
                             results[17], results[15], results[3], model.soil.c,
                             math.tan(model.soil.phi), model.wheel.width, model.wheel.radius,
                             model.soil.K, model.v_min)

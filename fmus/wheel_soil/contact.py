"""The wheel-soil force element, evaluated once per communication step (plain floats).

Given the wheel state and the local ground patch (height and slope at the wheel's
abscissa, a plane through that point), :meth:`WheelSoilModel.evaluate` returns the soil
force on the wheel centre in world axes, the soil moment about the axle, the breakdown,
and the linearization for the linearly-implicit coupling (docs/architecture.md): the
Jacobian of (Fx, Fz, My) with respect to the wheel state (z, vx, vz, omega), its Fz row
as stiffness = -dFz/dz and damping = -dFz/dvz, differentiated analytically along the
same chain (tests compare it with finite differences).

Chain of one evaluation (readme.md, "Equations", gives sources):

1. Ground axes: tangent t = (cos s, sin s), normal n = (-sin s, cos s). Clearance of
   the wheel centre d = (z - h) cos s; normal and tangential centre speeds.
2. Contact radius r_c(angle) (geometry.engagement); sinkage z_s = r_c - d, the depth
   of the lowest vane tip below the surface along n; z_s <= 0: no contact.
3. Normal force: Bekker rigid-wheel load at sinkage z_s over the vane width b0 and the
   tip diameter D with the slip-sinkage exponent n_s(s_f) (interaction.sinkage_exponent;
   s_f, the slip the soil was worked at, is the model's state: WheelSoilModel.advance),
   times the Hunt-Crossley factor (1 + c_d dz_s/dt), never negative;
   dz_s/dt = -v_n + omega dr_c/dangle includes the vane strikes.
4. Maximum thrust (vane_thrust): shear + min(passive + friction, N tan phi), the rim
   load's surcharge on each vane's wedge from the strip of the loaded arc behind it
   (geometry.engagement, the load counted once), the soil's shear capacity along the
   tips the bound (vane_thrust.vane_mechanism_limit); slip s with the contact
   radius as rolling radius; mobilised thrust = sign(r omega - v) [F_m J(|s| l / K_i)
   + (F_max - F_m) J(|s| l / K)], the interface friction F_m = mu_m N over the
   interface's displacement modulus K_i, the rest over the soil's K (interaction).
5. Resistances: Bekker compaction (with n_s) and bulldozing at z_s over b0, opposing the
   travel (kinematics.rolling_direction). Drawbar pull DP = thrust - resistances.
6. Force on the wheel = DP t + N n; moment about the axle = -thrust r_c (the thrust
   acts at the contact radius; the normal pressures that make up N and the
   resistances are radial, so their line of action passes through the axle).
"""
import ctypes
import math
from collections import namedtuple

from wheel_soil import soil_native
from wheel_soil.fmi_support import load_compiled
from wheel_soil.bekker import (bulldozing_resistance, bulldozing_terms, contact_length,
                               normal_force, pressure_modulus)
from wheel_soil.coulomb import along_ground_factor, passive_coefficient
from wheel_soil.geometry import check_wheel, engagement, tread
from wheel_soil.interaction import (DING_2011, FITTED_SLIP, check_interaction,
                                    relaxed_slip, sinkage_exponent, slip_growth)
from wheel_soil.kinematics import rolling_direction
from wheel_soil.mobilisation import janosi_mobilisation, slip, thrust_sign
from wheel_soil.soil_memory import (DEFAULT as DEFAULT_RELOADING, check_reloading,
                                    own_memory, reloaded_load, remaining_compaction,
                                    rut_floor)
from wheel_soil.soils import check_soil
from wheel_soil.vane_thrust import (friction_thrust, passive_thrust, shear_thrust,
                                    surcharge_pressure, vane_mechanism_limit,
                                    wedge_ratio)

ContactForces = namedtuple("ContactForces", (
    "force_x", "force_z", "torque", "stiffness", "damping",
    "dfx_dz", "dfx_dvx", "dfx_dvz", "dfx_domega", "dfz_dvx", "dfz_domega",
    "dmy_dz", "dmy_dvx", "dmy_dvz", "dmy_domega", "sinkage", "slip",
    "normal_force", "thrust", "thrust_passive", "thrust_shear", "thrust_friction",
    "thrust_max", "resistance_compaction", "resistance_bulldozing", "drawbar_pull", "contact_radius",
    "memory_depth", "memory_pressure", "rut_floor", "unload_stiffness", "yield_stiffness",
    "yield_offset", "friction_gain", "rest_gain", "floor_offset"))
ContactForces.__doc__ = """Soil forces on the wheel, their linearization and breakdown.

force_x, force_z : soil force on the wheel centre, world axes [N]
torque : soil moment about the axle, positive forward rolling [N.m]
stiffness : -dFz/dz, wheel height z [N/m]
damping : -dFz/dvz [N.s/m]
dfx_dz, dfx_dvx, dfx_dvz, dfx_domega : dFx/dz [N/m], dFx/dvx, dFx/dvz [N.s/m],
    dFx/domega [N.s/rad]
dfz_dvx, dfz_domega : dFz/dvx [N.s/m], dFz/domega [N.s/rad]
dmy_dz, dmy_dvx, dmy_dvz, dmy_domega : dMy/dz [N], dMy/dvx, dMy/dvz [N.s],
    dMy/domega [N.m.s/rad]
sinkage : depth of the lowest vane tip below the ground along its normal [m];
    negative: clearance between that tip and the ground
slip : longitudinal slip [1] (mobilisation.slip)
normal_force : soil reaction along the ground normal [N]
thrust : mobilised vane thrust along the ground tangent [N]
thrust_passive, thrust_shear, thrust_friction : parts of the vane mechanism [N]
thrust_max : maximum (non-slip) thrust, shear + min(passive + friction, N tan phi) [N]
resistance_compaction, resistance_bulldozing : applied resistances, positive when they
    oppose forward travel [N]
drawbar_pull : thrust - resistances, along the ground tangent [N]
contact_radius : rolling contact radius r_c(angle) [m]
memory_depth, memory_pressure : the largest depth of the tip circle below the virgin
    surface [m] and the pressure [Pa] the soil under the wheel's bottom has carried, this
    contact included (what the wheel leaves: soil_memory)
rut_floor : the rebounded floor of the rut the wheels ahead left there [m]
    (soil_memory.rut_floor; 0: virgin soil)
unload_stiffness, yield_stiffness, yield_offset : the soil's two-slope law about the
    evaluation point, for the rover inside the step (rover_planar.wheel_load): the
    elastic slope -dFz/dz of unloading and reloading [N/m], the plastic (Bekker) slope
    beyond the depth the soil remembers [N/m], and the wheel height change that reaches
    that depth [m] (<= 0; 0 where the wheel presses plastically), each slope times the
    damping factor and turned into world z; all 0 without the memory (the rover then
    uses stiffness both ways) and without load, except above the rebounded floor of
    the soil remembered (below)
friction_gain, rest_gain : the gains a_F = l / K_i and a_R = l / K of the contact length
    l over which thrust_friction and the rest of thrust_max mobilise with the slip
    (mobilisation.mobilised_thrust), for the rover inside the step (wheel_load); 0
    without load
floor_offset : the wheel height change that brings the tip circle down to the
    rebounded floor of the soil remembered, where the soil begins to carry the wheel
    [m] (< 0 where the wheel is above that floor and so without load, which the two-slope
    law above then continues from: the reloading line the wheel meets when it comes
    down, docs/architecture.md "The soil's law below a wheel that has lifted"; 0
    elsewhere)
"""


#: Force, moment and linearization (the first 15 fields) of a wheel without contact.
NO_LOAD = (0.0,) * 15
#: The breakdown from normal_force to drawbar_pull (9 fields) without contact.
NO_BREAKDOWN = (0.0,) * 9
#: Number of results (the fields of ContactForces).
RESULTS = len(ContactForces._fields)
#: The arguments of WheelSoilModel.evaluate, in order: the wheel state, the ground
#: patch, the slip-sinkage state s_f, the trace of the wheels ahead where the wheel rolls
#: (rut depth [m] and pressure [Pa]) and the own memory (depth [m], travel since [m]).
STATE = ("z", "vx", "vz", "omega", "angle", "ground_height", "slope", "sinkage_slip",
         "rut_depth", "rut_pressure", "own_depth", "own_travel")


class SinkageOutOfRange(ArithmeticError):
    """The wheel centre is at or below the ground surface: outside the model."""


class WheelSoilModel:
    """Scalar wheel-soil model of the semistep walking wheel.

    Parameters
    ----------
    wheel : wheel_soil.geometry.VaneWheel
    soil : wheel_soil.soils.Soil
    damping : float
        Hunt-Crossley damping coefficient c_d of the normal force [s/m], >= 0: the
        normal force is the Bekker force times (1 + c_d dz/dt).
    v_min : float
        Slip regularisation speed [m/s], > 0 (mobilisation.slip).
    include_bulldozing : bool
        Include Bekker's bulldozing resistance (default False; readme.md, "Bulldozing":
        Apostolopoulos (2001) neglects it for sinkage/diameter below 0.06, and this
        wheel runs at about 0.03 on lunar soil, where the formula would exceed the vane
        thrust).
    interaction : wheel_soil.interaction.Interaction
        The slip-sinkage and interface-shear parameters (default: the fit on Ding et
        al. 2011, interaction.DING_2011; interaction.before(soil) gives the model
        without them).
    reloading : wheel_soil.soil_memory.Reloading or None
        The soil's memory: elastic unloading and reloading below the largest depth and
        pressure a place has carried (soil_memory; default soil_memory.DEFAULT). None:
        the former model, virgin soil under every wheel and unloading along the loading
        curve (the memory arguments of :meth:`evaluate` are then not used).
    native : bool or None
        Evaluate by the compiled twin of :meth:`evaluate` (:mod:`wheel_soil.soil_native`):
        True requires it (ValueError where it cannot be loaded), False evaluates in
        Python, None (default) uses the compiled one where it can be loaded. The results
        are the same bit for bit; :attr:`native` tells which one runs.

    Raises
    ------
    ValueError
        A geometry or soil value, or their combination, is out of range (the message
        names the value).
    """

    def __init__(self, wheel, soil, damping, v_min, include_bulldozing=False, native=None,
                 interaction=DING_2011, reloading=DEFAULT_RELOADING):
        self.wheel = check_wheel(wheel)
        self.soil = check_soil(soil)
        self.interaction = check_interaction(interaction, soil.n, wheel.lug_ratio)
        self.reloading = None if reloading is None else check_reloading(reloading)
        if not (math.isfinite(damping) and damping >= 0.0):
            raise ValueError(f"contact.damping = {damping:g} s/m is out of range: must be >= 0")
        if not (math.isfinite(v_min) and v_min > 0.0):
            raise ValueError(f"slip_v_min = {v_min:g} m/s is out of range: must be > 0")
        self.damping = damping
        self.v_min = v_min
        self.kp = passive_coefficient(soil.phi, soil.delta, wheel.vane_angle)
        self.along_ground = along_ground_factor(wheel.vane_angle, soil.delta)
        self.bulldozing = bulldozing_terms(soil) if include_bulldozing else None
        # plain-float copies for the per-step code
        self._layout = (wheel.radius, wheel.rim_radius, wheel.pitch, tread(wheel),
                        wheel.vane_width, wheel.vane_rows, wedge_ratio(soil.phi))
        self._cohesive_passive = 2.0 * soil.c * math.sqrt(self.kp)  # d(P/w)/dH, cohesion
        self._tan_phi = math.tan(soil.phi)  # d(capacity)/dN
        # the sinkage exponent n_s = base + growth s_f (interaction)
        self._exponent_base = soil.n + interaction.n0_shift
        self._exponent_growth = slip_growth(interaction, wheel.lug_ratio)
        self._modulus = pressure_modulus(soil, wheel.vane_width)  # kc + b0 kphi
        function = load_compiled(soil_native.LIBRARY, "wheel_soil_evaluate", ctypes.c_int,
                                 native)
        self._native = None
        if function is not None:
            constants = dict(zip(("radius", "rim_radius", "pitch", "elements",
                                  "vane_width", "vane_rows", "wedge_ratio"), self._layout))
            constants.update(damping=damping, v_min=v_min, kp=self.kp,
                             along_ground=self.along_ground,
                             cohesive_passive=self._cohesive_passive,
                             capacity_ratio=self._tan_phi,
                             exponent_base=self._exponent_base,
                             exponent_growth=self._exponent_growth,
                             interface_K=interaction.interface_K, sinkage_slip=0.0,
                             slip_max=FITTED_SLIP, memory=reloading is not None,
                             k0=0.0 if reloading is None else reloading.k0,
                             Au=0.0 if reloading is None else reloading.Au,
                             own_depth=0.0, own_travel=0.0, lead_x=0.0, lead_depth=0.0,
                             lead_pressure=0.0, spacing=0.0,
                             width=wheel.width, ground_from_x=0.0,
                             **{f: getattr(soil, f) for f in ("kc", "kphi", "c", "K", "gamma",
                                                              "mu_m")})
            self._native = soil_native.NativeEvaluation(function, constants, self.bulldozing)

    @property
    def native(self):
        """True when the compiled twin evaluates (:meth:`evaluate` hands over to it)."""
        return self._native is not None

    def compiled_step(self, trace=None):
        """(``wheel_soil_step`` of the compiled library, the Core it takes) where the
        compiled twin evaluates, else None: :meth:`values` and :meth:`advance` without
        the Python, and the trace of the wheel ahead read and written, the FMU's
        compiled step (WheelSoil.native_step).

        Parameters
        ----------
        trace : wheel_soil.soil_memory.Trace or None
            The trace the step reads and writes; required with the memory on (None:
            no compiled step).
        """
        if self._native is None or (self.reloading is not None and trace is None):
            return None
        function = load_compiled(soil_native.LIBRARY, "wheel_soil_step", ctypes.c_int)
        if function is None:
            return None
        if trace is not None:
            self._native.attach_trace(trace)
        return function, self._native.core

    def values(self, state):
        """:meth:`evaluate` for ``state`` = (z, vx, vz, omega, angle, ground_height,
        slope, sinkage_slip, rut_depth, rut_pressure, own_depth, own_travel) (STATE), as
        a tuple of the RESULTS values in the order of ContactForces' fields (the FMU's
        per-step call: where the compiled twin, wheel_soil_core.c, runs, no named tuple
        is built).

        Raises
        ------
        SinkageOutOfRange
            As :meth:`evaluate`.
        """
        if self._native is None:
            return self.evaluate(*state)
        status, out = self._native.evaluate(state)
        if status:
            raise SinkageOutOfRange(
                f"sinkage {out[15]:g} m reaches the wheel radius {self._layout[0]:g} m "
                f"(wheel.z = {state[0]:g} m, ground.height = {state[5]:g} m)")
        return out

    def advance(self, state, values, h):
        """The model's state after a step of ``h`` at ``state`` with the results
        ``values`` (:meth:`values`).

        * s_f: interaction.relaxed_slip over the rim's travel max(|r_c omega|, |v_t|) h
          and the contact length at the sinkage; unchanged without load (normal_force
          0: no contact, above the rut floor, or lifting off), where the soil under the
          wheel is not worked.
        * The own memory (soil_memory.own_memory): where the wheel pressed beyond what
          the soil under it remembered (memory_depth = the tip circle's depth, in
          contact), that depth and the travel |v_t| h since; else the travel grows by
          |v_t| h.

        Parameters
        ----------
        state : tuple
            As :meth:`values` (STATE).
        values : tuple
            The RESULTS results at ``state``.
        h : float
            Step [s], >= 0.

        Returns
        -------
        tuple
            (s_f [1], own_depth [m], own_travel [m]).
        """
        sinkage = values[15]
        slope = state[6]
        v_tangent = state[1] * math.cos(slope) + state[2] * math.sin(slope)
        travel = abs(v_tangent) * h
        if sinkage > 0.0 and values[27] == sinkage + (self._layout[0] - values[26]):
            own = (values[27], travel)  # the tip circle's depth, the memory's measure
        else:
            own = (state[10], state[11] + travel)
        if values[17] <= 0.0:  # no load: the soil under the wheel is not worked
            return (state[7],) + own
        rolling = values[26] * state[3]
        rim = (abs(rolling) if abs(rolling) > abs(v_tangent) else abs(v_tangent)) * h
        return (relaxed_slip(state[7], values[16], rim,
                             contact_length(sinkage, self._layout[0])[0]),) + own

    def _approach(self, at_depth, remembered, depth, circle, floor, exponent, rate, cos_s):
        """The two-slope law below a wheel above the rebounded floor of the soil it
        remembers, where it has no load (the fields unload_stiffness ... floor_offset of
        ContactForces): the reloading line it meets when it comes down, from the floor
        (soil_memory.reloaded_load: slope N_u / (z_u - z_r)), the plastic Bekker slope
        beyond the depth remembered, the height changes that reach that depth and the
        floor, as :meth:`evaluate` gives them where the wheel is loaded on that line
        (times the damping factor 1 + c_d dz_s/dt at this point, turned into world z; the
        drawbar pull's share is 0 without load).

        Parameters
        ----------
        at_depth : float
            N_u, Bekker's load at the depth remembered, the vane ripple as now [N].
        remembered : float
            The lowest tip's sinkage with the tip circle at that depth [m], > 0.
        depth, circle, floor : float
            z_u, the tip circle's depth now and z_r (< z_u), below the virgin surface [m];
            circle <= floor.
        exponent : float
            n_s [1].
        rate : float
            dz_s/dt = omega dr_c/dangle - v_n [m/s].
        cos_s : float
            cos of the ground slope [1].

        Returns
        -------
        tuple
            (unload [N/m], yielding [N/m], reach [m], 0.0, 0.0, floor_offset [m]): the
            fields unload_stiffness, yield_stiffness, yield_offset, friction_gain,
            rest_gain and floor_offset; all 0 where the damping factor is not positive
            (the wheel lifts faster than 1 / c_d).
        """
        factor = 1.0 + self.damping * rate
        if not factor > 0.0:
            return (0.0,) * 6
        unload = at_depth / (depth - floor) * factor
        yielding = (exponent + 0.5) * at_depth / remembered * factor
        return (cos_s * (cos_s * unload), cos_s * (cos_s * yielding),
                -(depth - circle) / cos_s, 0.0, 0.0, -(floor - circle) / cos_s)

    def evaluate(self, z, vx, vz, omega, angle, ground_height, slope, sinkage_slip=0.0,
                 rut_depth=0.0, rut_pressure=0.0, own_depth=0.0, own_travel=0.0):
        """Soil force on the wheel for one wheel state and ground patch.

        The linearization differentiates every step of the chain (module docstring):
        first in ground axes, with respect to the sinkage z_s, the normal speed
        v_n = vz cos s - vx sin s (through the damping factor, hence N, the surcharge
        and the friction), the tangential speed v_t = vx cos s + vz sin s (through the
        slip, hence the mobilisation, and through the fade-in of the resistances) and the
        spin
        rate omega (through the slip, r_c omega being the rolling speed, and through the
        vane-strike term omega dr_c/dangle of the damping factor); then by the chain
        rule in world axes
        (dz_s/dz = -cos s): the Jacobian of (Fx, Fz, My) with respect to
        (z, vx, vz, omega), whose Fz row is given as stiffness = -dFz/dz and
        damping = -dFz/dvz. The wheel angle, the contact radius, the ground and the
        soil's memory are held fixed.

        Parameters
        ----------
        z : float
            Height of the wheel centre [m].
        vx, vz : float
            Velocity of the wheel centre, world axes [m/s].
        omega : float
            Spin rate, positive forward rolling [rad/s].
        angle : float
            Rotation angle, positive forward rolling [rad].
        ground_height : float
            Ground height at the wheel's abscissa [m].
        slope : float
            Ground slope angle atan(dh/dx) there [rad], in (-pi/2, pi/2).
        sinkage_slip : float
            s_f, the slip the soil under the wheel was worked at [1], in [0, 1] (the
            model's state, :meth:`advance`; 0: soil worked at no slip; at steady state
            min(|slip|, interaction.FITTED_SLIP)).
        rut_depth, rut_pressure : float
            The largest depth of the tip circle below the virgin surface [m] and the
            pressure [Pa] the wheels ahead left where the wheel rolls
            (soil_memory.Trace; 0: virgin soil).
        own_depth, own_travel : float
            The deepest the wheel's tip circle pressed since it reached fresh soil [m]
            and its travel since [m] (the model's state, :meth:`advance`;
            soil_memory.own_memory).

        Returns
        -------
        ContactForces

        Raises
        ------
        SinkageOutOfRange
            The sinkage reaches the wheel radius.
        """
        if self._native is not None:
            return ContactForces._make(
                self.values((z, vx, vz, omega, angle, ground_height, slope,
                             sinkage_slip, rut_depth, rut_pressure, own_depth, own_travel)))
        soil = self.soil
        radius, rim_radius, pitch, elements, b0, rows, wedge = self._layout
        cos_s, sin_s = math.cos(slope), math.sin(slope)
        clearance = (z - ground_height) * cos_s
        v_normal = vz * cos_s - vx * sin_s
        v_tangent = vx * cos_s + vz * sin_s
        (contact, contact_rate, sum_h, sum_h2, max_h, sum_hq,
         dsum_h, dsum_h2, dmax_h, dsum_hq) = engagement(angle, slope, clearance, radius,
                                                        rim_radius, pitch, elements,
                                                        wedge)
        rolling = contact * omega
        s, ds_dvt, ds_drolling = slip(rolling, v_tangent, self.v_min)
        sinkage = contact - clearance
        # the depth of the tip circle: the measure of the soil's memory (the rut its tips
        # cut; the vane ripple of the lowest tip is the rim's shape, not a rise)
        circle = sinkage + (radius - contact)
        # the slip-sinkage exponent of the state s_f (held in the linearization)
        exponent = sinkage_exponent(self._exponent_base, self._exponent_growth,
                                    sinkage_slip)
        # what the soil under the bottom remembers: the deeper of the trace of the
        # wheels ahead and the wheel's own pressing (soil_memory)
        reloading = self.reloading
        if reloading is None:
            rut_depth = depth = pressure = floor = 0.0
        else:
            own = own_memory(own_depth, own_travel, radius)
            if own > rut_depth:
                # its pressure: Bekker's at the lowest tip's depth then, the ripple as now
                tip = own - (radius - contact)
                depth = own
                pressure = self._modulus / b0 * (tip if tip > 0.0 else 0.0) ** exponent
            else:
                depth, pressure = rut_depth, rut_pressure
            floor = rut_floor(rut_depth, rut_pressure, reloading)
        if sinkage <= 0.0:
            return ContactForces(*NO_LOAD, sinkage, s, *NO_BREAKDOWN, contact, depth,
                                 pressure, floor, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if sinkage >= radius:
            raise SinkageOutOfRange(
                f"sinkage {sinkage:g} m reaches the wheel radius {radius:g} m "
                f"(wheel.z = {z:g} m, ground.height = {ground_height:g} m)")
        diameter = 2.0 * radius
        # Partial derivatives are taken in the ground axes first, with respect to the
        # sinkage z_s (suffix _dz), the normal speed v_n (_dvn), the tangential speed v_t
        # (_dvt) and the spin rate omega (_dw), then turned into world axes at the end.
        # normal force: the static load, Bekker's at the slip-sinkage exponent where the
        # tip circle presses beyond the depth the soil remembers (plastic), else on the
        # reloading line below it (soil_memory), times the damping factor; with it the
        # two-slope law about this point (dN/dz elastic and plastic, the sinkage change
        # to the depth remembered)
        unload = yielding = reach = 0.0
        if circle >= depth:
            static = normal_force(sinkage, soil, b0, diameter, exponent)
            dstatic_dz = (exponent + 0.5) * static / sinkage   # power law z^(n_s + 1/2)
            depth, pressure = circle, self._modulus / b0 * sinkage ** exponent
            if reloading is not None:
                unload = static / (circle - rut_floor(circle, pressure, reloading))
                yielding = dstatic_dz
        else:
            # the Bekker load at the depth remembered, the vane ripple as it is now
            remembered = sinkage + (depth - circle)
            at_depth = normal_force(remembered, soil, b0, diameter, exponent)
            reload_floor = rut_floor(depth, pressure, reloading)
            static, dstatic_dz = reloaded_load(circle, depth, reload_floor, at_depth)
            if static == 0.0:  # above the rebounded floor: no load, and the law below
                return ContactForces(*NO_LOAD, sinkage, s, *NO_BREAKDOWN, contact, depth,
                                     pressure, floor, *self._approach(
                                         at_depth, remembered, depth, circle, reload_floor,
                                         exponent, contact_rate * omega - v_normal, cos_s))
            unload = dstatic_dz
            yielding = (exponent + 0.5) * at_depth / remembered
            reach = depth - circle
        factor = 1.0 + self.damping * (contact_rate * omega - v_normal)
        if factor > 0.0:
            normal = static * factor
            dn_dz = dstatic_dz * factor
            dn_dvn = -self.damping * static
            dn_dw = self.damping * static * contact_rate
            unload *= factor
            yielding *= factor
            reach = -reach / cos_s
        else:
            normal = dn_dz = dn_dvn = dn_dw = unload = yielding = reach = 0.0
        length, dl_dz = contact_length(sinkage, radius)
        # maximum thrust and its parts
        surcharge = surcharge_pressure(normal, b0, length)
        dq_dz = (dn_dz / b0 - surcharge * dl_dz) / length
        kp, along = self.kp, self.along_ground
        passive = passive_thrust(sum_h, sum_h2, sum_hq, b0, soil, surcharge, kp, along)
        dpassive_dz = b0 * along * (0.5 * soil.gamma * kp * dsum_h2
                                    + self._cohesive_passive * dsum_h
                                    + surcharge * kp * dsum_hq + kp * sum_hq * dq_dz)
        shear = shear_thrust(soil.c, b0, rows, max_h, length)
        dshear_dz = soil.c * (dl_dz * (b0 + 2.0 * rows * max_h)
                              + 2.0 * rows * length * dmax_h)
        friction = friction_thrust(soil.mu_m, normal)
        peak, capped = vane_mechanism_limit(passive, friction, shear, normal,
                                             self._tan_phi)
        if capped:
            # the soil's capacity: shear + N tan(phi)
            dpeak_dz = dshear_dz + self._tan_phi * dn_dz
            dpeak_dn = self._tan_phi
        else:
            dpeak_dz = dshear_dz + (dpassive_dz + soil.mu_m * dn_dz)
            # at fixed sinkage the peak follows N through the surcharge and the friction
            dpeak_dn = along * kp * sum_hq / length + soil.mu_m
        # mobilised thrust: the interface friction over K_i, the rest over K
        sign = thrust_sign(rolling, v_tangent)
        interface_k = self.interaction.interface_K
        rest = peak - friction
        displacement = abs(s) * length
        fast, dfast_dx = janosi_mobilisation(displacement / interface_k)
        slow, dslow_dx = janosi_mobilisation(displacement / soil.K)
        thrust = sign * (friction * fast + rest * slow)
        rate = friction * dfast_dx / interface_k + rest * dslow_dx / soil.K  # d/d displacement
        dfriction_dz = soil.mu_m * dn_dz
        dthrust_dz = sign * (dfriction_dz * fast + (dpeak_dz - dfriction_dz) * slow
                             + rate * abs(s) * dl_dz)
        dthrust_dn = sign * (soil.mu_m * fast + (dpeak_dn - soil.mu_m) * slow)  # fixed z, s
        dthrust_ds = sign * rate * math.copysign(length, s)
        dthrust_dvt = dthrust_ds * ds_dvt
        dthrust_dvn = dthrust_dn * dn_dvn
        dthrust_dw = dthrust_dn * dn_dw + dthrust_ds * ds_drolling * contact
        # resistances, opposing the travel
        direction, ddir_dvt = rolling_direction(v_tangent, self.v_min)
        # (the rut's depth in the lowest tip's measure)
        rut_tip = rut_depth - (radius - contact)
        compaction, dcompaction_dz = remaining_compaction(
            sinkage, rut_tip if rut_tip > 0.0 else 0.0, self._modulus, exponent)
        if self.bulldozing is None:
            bulldozing = dbulldozing_dz = 0.0
        else:
            bulldozing, dbulldozing_dz = bulldozing_resistance(sinkage, b0, diameter,
                                                               self.bulldozing)
        dresist_dz = direction * (dcompaction_dz + dbulldozing_dz)
        pull = thrust - direction * (compaction + bulldozing)
        dpull_dvt = dthrust_dvt - ddir_dvt * (compaction + bulldozing)
        # world axes: dz_s/dz = -cos s, v_t = vx cos s + vz sin s, v_n = vz cos s - vx sin s;
        # Fx = DP cos s - N sin s, Fz = DP sin s + N cos s, My = -thrust r_c
        dpull_dz = dthrust_dz - dresist_dz
        dpull_dvx = cos_s * dpull_dvt - sin_s * dthrust_dvn
        dpull_dvz = sin_s * dpull_dvt + cos_s * dthrust_dvn
        dfx_dz = -cos_s * (cos_s * dpull_dz - sin_s * dn_dz)
        dfx_dvx = cos_s * dpull_dvx + sin_s * sin_s * dn_dvn
        dfx_dvz = cos_s * dpull_dvz - sin_s * cos_s * dn_dvn
        dfx_dw = cos_s * dthrust_dw - sin_s * dn_dw
        stiffness = cos_s * (sin_s * dpull_dz + cos_s * dn_dz)          # -dFz/dz
        if unload > 0.0:  # in world z, either branch's dN/dz with this branch's pull term
            unload = cos_s * (sin_s * dpull_dz + cos_s * unload)
            yielding = cos_s * (sin_s * dpull_dz + cos_s * yielding)
        damping = -(sin_s * dpull_dvz + cos_s * cos_s * dn_dvn)          # -dFz/dvz
        dfz_dvx = sin_s * dpull_dvx - cos_s * sin_s * dn_dvn
        dfz_dw = sin_s * dthrust_dw + cos_s * dn_dw
        dmy_dz = contact * cos_s * dthrust_dz
        dmy_dvx = -contact * (cos_s * dthrust_dvt - sin_s * dthrust_dvn)
        dmy_dvz = -contact * (sin_s * dthrust_dvt + cos_s * dthrust_dvn)
        dmy_dw = -contact * dthrust_dw
        return ContactForces(
            pull * cos_s - normal * sin_s, pull * sin_s + normal * cos_s, -thrust * contact,
            stiffness, damping, dfx_dz, dfx_dvx, dfx_dvz, dfx_dw, dfz_dvx, dfz_dw,
            dmy_dz, dmy_dvx, dmy_dvz, dmy_dw, sinkage, s, normal, thrust, passive, shear,
            friction, peak, direction * compaction,
            direction * bulldozing, pull, contact, depth, pressure, floor, unload, yielding,
            reach, length / interface_k, length / soil.K, 0.0)

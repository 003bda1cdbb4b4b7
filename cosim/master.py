"""The co-simulation master: one TerrainProfile, three WheelSoil and one RoverPlanar
instance coupled as in docs/architecture.md.

Algorithm (Gauss-Seidel, fixed communication step h, t_k = k h):

1. The rover's outputs at t_k (query abscissae, wheel states) are at hand.
2. ``terrain`` gets the query abscissae and is stepped; its heights and slopes are the
   ground under the wheels at t_k (the terrain is algebraic: its outputs after the step
   are the function of the inputs held over the step).
3. Each ``wheel<i>`` gets the wheel state and the ground of wheel i and is stepped; its
   force, moment and their Jacobian with respect to the wheel state are those at t_k.
4. ``rover`` gets the forces and is stepped from t_k to t_k+1 (inside, the load follows
   its first-order expansion in the wheel state, see the contract).

With the default parameters the rover starts with its front wheel 1 m before the rough
section (TerrainProfile run_in 2 m, RoverPlanar rear wheel at x = 0); the analysis window
(cosim.results) begins when the front wheel reaches the section, so the settling into
the soil and the start-up stay out of the figures.

Rover first is the only order that uses, for every link, the freshest value: the terrain
and the forces are evaluated at the state the rover is in at the start of its step.
Before the first step the same chain is run through initialization mode (rover, terrain,
wheels exit initialization in that order with their inputs set), so the first step starts
from consistent values.

Two more exchanges (Case.exchange, exchange_calls) are those of the generic fixed-step
hosts, so that the master reproduces their numbers and what a host shows is told apart
from what its exchange costs (docs/interoperability.md):

- "jacobi" (libcosim and Ecos, PyFMI's Master): at t_k every output is got, then every
  input set from those values, then every instance stepped from t_k. The rover's loads
  are those the wheels evaluated at t_k-1 (with that expansion point), on the ground the
  terrain gave for t_k-2.
- "feedthrough" (OMSimulator's fixed-step master): at t_k the values pass along the
  direct feedthrough, rover -> terrain -> wheels -> rover, each output got after the
  inputs it depends on are set (the FMUs evaluate their outputs at the inputs set), then
  every instance is stepped from t_k. The rover's loads are those at the wheel state at
  t_k as in Gauss-Seidel, but on the soil's memory as it was at t_k, before the wheel's
  step from t_k adds the state at t_k to it.

Two backends run the same loop: ``FmiBackend`` (the built FMUs through fmpy, the
product) and ``DirectBackend`` (the same FMU classes as plain Python objects, no FMI
layer: the baseline of the benchmark and a check that FMI changes nothing). With the FMUs
each step's FMI calls are made from C (master_loop.c, built by cosim.build.build_master;
the Python loop where it is not built): the same calls in the same order, without Python
between them.
"""
import ctypes
import math
import struct
from ctypes import PYFUNCTYPE, c_double, c_int, c_long, c_size_t, c_uint, c_void_p, cast
from dataclasses import dataclass, field
from operator import itemgetter
from pathlib import Path

import numpy as np

from cosim import cli
from cosim.build import ensure_fmu, fmu_scripts, load_model_class, source_attribute
from cosim.fmi_host import FmuCallError, FmuInstance
from cosim.outputs.stats import RECORD_CHUNK

#: Surface names of the command line and their TerrainProfile codes.
SURFACES = {"flat": 0, "smooth_mare": 1, "rough_mare": 2, "rough_upland": 3,
            "obstacle_two_side": 4, "obstacle_one_side": 5, "landing_area": 6}

#: Default communication step [s] (docs/results.md, "Communication step", has every
#: surface; tests/test_coupling_convergence.py). 2.5 ms since the soil remembers
#: (issue 24): its elastic reloading is about 100 times stiffer than the Bekker slope
#: and the rover's contact mode moves to about 30 Hz. Rough mare at 200 m/h (since the
#: thrust's mobilisation crosses the interface, issue 26): 10 ms runs at twice the RMS of
#: 2.5 ms, 5 ms within 1.5 % of it, and 2.5 and 1.25 ms agree within 1.5 % in peak and
#: 0.3 % in RMS; where wheels drop off ramps and facets (rough upland, the obstacles,
#: the landing area) 5 ms still reads 1.2 to 1.4 times the RMS of 2.5 ms. (10 ms before
#: issue 24, since the interface friction mobilises over K_i = 1.15 mm, issue 23.)
DEFAULT_STEP = 0.0025
#: Surfaces whose default step is shorter. obstacle_one_side: where a wheel rolls off the
#: 40 deg ramp's foot its contact plane turns within one step and the load jumps
#: (docs/results.md).
SURFACE_STEPS = {}


def default_step(surface):
    """Default communication step of a surface [s] (DEFAULT_STEP, SURFACE_STEPS)."""
    return SURFACE_STEPS.get(surface, DEFAULT_STEP)


WHEELS = (1, 2, 3)
INSTANCES = {"terrain": "TerrainProfile", "wheel1": "WheelSoil", "wheel2": "WheelSoil",
             "wheel3": "WheelSoil", "rover": "RoverPlanar"}
#: The rovers a case may run (Case.rover): this module's system and cosim.spatial's.
ROVERS = ("planar", "spatial")
#: The exchanges a case may run (Case.exchange): Gauss-Seidel (the master's own) and
#: those of the generic fixed-step hosts (the module docstring, exchange_calls).
EXCHANGES = ("gauss-seidel", "jacobi", "feedthrough")
MPH = 1.0 / 3600.0  # 1 m/h in m/s

WHEEL_STATE = ("x", "z", "vx", "vz", "omega", "angle")
#: The terrain's outputs per query, "<name>[i]", and the wheel inputs they feed, in order.
GROUND = (("height", "ground.height"), ("slope", "ground.slope"), ("origin.x", "ground.x"))
#: A wheel's inputs: its state, then the ground height and slope under it and the
#: abscissa they were answered at (the terrain's origin.x[i]; with ground.from_x, the
#: wheel takes the plane from there to its own wheel.x: WHEEL_GROUND).
WHEEL_INPUTS = tuple(f"wheel.{s}" for s in WHEEL_STATE) + tuple(inp for _, inp in GROUND)
#: The wheels' setting that makes them read ground.x (WheelSoil's ground.from_x): in the
#: Jacobi exchange the terrain's outputs were answered at the abscissa of the step before.
WHEEL_GROUND = {"ground.from_x": 1}
#: The soil load's Jacobian with respect to the wheel state (z, vx, vz, omega).
LOAD_JACOBIAN = ("dFx_dz", "dFx_dvx", "dFx_dvz", "dFx_domega", "dFz_dvx", "dFz_domega",
                 "dMy_dz", "dMy_dvx", "dMy_dvz", "dMy_domega")
WHEEL_FORCES = ("force.x", "force.z", "torque", "stiffness", "damping") + LOAD_JACOBIAN
#: The wheel state the forces and their Jacobian were evaluated at (the expansion point),
#: then the soil's law from there: its two-slope law (docs/architecture.md, "The soil
#: remembers") and the thrust's mobilisation ("The thrust's mobilisation crosses the
#: interface").
WHEEL_ORIGIN = ("origin.z", "origin.vx", "origin.vz", "origin.omega", "unload.stiffness",
                "yield.stiffness", "yield.dz", "thrust_max.friction", "thrust_max.total",
                "mobilisation.friction_gain", "mobilisation.rest_gain", "contact_radius",
                "origin.slope", "mobilisation.v_min", "floor.dz")
#: What a wheel leaves in the soil (its outputs) and the inputs of the wheel behind they
#: connect to, in the same order: wheel i -> wheel i + 1 (docs/architecture.md, "The
#: soil remembers").
WHEEL_TRACK = ("track.x", "track.sinkage", "track.pressure")
WHEEL_LEAD = ("lead.x", "lead.sinkage", "lead.pressure")
#: The rover inputs WHEEL_FORCES + WHEEL_ORIGIN connect to, per wheel, in the same order.
ROVER_LOADS = (("Fx", "Fz", "My", "kz", "cz") + LOAD_JACOBIAN
               + ("z0", "vx0", "vz0", "omega0", "kz_unload", "kz_yield", "yield_dz",
                  "T_friction", "T_max", "a_friction", "a_rest", "r_c", "slope0", "v_min",
                  "floor_dz"))
WHEEL_RECORD = WHEEL_FORCES + ("sinkage", "slip", "normal_force", "thrust",
                               "resistance.compaction", "resistance.bulldozing",
                               "drawbar_pull", "contact_radius", "rut.floor",
                               "unload.stiffness")
#: What is got from a wheel per step, each output once: the record, then the coupling
#: values the record does not hold already (the expansion point and the soil's law
#: after it), then what it leaves for the wheel behind.
WHEEL_GOT = WHEEL_RECORD + tuple(name for name in WHEEL_ORIGIN + WHEEL_TRACK
                                 if name not in WHEEL_RECORD)
ROVER_QUERY = tuple(f"query[{i}].x" for i in WHEELS)
ROVER_WHEEL = tuple(f"wheel[{i}].{s}" for i in WHEELS for s in WHEEL_STATE)
#: RoverPlanar's mount points (rover_planar.mounts.MOUNTS, read from its source): a run
#: names at most USER_MOUNTS of them (Case.mounts, in mount[1] ...), and the last one is
#: the centroid (mount[MOUNT_SLOTS] at the chassis centre of mass), named CENTROID.
MOUNT_SLOTS = source_attribute("rover_planar.mounts", "MOUNTS")
USER_MOUNTS = MOUNT_SLOTS - 1
CENTROID = "centroid"
ROVER_MOUNTS = tuple(f"mount[{j}].{axis}" for j in range(1, MOUNT_SLOTS + 1)
                     for axis in ("ax", "az"))
ROVER_RECORD = (("chassis.x", "chassis.z", "chassis.vx", "chassis.pitch", "chassis.az",
                 "chassis.az_peak", "rocker.angle", "bogie.angle")
                + tuple(f"motor[{i}].torque" for i in WHEELS) + ROVER_MOUNTS)
ROVER_INPUTS = tuple(f"wheel[{i}].{s}" for i in WHEELS for s in ROVER_LOADS)
TERRAIN_OUT = tuple(f"height[{i}]" for i in WHEELS) + tuple(f"slope[{i}]" for i in WHEELS)
#: What is got from the terrain per step: TERRAIN_OUT (recorded), then the abscissae
#: they were answered at (not recorded: the rover's query[i].x of the step, or before).
TERRAIN_GOT = TERRAIN_OUT + tuple(f"origin.x[{i}]" for i in WHEELS)


def connections():
    """The system's connections as (from instance, variable, to instance, variable),
    as listed in docs/architecture.md."""
    links = []
    for i in WHEELS:
        wheel = f"wheel{i}"
        links.append(("rover", f"query[{i}].x", "terrain", f"x[{i}]"))
        links += [("terrain", f"{out}[{i}]", wheel, inp) for out, inp in GROUND]
        links += [("rover", f"wheel[{i}].{s}", wheel, f"wheel.{s}") for s in WHEEL_STATE]
        links += [(wheel, out, "rover", f"wheel[{i}].{inp}")
                  for out, inp in zip(WHEEL_FORCES + WHEEL_ORIGIN, ROVER_LOADS)]
        if i > 1:
            links += [(f"wheel{i - 1}", out, wheel, inp)
                      for out, inp in zip(WHEEL_TRACK, WHEEL_LEAD)]
    return links


@dataclass
class Case:
    """One co-simulation run.

    Attributes
    ----------
    surface : str
        One of SURFACES.
    speed : float
        Commanded speed [m/h].
    length : float
        Length of the rough section [m].
    seed : int
        Terrain seed.
    step : float or None
        Communication step [s]; None (default): the surface's default_step.
    soil : str or None
        Named soil set of WheelSoil (None: the FMU's default).
    settings : dict
        {instance: {variable: value}} applied after the above; instance "wheels" means
        all three wheel_soil instances, and a wheel's own setting (wheel1 ...) of a
        variable wins over the same variable of "wheels" whatever their order (so that
        the same settings are always the same physics).
    mounts : tuple
        Mount points whose vibration environment the run reports (issue 27): at most
        USER_MOUNTS (name, x [m], z [m]) in the chassis frame (from the chassis centre of
        mass, x forward, z up), RoverPlanar's mount[1] ...; with them the centroid is
        one more (CENTROID). Empty (default): no environment.
    rover : str
        One of ROVERS: "planar" (default; RoverPlanar, this module's system) or
        "spatial" (RoverSpatial on two tracks, cosim.spatial).
    exchange : str
        One of EXCHANGES: "gauss-seidel" (default), "jacobi" or "feedthrough" (the
        module docstring).
    """
    surface: str = "rough_mare"
    speed: float = 200.0
    length: float = 10.0
    seed: int = 1
    step: float | None = None
    soil: str | None = None
    settings: dict = field(default_factory=dict)
    mounts: tuple = ()
    rover: str = "planar"
    exchange: str = "gauss-seidel"

    def __post_init__(self):
        if self.step is None:
            self.step = default_step(self.surface)

    def check(self):
        """ValueError naming a field out of its range (the rover, exchange, surface,
        speed, length, step)."""
        if self.rover not in ROVERS:
            raise ValueError(f"unknown rover {self.rover!r}: valid rovers are "
                             f"{', '.join(ROVERS)}")
        if self.exchange not in EXCHANGES:
            raise ValueError(f"unknown exchange {self.exchange!r}: valid exchanges are "
                             f"{', '.join(EXCHANGES)}")
        if self.surface not in SURFACES:
            raise ValueError(f"unknown surface {self.surface!r}: valid surfaces are "
                             f"{', '.join(SURFACES)}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed {self.speed} m/h is out of range: must be > 0")
        if not (math.isfinite(self.length) and self.length > 0):
            raise ValueError(f"length {self.length} m is out of range: must be > 0")
        if not (math.isfinite(self.step) and 0 < self.step <= 0.1):
            raise ValueError(f"communication step {self.step} s is out of range: "
                             "must be in (0, 0.1] s")

    def soil_code(self, soil_codes):
        """WheelSoil's soil.set code of the case's soil; ValueError for an unknown one."""
        if self.soil not in soil_codes:
            raise ValueError(f"unknown soil {self.soil!r}: valid soils are "
                             f"{', '.join(soil_codes)}")
        return soil_codes[self.soil]

    def parameters(self, soil_codes):
        """{instance: {variable: value}} of this case, a planar rover's (a spatial one's:
        cosim.spatial.parameters; cosim.systems.parameters takes either)."""
        if self.rover != "planar":
            raise ValueError(f"a {self.rover} rover's case: its parameters are "
                             "cosim.systems.parameters'")
        self.check()
        params = {name: {} for name in INSTANCES}
        params["terrain"].update(surface=SURFACES[self.surface], seed=int(self.seed),
                                 length=float(self.length))
        for i in WHEELS:
            params[f"wheel{i}"].update(WHEEL_GROUND)
            if self.soil is not None:
                params[f"wheel{i}"]["soil.set"] = self.soil_code(soil_codes)
        for j, (_, x, z) in enumerate(check_mounts(self.mounts), start=1):
            params["rover"].update({f"mount[{j}].x": x, f"mount[{j}].z": z})
        apply_settings(params, self.settings, {"wheels": tuple(f"wheel{i}" for i in WHEELS)})
        return params


def apply_settings(params, settings, groups):
    """Update ``params`` ({instance: {variable: value}}) with ``settings`` (the same
    form), where a setting may name a group of instances (``groups``: {name: instances},
    e.g. "wheels"): the groups' settings first, so that an instance's own setting of a
    variable wins over its group's whatever their order (the same settings are always
    the same physics). ValueError for an instance that is neither."""
    ordered = sorted(settings.items(), key=lambda item: item[0] not in groups)
    for instance, values in ordered:
        for target in groups.get(instance, (instance,)):
            if target not in params:
                raise ValueError(f"unknown instance {instance!r}: valid instances are "
                                 f"{', '.join(list(params) + list(groups))}")
            params[target].update(values)


def check_mounts(mounts, rover="planar"):
    """The mount points of Case.mounts: (name, x, z) tuples for the planar rover, (name,
    x, y, z) for the spatial one (a point given as (name, x, z) there is on the chassis'
    centre plane, y = 0); ValueError naming a bad one: more than USER_MOUNTS, a name that
    is empty, repeated, CENTROID or not letters, digits, "_" and "-", a position outside
    [-10, 10] m (the rovers' range), a y for the planar rover."""
    normalized = []
    for point in mounts:
        name, *position = point
        position = [float(v) for v in position]
        if rover == "spatial" and len(position) == 2:
            position = [position[0], 0.0, position[1]]
        if len(position) != (3 if rover == "spatial" else 2):
            raise ValueError(f"mount {name}: {len(position)} coordinates: the planar rover's "
                             "points are x, z (in its plane), the spatial rover's x, y, z")
        normalized.append((str(name), *position))
    mounts = tuple(normalized)
    if len(mounts) > USER_MOUNTS:
        raise ValueError(f"{len(mounts)} mount points: at most {USER_MOUNTS} (with the "
                         f"{CENTROID}, RoverPlanar's {MOUNT_SLOTS})")
    names = [name for name, *_ in mounts]
    axes = ("x", "y", "z") if rover == "spatial" else ("x", "z")
    for name, *position in mounts:
        if not name or name == CENTROID or names.count(name) > 1 or \
                not all(c.isalnum() or c in "_-" for c in name):
            raise ValueError(f"mount name {name!r}: names are letters, digits, '_' and '-', "
                             f"each once, not {CENTROID!r} (always a mount point)")
        for axis, value in zip(axes, position):
            if not (math.isfinite(value) and -10.0 <= value <= 10.0):
                raise ValueError(f"mount {name}: {axis} = {value!r} m is out of range: "
                                 "must be in [-10, 10] m")
    return mounts


def mount_points(case):
    """[(name, slot j, x [m], z [m])] of the environment's points, with y [m] after z on
    the spatial rover: the case's mounts in mount[1] ..., then the centroid in
    mount[MOUNT_SLOTS]; [] without mounts."""
    mounts = check_mounts(case.mounts, case.rover)
    if not mounts:
        return []
    if case.rover == "spatial":
        return ([(name, j, x, z, y) for j, (name, x, y, z) in enumerate(mounts, start=1)]
                + [(CENTROID, MOUNT_SLOTS, 0.0, 0.0, 0.0)])
    return ([(name, j, x, z) for j, (name, x, z) in enumerate(mounts, start=1)]
            + [(CENTROID, MOUNT_SLOTS, 0.0, 0.0)])


class SimulationFailed(RuntimeError):
    """An instance failed during the run; ``result`` holds the record up to then."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


# -- backends ----------------------------------------------------------------------
class _FmiHandle:
    """Fast set/get closures on one FMU instance (of the FMU file ``fmu_path``):
    preallocated ctypes arrays and fmpy's ctypes functions called directly (without
    fmpy's per-call wrapper)."""

    def __init__(self, name, fmu_path):
        self.inst = FmuInstance(fmu_path, name)
        self.name = name

    def _raw(self, call):
        """The FMU's fmi2<call> with the component bound; raises FmuCallError when the
        status is worse than warning. The arguments must be ctypes objects of the
        function's parameter types: the function is called without ctypes' argument
        conversion (fmpy's own function object is left as it is), and keeping the GIL
        (PYFUNCTYPE): pythonfmu's binary takes the GIL at every call (PyGILState_Ensure),
        so releasing it around the call only adds a release and a re-acquisition."""
        prototype = getattr(self.inst.fmu.dll, f"fmi2{call}")
        function = PYFUNCTYPE(prototype.restype)(cast(prototype, c_void_p).value)
        component = c_void_p(self.inst.fmu.component)
        messages = self.inst.messages

        def invoke(*args):
            first = len(messages)
            status = function(component, *args)
            if status > 1:
                raise FmuCallError(self.name, call, status, messages[first:])
        return invoke

    def _real_arrays(self, names):
        """(value references, their count, a value buffer and its numpy view)."""
        refs = self.inst.refs(names)
        n = len(refs)
        values = (c_double * n)()
        return (c_uint * n)(*refs), c_size_t(n), values, np.frombuffer(values, dtype=float)

    def setter(self, names):
        vr, n, values, view = self._real_arrays(names)
        set_real = self._raw("SetReal")

        def set_values(new):
            view[:] = new
            set_real(vr, n, values)
        return set_values

    def getter(self, names):
        vr, n, out, view = self._real_arrays(names)
        get_real = self._raw("GetReal")

        def get_values():
            get_real(vr, n, out)
            return view
        return get_values

    def names(self):
        return set(self.inst.variables)

    def type_of(self, name):
        return self.inst.variables_type(name)

    def enter(self, parameters):
        self.inst.enter_initialization(parameters)

    def exit(self):
        self.inst.exit_initialization()

    def compiled_call(self, call, names=()):
        """(address of the FMU's fmi2<call>, the component, the value references of
        ``names``): one call of the compiled loop (_CompiledSteps)."""
        function = getattr(self.inst.fmu.dll, f"fmi2{call}")
        return cast(function, c_void_p).value, self.inst.fmu.component, self.inst.refs(names)

    def stepper(self):
        do_step = self._raw("DoStep")
        new_step = c_int(1)  # fmi2True: noSetFMUStatePriorToCurrentPoint
        now, size = c_double(), c_double()  # the arguments, reused

        def step(t, h):
            now.value = t
            size.value = h
            do_step(now, size, new_step)
        return step

    def messages(self):
        return self.inst.messages

    def close(self):
        self.inst.close()


class FmiBackend:
    """FMUs through fmpy: the built ones (``build/fmus/``, built where needed), or the
    FMU files given per instance.

    Parameters
    ----------
    fmu_paths : dict or None
        {instance: FMU file}, e.g. the FMUs of an SSP; None: the built FMUs.
    """
    name = "fmi"

    def __init__(self, fmu_paths=None):
        self.fmu_paths = None if fmu_paths is None else dict(fmu_paths)
        self._built = {}  # FMU name -> built file, checked once per backend (3 wheels)

    def instance(self, name, fmu_name):
        if self.fmu_paths is not None:
            return _FmiHandle(name, self.fmu_paths[name])
        if fmu_name not in self._built:
            self._built[fmu_name] = ensure_fmu(fmu_name)
        return _FmiHandle(name, self._built[fmu_name])


class _DirectHandle:
    """The FMU class as a plain Python object."""

    def __init__(self, name, fmu_name):
        import sys
        script = fmu_scripts()[fmu_name]
        # the script from the source tree (an FMU loaded in this process may have put its
        # own copy of the package first on sys.path; that copy has no script module)
        cls = load_model_class(script)
        self.error = sys.modules[f"{script.parent.name}.fmi_support"].FmuError
        self.model = cls(instance_name=name)
        self.name = name

    def _guard(self, call, fn, *args):
        try:
            result = fn(*args)
        except self.error as exc:
            raise FmuCallError(self.name, call, 3, [f"[error] {exc}"]) from None
        if result is False:
            raise FmuCallError(self.name, call, 2, [f"[discard] {self.model._failure}"])
        return result

    def setter(self, names):
        """As fmi2SetReal: the outputs that depend on inputs follow at the next get."""
        model = self.model
        values = model._values
        names = tuple(names)

        def set_values(new):
            values.update(zip(names, np.asarray(new, dtype=float).tolist()))
            model._stale = True
        return set_values

    def getter(self, names):
        """As the FMI handle's: the values in a buffer that the next call overwrites;
        after a set, as fmi2GetReal, the outputs that depend on inputs evaluated first
        (the feedthrough exchange gets them so)."""
        model = self.model
        values = model._values
        names = tuple(names)
        pick = itemgetter(*names) if len(names) > 1 else lambda v: (v[names[0]],)
        pack = struct.Struct(f"{len(names)}d").pack_into
        out = np.empty(len(names))
        guard, refresh = self._guard, model._refresh_outputs

        def get_values():
            if model._stale:
                guard("fmi2GetReal", refresh)
                if model._failure is not None:
                    raise FmuCallError(self.name, "fmi2GetReal", 3,
                                       [f"[error] {model._failure}"])
            pack(out, 0, *pick(values))
            return out
        return get_values

    def names(self):
        return set(self.model._values)

    def type_of(self, name):
        return "Integer" if isinstance(self.model._values[name], int) else "Real"

    def enter(self, parameters):
        for n, v in (parameters or {}).items():
            self.model[n] = v

    def exit(self):
        self._guard("exitInitializationMode", self.model.exit_initialization_mode)

    def stepper(self):
        guard, do_step = self._guard, self.model.do_step

        def step(t, h):
            guard("doStep", do_step, t, h)
        return step

    def messages(self):
        return []

    def close(self):
        pass


class DirectBackend:
    """The same FMU classes in-process, without FMI."""
    name = "direct"

    def instance(self, name, fmu_name):
        return _DirectHandle(name, fmu_name)


# -- the run ---------------------------------------------------------------------------
@dataclass
class Result:
    """Time series of one run: ``data[:, j]`` is column ``columns[j]`` (None where the
    record was streamed out, not kept: simulate's ``record``); ``complete``: the rear
    wheel passed the end of the profile (not when the run stopped at its time limit or
    failed); ``stats``: what the record gathered as it went (a
    cosim.outputs.stats.RunStats, or None)."""
    case: Case
    columns: list
    data: np.ndarray
    profile_start: float
    profile_end: float
    complete: bool = True
    stats: object = None

    def __getitem__(self, name):
        if self.data is None:
            raise ValueError(f"the run's record was streamed out, not kept: no column {name!r} "
                             "in memory (read it from the run's time series file)")
        return self.data[:, self.columns.index(name)]


class KeptRecord:
    """The record of a run kept whole in memory: simulate's default ``record``.

    A record is what simulate hands the rows to: ``open(columns, n_max, start, end)``
    (its column names, "time" first; the most rows the run can have; the analysis
    window's start and the profile's end [m]), then ``write(block)`` for each chunk of
    rows (a 2-D float64 array, columns in that order; at most RECORD_CHUNK rows; it is
    not kept by the master), then ``close()``, also after a failure; its ``data`` (the
    whole record, or None) and ``stats`` (or None) go into the Result."""

    stats = None

    def open(self, columns, n_max, start, end):
        self.data = np.empty((n_max, len(columns)))
        self._rows = 0

    def write(self, block):
        self.data[self._rows:self._rows + len(block)] = block
        self._rows += len(block)

    def close(self):
        self.data = self.data[:self._rows]


def _check_settings(handles, params):
    """ValueError for a setting that names no parameter of its instance."""
    for name, values in params.items():
        known = handles[name].names()
        for var, value in values.items():
            if var not in known:
                raise ValueError(f"{name} has no variable {var!r}")
            if handles[name].type_of(var) == "Integer":
                cli.check_fmi_integer(f"{name}.{var}", value)


#: The most communication steps a run may have (the master's time limit over the step):
#: 2^31, about 7 hours of co-simulation on this machine (11 microseconds a step). The
#: record streams out (simulate's ``record``), so memory sets no limit; this refuses a
#: case whose run could not end in reasonable time (a speed of 0.001 m/h, a 1e9 m
#: section), before any work.
MAX_STEPS = 2 ** 31


def time_limit(case, start=None):
    """The master's time limit of ``case`` [s] (simulate's default ``max_time``): 1.5
    times the time to drive from ``start`` (default: the rear wheel at x = 0) to the end
    of the section at the commanded speed, plus 10 s of start-up."""
    end = run_in(case) + case.length
    return 1.5 * (end - (0.0 if start is None else start)) / (case.speed * MPH) + 10.0


def nominal_rows(case):
    """Rows of the record of ``case`` driven at its commanded speed from x = 0 to the
    end of the section (the run's own length may differ with the slip)."""
    return (run_in(case) + case.length) / (case.speed * MPH) / case.step


def check_run_size(case):
    """ValueError if the run of ``case`` could take more than MAX_STEPS communication
    steps (time_limit over the step)."""
    steps = time_limit(case) / case.step
    if steps > MAX_STEPS:
        raise ValueError(f"the run of up to {steps:.3g} communication steps is longer than "
                         f"a run may be ({MAX_STEPS:.3g} steps, about 7 hours here): raise "
                         "--speed or --step, or shorten --length")


def record_columns():
    """Names of the recorded columns, "time" first."""
    cols = ["time"] + [f"rover.{n}" for n in ROVER_RECORD + ROVER_QUERY]
    cols += [f"rover.wheel[{i}].{s}" for i in WHEELS for s in ("z", "vx", "omega")]
    cols += [f"terrain.{n}" for n in TERRAIN_OUT]
    cols += [f"wheel{i}.{n}" for i in WHEELS for n in WHEEL_RECORD]
    return cols


@dataclass(frozen=True)
class System:
    """A coupled system a case can run: its instances ({name: FMU name}), its parameters
    (a function of the case and WheelSoil's soil codes), its run (after the handles are
    made: _run's signature) and its connections (a function: connections()'s list)."""
    instances: dict
    parameters: object
    run: object
    connections: object


def simulate(case, backend=None, progress=None, max_time=None, record=None, system=None):
    """Run ``case`` on ``system`` (a System; default the planar one, PLANAR; the spatial
    one: cosim.spatial.SYSTEM, and cosim.systems.simulate picks by the case's rover);
    returns a Result.

    The run ends when the rear wheel has passed the end of the profile, or at
    ``max_time`` [s] (default: 1.5 times the time to drive the profile at the commanded
    speed, plus 10 s of start-up). ``record``: where the rows go as the run makes them
    (KeptRecord, the default, keeps them all; cosim.outputs.record.StreamedRecord writes
    them to files and keeps what the summary and plots need, in a memory that does not
    grow with the run's length).
    """
    backend = backend or FmiBackend()
    system = system or PLANAR
    params = system.parameters(case, soil_codes())
    handles = {}
    try:
        for name, fmu_name in system.instances.items():
            handles[name] = backend.instance(name, fmu_name)
        _check_settings(handles, params)
        return system.run(case, handles, params, progress, max_time, record)
    finally:
        for handle in handles.values():
            handle.close()


def _run(case, handles, params, progress, max_time, record):
    terrain, rover = handles["terrain"], handles["rover"]
    wheels = [handles[f"wheel{i}"] for i in WHEELS]

    # setters and getters, created once; the rover's outputs in one call: first those
    # recorded as they come (ROVER_RECORD, ROVER_QUERY), then the wheel states
    rover_outputs = rover.getter(ROVER_RECORD + ROVER_QUERY + ROVER_WHEEL)
    rover_forces = rover.setter(ROVER_INPUTS)
    terrain_query = terrain.setter(tuple(f"x[{i}]" for i in WHEELS))
    terrain_ground = terrain.getter(TERRAIN_GOT)
    wheel_inputs = [w.setter(WHEEL_INPUTS) for w in wheels]
    # the recorded outputs, then the rest of the coupling values (the expansion point is
    # not recorded: in this scheme it is the rover's wheel state at t_k, which is)
    wheel_outputs = [w.getter(WHEEL_GOT) for w in wheels]

    # One line of the raw record per step holds every value got, as got: the rover's
    # outputs, the terrain's, then each wheel's. The values passed on are gathered from
    # it (one numpy indexing per connection), and the recorded columns are picked from
    # it once at the end.
    n_direct = len(ROVER_RECORD) + len(ROVER_QUERY)
    n_rover = n_direct + len(ROVER_WHEEL)
    n_out = len(WHEEL_GOT)
    c_ground = n_rover
    c_wheel = [c_ground + len(TERRAIN_GOT) + n_out * j for j in range(3)]
    width = c_wheel[-1] + n_out
    rover_out, ground_out = slice(0, n_rover), slice(c_ground, c_wheel[0])
    wheel_out = [slice(c, c + n_out) for c in c_wheel]
    query = slice(len(ROVER_RECORD), n_direct)
    rear_x = query.start + 2
    # wheel j's inputs: its state, then the ground height, slope and abscissa under it
    wheel_gather = np.array([list(range(n_direct + 6 * j, n_direct + 6 * j + 6))
                             + [c_ground + TERRAIN_GOT.index(f"{out}[{i}]")
                                for out, _ in GROUND]
                             for j, i in enumerate(WHEELS)])
    # the rover's load inputs: per wheel the forces and the expansion point with the
    # soil's law (WHEEL_FORCES + WHEEL_ORIGIN), found by name in what was got
    forces_gather = np.array([c + WHEEL_GOT.index(name) for c in c_wheel
                              for name in WHEEL_FORCES + WHEEL_ORIGIN])
    # wheel j's lead inputs: wheel j - 1's track outputs, as just got
    lead_gather = [np.array([c + WHEEL_GOT.index(name) for name in WHEEL_TRACK])
                   for c in c_wheel[:-1]]
    # record_columns() after "time"
    record_pick = np.array(list(range(n_direct))
                           + [n_direct + 6 * j + WHEEL_STATE.index(s)
                              for j in range(3) for s in ("z", "vx", "omega")]
                           + list(range(c_ground, c_ground + len(TERRAIN_OUT)))
                           + [c + m for c in c_wheel for m in range(len(WHEEL_RECORD))])

    def ground_to_wheels(line):
        for setter, values in zip(wheel_inputs, line[wheel_gather]):
            setter(values)

    # initialization: parameters, then rover -> terrain -> wheels in initialization mode
    params["rover"].setdefault("speed_command", case.speed * MPH)
    line = np.empty(width)
    try:
        for name, handle in handles.items():
            handle.enter(params[name])
        rover.exit()
        line[rover_out] = rover_outputs()
        terrain_query(line[query])
        terrain.exit()
        line[ground_out] = terrain_ground()
        ground_to_wheels(line)
        for w, get, out in zip(wheels, wheel_outputs, wheel_out):
            w.exit()
            line[out] = get()
        rover_forces(line[forces_gather])
    except FmuCallError as exc:
        raise ValueError(f"{exc.instance} rejected its parameters: "
                         f"{'; '.join(exc.messages) or 'no log message'}") from None

    # One communication step: its calls up to the end test and after it, each (kind,
    # handle, variables, the line's indices of their values), made from C where the
    # handles are FMUs' (_CompiledSteps), else by the Python loop (_python_calls).
    before = ([("get", rover, ROVER_RECORD + ROVER_QUERY + ROVER_WHEEL, rover_out),
               ("set", terrain, tuple(f"x[{i}]" for i in WHEELS), query),
               ("step", terrain), ("get", terrain, TERRAIN_GOT, ground_out)]
              + [("set", w, WHEEL_INPUTS, gather) for w, gather in zip(wheels, wheel_gather)]
              + [call for j, (w, out) in enumerate(zip(wheels, wheel_out))
                 for call in ([("set", w, WHEEL_LEAD, lead_gather[j - 1])] if j else [])
                 + [("step", w), ("get", w, WHEEL_GOT, out)]])
    after = [("set", rover, ROVER_INPUTS, forces_gather), ("step", rover)]
    return run_loop(case, terrain, line, before, after, columns=record_columns(),
                    record_pick=record_pick, rear_x=rear_x, progress=progress,
                    max_time=max_time, record=record)


def run_loop(case, terrain, line, before, after, columns, record_pick, rear_x, progress,
             max_time, record):
    """The run after its initialization: the communication steps of ``before`` (up to
    the end test) and ``after`` (as _run lists them) until the rear wheel, whose x is
    the record line's ``rear_x``, passes the end of the profile of ``terrain`` (its
    run_in and length), or ``max_time``; the record gets the columns ``columns`` ("time"
    first), the line's ``record_pick`` after the time. ``line``: the initialization's
    record line (where the rear wheel starts). Shared by the planar system and the
    spatial one (cosim.spatial), in the exchange ``case.exchange`` (exchange_calls: in the
    Jacobi exchange a line's values are all got at t_k, the wheels' outputs there those
    they evaluated at t_k-1)."""
    h = case.step
    width = line.size
    run_in, length = (float(v) for v in terrain.getter(("run_in", "length"))())
    start, end = run_in, run_in + length
    if max_time is None:
        max_time = time_limit(case, float(line[rear_x]))
    n_max = int(math.ceil(max_time / h))
    # the record's lines, a chunk of them at a time: line k is raw[k - given], where
    # ``given`` lines have gone to the record
    raw = np.empty((min(RECORD_CHUNK, n_max + 1), width))
    record = KeptRecord() if record is None else record
    record.open(columns, n_max + 1, start, end)
    given = 0

    def give(rows):
        """Hand lines ``given`` to ``rows`` over to the record."""
        nonlocal given
        block = np.empty((rows - given, len(columns)))
        block[:, 0] = np.arange(given, rows) * h
        block[:, 1:] = raw[:rows - given, record_pick]
        record.write(block)
        given = rows

    def result(rows, complete):
        if rows > given:
            give(rows)
        record.close()
        return Result(case, columns, record.data, start, end, complete, record.stats)

    before, after = exchange_calls(before, after, case.exchange)
    compiled = _CompiledSteps.create(before, after, raw, rear_x, end, h, n_max)

    rows = 0
    k = 0
    try:
        if compiled is not None:
            for k in range(n_max + 1):
                if k - given == len(raw):
                    give(k)
                logged = list(map(len, compiled.logs))  # each call's instance's messages
                code = compiled.step(k, k - given)
                if code >= 0:
                    raise compiled.failure(code, logged[code])
                rows = k + 1
                if code == -2:
                    break
                if progress is not None:
                    progress(k + 1, n_max)
            line = raw[k - given]
        else:
            calls_before, calls_after = _python_calls(before, h), _python_calls(after, h)
            for k in range(n_max + 1):
                if k - given == len(raw):
                    give(k)
                t = k * h
                line = raw[k - given]
                for call in calls_before:
                    call(line, t)
                rows = k + 1
                if line[rear_x] > end or k == n_max:
                    break
                for call in calls_after:
                    call(line, t)
                if progress is not None:
                    progress(k + 1, n_max)
    except FmuCallError as exc:
        raise SimulationFailed(f"{exc.instance} failed at t = {k * h:.3f} s in {exc.call}: "
                               f"{'; '.join(exc.messages) or 'no log message'}",
                               result(rows, False)) from None
    except BaseException:  # interrupted: the record's files are closed
        record.close()
        raise
    return result(rows, bool(line[rear_x] > end))


def exchange_calls(before, after, exchange):
    """(before, after) of the end test: the calls of a Gauss-Seidel step as _run lists
    them in the order of ``exchange`` (EXCHANGES; the module docstring), each kind of
    call in its Gauss-Seidel order.

    "gauss-seidel": as listed. "jacobi": every get, then every set, then every step: a
    set reads the record line's values as got at t_k, so every instance steps from t_k
    on its partners' outputs at t_k. "feedthrough": the gets and sets as listed, then
    every step: an output is got after the inputs it depends on are set, and no instance
    has stepped from t_k before every value at t_k is passed on.
    """
    if exchange == "gauss-seidel":
        return before, after
    calls = before + after
    steps = [c for c in calls if c[0] == "step"]
    if exchange == "jacobi":
        return ([c for c in calls if c[0] == "get"],
                [c for c in calls if c[0] == "set"] + steps)
    if exchange == "feedthrough":
        return ([c for c in before if c[0] != "step"],
                [c for c in after if c[0] != "step"] + steps)
    raise ValueError(f"unknown exchange {exchange!r}: valid exchanges are "
                     f"{', '.join(EXCHANGES)}")


#: The planar rover's system (this module's).
PLANAR = System(INSTANCES, Case.parameters, _run, connections)


def _python_calls(calls, h):
    """The calls of a step (as _run lists them) as functions of (record line, t) on the
    handles' getters, setters and steppers: the Python loop."""
    made = []
    for kind, handle, *rest in calls:
        if kind == "step":
            made.append(lambda line, t, step=handle.stepper(): step(t, h))
        elif kind == "set":
            names, at = rest
            made.append(lambda line, t, put=handle.setter(names), at=at: put(line[at]))
        else:
            names, at = rest
            made.append(lambda line, t, get=handle.getter(names), at=at:
                        line.__setitem__(at, get()))
    return made


#: The compiled step of the loop (master_loop.c), built by cosim.build.build_master.
MASTER_LOOP = Path(__file__).with_name("master_loop.so")


class _Call(ctypes.Structure):
    """Mirror of the C struct ``Call`` in master_loop.c."""
    _fields_ = [("kind", c_long), ("function", c_void_p), ("component", c_void_p),
                ("refs", ctypes.POINTER(c_uint)), ("count", c_long),
                ("at", ctypes.POINTER(c_long))]


class _Plan(ctypes.Structure):
    """Mirror of the C struct ``Plan`` in master_loop.c."""
    _fields_ = [("calls", ctypes.POINTER(_Call)), ("before", c_long), ("total", c_long),
                ("rear_x", c_long), ("end", c_double), ("h", c_double),
                ("n_max", c_long)]


class _CompiledSteps:
    """The loop's communication step by master_loop.c: the FMI calls of ``before`` (up to
    the end test) and ``after``, each (kind, handle, variables, the record line's indices
    of their values: a slice or an index array; kind "get", "set" or "step"), in order,
    made from C without Python between them. The calls _python_calls makes in Python;
    tests/test_master.py holds the two equal bit for bit.

    Use :meth:`create`, which gives None where the loop cannot be compiled: a handle that
    is not an FMU's (the direct coupling), or the library not built.
    """

    KINDS = {"get": (0, "GetReal"), "set": (1, "SetReal"), "step": (2, "DoStep")}
    #: Values per call the C step holds (MAX_VALUES in master_loop.c).
    MAX_VALUES = 256

    @classmethod
    def create(cls, before, after, raw, rear_x, end, h, n_max):
        calls = before + after
        if not all(hasattr(handle, "compiled_call") for _, handle, *_ in calls):
            return None
        try:
            function = ctypes.PyDLL(str(MASTER_LOOP)).master_step
        except (OSError, AttributeError):
            return None
        return cls(function, calls, len(before), raw, rear_x, end, h, n_max)

    def __init__(self, function, calls, before, raw, rear_x, end, h, n_max):
        function.restype = c_long
        function.argtypes = (ctypes.POINTER(_Plan), c_void_p, c_long, ctypes.POINTER(c_int))
        self._calls = [(handle, self.KINDS[kind][1]) for kind, handle, *_ in calls]
        #: Per call, the log of its instance (FmuCallError's messages are those since the step).
        self.logs = [handle.messages() for handle, _ in self._calls]
        table = (_Call * len(calls))()
        self._keep = [table, raw]
        line_index = np.arange(raw.shape[1])
        for slot, (kind, handle, *rest) in zip(table, calls):
            names, at = rest if rest else ((), ())
            if len(names) > self.MAX_VALUES:
                raise ValueError(f"{len(names)} values in one call: at most {self.MAX_VALUES}")
            code, call = self.KINDS[kind]
            address, component, refs = handle.compiled_call(call, names)
            refs = (c_uint * max(len(refs), 1))(*refs)
            at = (c_long * max(len(names), 1))(*line_index[at].tolist() if names else ())
            self._keep += [refs, at]
            slot.kind, slot.function, slot.component = code, address, component
            slot.refs, slot.count, slot.at = refs, len(names), at
        self._plan = _Plan(table, before, len(calls), rear_x, end, h, n_max)
        self._plan_ref = ctypes.byref(self._plan)
        self._lines = raw.ctypes.data
        self._line_bytes = raw.strides[0]
        self._status = c_int()
        self._status_ref = ctypes.byref(self._status)
        self._function = function

    def step(self, k, line):
        """Step k into the line ``line`` of the raw record: -1 done, -2 the run's last (as
        master_step), else the index of the call that failed (:meth:`failure`)."""
        return self._function(self._plan_ref, self._lines + line * self._line_bytes, k,
                              self._status_ref)

    def failure(self, index, first):
        """The FmuCallError of the failed call ``index``; ``first``: the number of messages
        its instance had logged before the step."""
        handle, call = self._calls[index]
        return FmuCallError(handle.name, call, self._status.value, handle.messages()[first:])


def run_in(case):
    """The flat run-in before the section [m]: the case's terrain setting, else
    TerrainProfile's default (terrain_profile.profile.DEFAULT_RUN_IN, read by
    cosim.build.source_attribute)."""
    return float(case.settings.get("terrain", {}).get(
        "run_in", source_attribute("terrain_profile.profile", "DEFAULT_RUN_IN")))


def soil_codes():
    """{soil set name: soil.set code} of WheelSoil (wheel_soil.soils.SOIL_SETS, read by
    cosim.build.source_attribute)."""
    return {name: code for code, name in
            enumerate(source_attribute("wheel_soil.soils", "SOIL_SETS"))}

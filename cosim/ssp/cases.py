"""The rover system's parameter sets: the standard cases an archive carries, the FMU
parameters of a case, and the case of a parameter set read back.
"""
import math

from cosim import cli, master, systems
from cosim.ssp.safe_xml import SspError

#: Surfaces and speeds [m/h] of the standard parameter sets.
STANDARD_SURFACES = ("flat", "smooth_mare", "rough_mare", "rough_upland",
                     "obstacle_two_side", "obstacle_one_side")
STANDARD_SPEEDS = (100.0, 200.0)
DEFAULT_SET = "rough_mare_200"


def set_name(case):
    """Name of a case's parameter set: ``<surface>_<speed in m/h>``, e.g. rough_mare_200."""
    return f"{case.surface}_{case.speed:g}"


def standard_step():
    """Communication step of the standard sets [s]: one SSP has one step, and the
    engines that run it are mostly Jacobi (libcosim, Ecos, fmpy.ssp), whose load
    expansion spans two steps where our Gauss-Seidel master's spans one
    (docs/architecture.md, "The expansion point travels with the Jacobian"): a quarter
    of the smallest default step of STANDARD_SURFACES (master.default_step). Half was
    enough before the soil remembered (issue 24); with its stiff elastic contact, on the
    default case (since the thrust's mobilisation crosses the interface, issue 26) Ecos
    and libcosim read, from the front wheel's arrival for 12 s, the RMS 58 % above our
    master at the default step, 4.1 % at half (1.25 ms), -1.9 % at a quarter (0.625 ms),
    and over the whole case at a quarter the peak 1.8 % and the RMS 0.7 % above it
    (docs/interoperability.md)."""
    return 0.25 * min(master.default_step(surface) for surface in STANDARD_SURFACES)


def standard_cases(length=10.0, seed=1, step=None, rover="planar"):
    """{set name: Case} of the standard sets: STANDARD_SURFACES x STANDARD_SPEEDS, at
    ``step`` [s] (default: standard_step()), on ``rover`` (master.ROVERS)."""
    step = standard_step() if step is None else step
    cases = [master.Case(surface=s, speed=v, length=length, seed=seed, step=step,
                         rover=rover)
             for s in STANDARD_SURFACES for v in STANDARD_SPEEDS]
    return {set_name(c): c for c in cases}


def check_case(case):
    """ValueError unless ``case`` can run: its parameters (master.Case.parameters), its
    speed in the command line's range (cli.check_speed), its seed an FMI Integer in the
    command line's range, its run within MAX_STEPS (master.check_run_size). An
    archive holds only such cases (issue 25: a negative seed, a 1e6 m section, a speed of
    1e9 m/s made archives that `check` called valid and no one could run)."""
    systems.parameters(case, master.soil_codes())
    cli.check_speed(case.speed)
    if not 0 <= case.seed <= cli.MAX_SEED:
        raise ValueError(f"seed {case.seed} is out of range: must be an integer in "
                         f"[0, {cli.MAX_SEED}] (an FMI Integer)")
    master.check_run_size(case)
    return case


def case_parameters(case):
    """{instance: {variable: value}} that the master applies for ``case`` (on its rover's
    system, cosim.systems)."""
    params = systems.parameters(case, master.soil_codes())
    params["rover"].setdefault("speed_command", case.speed * master.MPH)
    return params


def case_from_parameters(values, step, kind="planar"):
    """The Case whose parameters (:func:`case_parameters`) are ``values``.

    Parameters
    ----------
    values : dict
        {instance: {variable: value}} of one parameter set.
    step : float
        Communication step [s].
    kind : str
        The system's rover (master.ROVERS): the spatial one's sets hold the case on both
        tracks (cosim.spatial.parameters), which must agree.
    """
    values = {name: dict(v) for name, v in values.items()}
    wheels = master.WHEELS
    if kind == "spatial":
        from cosim import spatial
        wheels = spatial.WHEELS
        for terrain_name, side in spatial.TRACKS.items():
            given = values.get(terrain_name, {}).pop("track.side", None)
            if given is not None and int(given) != side:
                raise SspError(f"{terrain_name}.track.side = {given}: the spatial system's "
                               f"{terrain_name} is track {side}")
        right = values.get("terrain_right", {})
        for var in ("surface", "seed", "length"):
            if var in right and right.pop(var) != values.get("terrain", {}).get(var):
                raise SspError(f"terrain_right.{var} differs from terrain.{var}: the two "
                               "tracks are one surface")
    terrain = values.get("terrain", {})
    rover = values.get("rover", {})
    surfaces = {code: name for name, code in master.SURFACES.items()}
    missing = [f"{inst}.{var}" for inst, var in (("terrain", "surface"), ("terrain", "seed"),
                                                 ("terrain", "length"), ("rover", "speed_command"))
               if var not in values.get(inst, {})]
    if missing:
        raise SspError(f"parameter set lacks {', '.join(missing)}: a case needs the surface, "
                       "seed and length of the terrain and the rover's speed command")
    code = int(terrain.pop("surface"))
    if code not in surfaces:
        raise SspError(f"terrain.surface = {code} is not a surface code: valid codes are "
                       f"{', '.join(f'{c} {n}' for c, n in surfaces.items())}")
    command = float(rover.pop("speed_command"))
    speed = float(f"{command / master.MPH:.12g}")
    if speed * master.MPH != command:  # keep the exact command of the set
        rover["speed_command"] = command
    case = master.Case(surface=surfaces[code], speed=speed, length=float(terrain.pop("length")),
                       seed=int(terrain.pop("seed")), step=float(step), rover=kind)
    soils = {values.get(f"wheel{i}", {}).get("soil.set") for i in wheels}
    names = {code: name for name, code in master.soil_codes().items()}
    if len(soils) == 1 and None not in soils and int(next(iter(soils))) in names:
        case.soil = names[int(soils.pop())]
        for i in wheels:
            del values[f"wheel{i}"]["soil.set"]
    for i in wheels:  # the system's own setting of the wheels (a case's parameters)
        wheel = values.get(f"wheel{i}", {})
        for var, value in master.WHEEL_GROUND.items():
            if var in wheel and wheel[var] == value:
                del wheel[var]
    case.settings = {name: v for name, v in values.items() if v}
    return case


#: The speed, as a fraction of the commanded one, at which a fixed stop time still
#: covers the analysis window (the rear wheel leaving the section): the rover starts
#: at rest and its speed loop takes up the slip, so it arrives a little after the drive
#: time at the commanded speed (rough mare at 200 m/h: the window ends at 216.02 s at
#: 2.5 ms, at 216.39 s at 10 ms, against 216 s).
STOP_SPEED_FRACTION = 0.98


def nominal_stop_time(case):
    """Stop time of a case [s]: the time to drive the flat run-in and the section at
    STOP_SPEED_FRACTION of the commanded speed, rounded up to a whole second, so that it
    covers the analysis window, the front wheel's arrival on the section until the rear
    wheel (starting at x = 0) has left it (issue 26: the former drive time at the
    commanded speed ended before it). Our master runs until the rear wheel has left the
    section instead (see master.simulate), which a fixed time cannot express.
    """
    return float(math.ceil((master.run_in(case) + case.length)
                           / (STOP_SPEED_FRACTION * case.speed * master.MPH)))

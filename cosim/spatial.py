"""The spatial system: two TerrainProfile instances (the left and right wheel tracks),
six WheelSoil and one RoverSpatial, coupled as the planar system is (cosim.master:
Gauss-Seidel at a fixed communication step, the same initialization chain, the same loop
after it, cosim.master.run_loop), for ``python cosim/run.py --rover spatial``.

Wheels 1, 2, 3 are the left side's front, middle and rear, on the left track
(``terrain``, TerrainProfile's track.side 1: the centre line's profile, what the planar
rover meets); 4, 5, 6 the right side's, on the right track (``terrain_right``, track.side
2: docs/terrain.md and fmus/terrain_profile/readme.md, "Tracks"). Per wheel the planar
system's connections, and with them the wheel's lateral velocity to its soil (wheel.vy)
and the lateral force and its Jacobian back to the rover (force.y ... origin.vy); each
side's wheels leave their trace for the wheel behind on the same side.

The record names its columns as the planar one's where they mean the same (rover.chassis.az,
wheel<i>.force.z, rover.query[i].x ...), for wheels 1 to 6, with the ground under wheel i
as ``terrain.height[i]`` and ``terrain.slope[i]`` (from the track's instance), so that the
summary and the plots read either record (cosim.outputs.stats.wheels_of).
"""
import numpy as np

from cosim import master
from cosim.fmi_host import FmuCallError

WHEELS = (1, 2, 3, 4, 5, 6)
#: The terrain instance of each side and its TerrainProfile track.side.
TRACKS = {"terrain": 1, "terrain_right": 2}
INSTANCES = {"terrain": "TerrainProfile", "terrain_right": "TerrainProfile",
             **{f"wheel{i}": "WheelSoil" for i in WHEELS}, "rover": "RoverSpatial"}
#: Instances a setting may name, beyond INSTANCES: every wheel, both tracks.
GROUPS = {"wheels": tuple(f"wheel{i}" for i in WHEELS), "terrain": tuple(TRACKS)}


def side_of(i):
    """(terrain instance, its query index 1..3) of wheel i."""
    return ("terrain", i) if i <= 3 else ("terrain_right", i - 3)


def wheel_ahead(i):
    """The wheel ahead of wheel i on its side, or None for a front wheel."""
    return None if i in (1, 4) else i - 1


WHEEL_STATE = master.WHEEL_STATE + ("vy",)
WHEEL_INPUTS = (tuple(f"wheel.{s}" for s in WHEEL_STATE)
                + tuple(inp for _, inp in master.GROUND))
#: The lateral outputs of a wheel and the rover inputs they connect to, in order.
LATERAL_OUT = ("force.y", "dFy_dz", "dFy_dvx", "dFy_dvz", "dFy_dvy", "origin.vy")
LATERAL_IN = ("Fy", "dFy_dz", "dFy_dvx", "dFy_dvz", "dFy_dvy", "vy0")
WHEEL_GOT = master.WHEEL_GOT + LATERAL_OUT
WHEEL_RECORD = master.WHEEL_RECORD + ("force.y",)
ROVER_LOADS = master.ROVER_LOADS + LATERAL_IN
ROVER_INPUTS = tuple(f"wheel[{i}].{s}" for i in WHEELS for s in ROVER_LOADS)
ROVER_RECORD = (("chassis.x", "chassis.y", "chassis.z", "chassis.vx", "chassis.vy",
                 "chassis.roll", "chassis.pitch", "chassis.yaw", "chassis.az",
                 "chassis.az_peak", "chassis.ax", "chassis.ay", "rocker.left",
                 "rocker.right", "tipover.margin")
                + tuple(f"motor[{i}].torque" for i in WHEELS)
                + tuple(f"mount[{j}].{axis}" for j in range(1, master.MOUNT_SLOTS + 1)
                        for axis in ("ax", "ay", "az")))
ROVER_QUERY = tuple(f"query[{i}].x" for i in WHEELS)
ROVER_WHEEL = tuple(f"wheel[{i}].{s}" for i in WHEELS for s in WHEEL_STATE)
TERRAIN_GOT = master.TERRAIN_GOT


def connections():
    """The spatial system's connections as (from instance, variable, to instance,
    variable)."""
    links = []
    for i in WHEELS:
        wheel = f"wheel{i}"
        terrain, j = side_of(i)
        links.append(("rover", f"query[{i}].x", terrain, f"x[{j}]"))
        links += [(terrain, f"{out}[{j}]", wheel, inp) for out, inp in master.GROUND]
        links += [("rover", f"wheel[{i}].{s}", wheel, f"wheel.{s}") for s in WHEEL_STATE]
        links += [(wheel, out, "rover", f"wheel[{i}].{inp}")
                  for out, inp in zip(master.WHEEL_FORCES + master.WHEEL_ORIGIN + LATERAL_OUT,
                                      ROVER_LOADS)]
        ahead = wheel_ahead(i)
        if ahead is not None:
            links += [(f"wheel{ahead}", out, wheel, inp)
                      for out, inp in zip(master.WHEEL_TRACK, master.WHEEL_LEAD)]
    return links


def parameters(case, soil_codes):
    """{instance: {variable: value}} of ``case`` (a master.Case with rover "spatial"):
    the case's terrain on both tracks (each its track.side), its mount points (x, y, z)
    on the rover, its soil on the six wheels, then the settings, a group's ("wheels": the six wheels, "terrain": both tracks)
    before an instance's own, whatever their order."""
    case.check()
    params = {name: {} for name in INSTANCES}
    for j, (_, x, y, z) in enumerate(master.check_mounts(case.mounts, "spatial"), start=1):
        params["rover"].update({f"mount[{j}].x": x, f"mount[{j}].y": y, f"mount[{j}].z": z})
    for terrain, side in TRACKS.items():
        params[terrain].update(surface=master.SURFACES[case.surface], seed=int(case.seed),
                               length=float(case.length), **{"track.side": side})
    for i in WHEELS:
        params[f"wheel{i}"].update(master.WHEEL_GROUND)
        if case.soil is not None:
            params[f"wheel{i}"]["soil.set"] = case.soil_code(soil_codes)
    master.apply_settings(params, case.settings, GROUPS)
    return params


def record_columns():
    """Names of the recorded columns, "time" first (module docstring)."""
    cols = ["time"] + [f"rover.{n}" for n in ROVER_RECORD + ROVER_QUERY]
    cols += [f"rover.wheel[{i}].{s}" for i in WHEELS for s in ("z", "vx", "omega", "vy")]
    cols += [f"terrain.height[{i}]" for i in WHEELS] + [f"terrain.slope[{i}]" for i in WHEELS]
    cols += [f"wheel{i}.{n}" for i in WHEELS for n in WHEEL_RECORD]
    return cols


def run(case, handles, params, progress, max_time, record):
    """The spatial system's run (as cosim.master._run: the initialization chain, then
    cosim.master.run_loop); returns a master.Result."""
    rover = handles["rover"]
    terrains = [handles[name] for name in TRACKS]
    wheels = [handles[f"wheel{i}"] for i in WHEELS]
    rover_names = ROVER_RECORD + ROVER_QUERY + ROVER_WHEEL
    # the raw record line: the rover's outputs, each terrain's, then each wheel's
    n_direct = len(ROVER_RECORD) + len(ROVER_QUERY)
    n_rover = n_direct + len(ROVER_WHEEL)
    n_ground = len(TERRAIN_GOT)
    c_ground = [n_rover + n_ground * t for t in range(len(terrains))]
    n_out = len(WHEEL_GOT)
    c_wheel = [c_ground[-1] + n_ground + n_out * j for j in range(len(WHEELS))]
    width = c_wheel[-1] + n_out
    rover_out = slice(0, n_rover)
    ground_out = [slice(c, c + n_ground) for c in c_ground]
    wheel_out = [slice(c, c + n_out) for c in c_wheel]
    queries = [np.array([len(ROVER_RECORD) + i - 1 for i in WHEELS
                         if side_of(i)[0] == name]) for name in TRACKS]
    rear_x = len(ROVER_RECORD) + 2  # the left rear wheel's query (wheel 3)
    n_state = len(WHEEL_STATE)

    def ground(i):
        """Line indices of the height, the slope and their abscissa under wheel i (the
        wheel's ground inputs, master.GROUND)."""
        t, j = list(TRACKS).index(side_of(i)[0]), side_of(i)[1]
        return [c_ground[t] + TERRAIN_GOT.index(f"{out}[{j}]") for out, _ in master.GROUND]

    wheel_gather = [np.array(list(range(n_direct + n_state * (i - 1),
                                        n_direct + n_state * i)) + ground(i)) for i in WHEELS]
    forces_gather = np.array([c + WHEEL_GOT.index(name) for c in c_wheel
                              for name in master.WHEEL_FORCES + master.WHEEL_ORIGIN
                              + LATERAL_OUT])
    lead_gather = {i: np.array([c_wheel[wheel_ahead(i) - 1] + WHEEL_GOT.index(name)
                                for name in master.WHEEL_TRACK])
                   for i in WHEELS if wheel_ahead(i) is not None}
    record_pick = np.array(
        list(range(n_direct))
        + [n_direct + n_state * (i - 1) + WHEEL_STATE.index(s)
           for i in WHEELS for s in ("z", "vx", "omega", "vy")]
        + [ground(i)[0] for i in WHEELS] + [ground(i)[1] for i in WHEELS]
        + [c + WHEEL_GOT.index(name) for c in c_wheel for name in WHEEL_RECORD])

    # initialization: parameters, then rover -> terrains -> wheels in initialization mode
    params["rover"].setdefault("speed_command", case.speed * master.MPH)
    line = np.empty(width)
    try:
        for name, handle in handles.items():
            handle.enter(params[name])
        rover.exit()
        line[rover_out] = rover.getter(rover_names)()
        for terrain, at, out in zip(terrains, queries, ground_out):
            terrain.setter(tuple(f"x[{j}]" for j in (1, 2, 3)))(line[at])
            terrain.exit()
            line[out] = terrain.getter(TERRAIN_GOT)()
        for w, gather, out in zip(wheels, wheel_gather, wheel_out):
            w.setter(WHEEL_INPUTS)(line[gather])
            w.exit()
            line[out] = w.getter(WHEEL_GOT)()
        rover.setter(ROVER_INPUTS)(line[forces_gather])
    except FmuCallError as exc:
        raise ValueError(f"{exc.instance} rejected its parameters: "
                         f"{'; '.join(exc.messages) or 'no log message'}") from None

    before = [("get", rover, rover_names, rover_out)]
    for terrain, at, out in zip(terrains, queries, ground_out):
        before += [("set", terrain, ("x[1]", "x[2]", "x[3]"), at), ("step", terrain),
                   ("get", terrain, TERRAIN_GOT, out)]
    before += [("set", w, WHEEL_INPUTS, gather) for w, gather in zip(wheels, wheel_gather)]
    for i, w, out in zip(WHEELS, wheels, wheel_out):
        if i in lead_gather:
            before.append(("set", w, master.WHEEL_LEAD, lead_gather[i]))
        before += [("step", w), ("get", w, WHEEL_GOT, out)]
    after = [("set", rover, ROVER_INPUTS, forces_gather), ("step", rover)]
    return master.run_loop(case, handles["terrain"], line, before, after,
                           columns=record_columns(), record_pick=record_pick, rear_x=rear_x,
                           progress=progress, max_time=max_time, record=record)


#: The spatial rover's system (cosim.master.simulate's ``system``).
SYSTEM = master.System(INSTANCES, parameters, run, connections)

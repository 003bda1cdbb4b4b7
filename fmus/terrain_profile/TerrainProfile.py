"""TerrainProfile FMU: ground height and slope under the three wheel stations.

Parameters build the profile once, in exitInitializationMode
(:func:`terrain_profile.profile.build_profile`); every step then answers three
queries: the contact plane of a rigid rim of radius ``wheel.radius`` centred above each
query abscissa (:class:`terrain_profile.rim_envelope.RimEnvelope`, compiled where built;
0: the profile point), with the abscissa it answered at (``origin.x[i]``: where a host
gets the outputs before it sets the inputs, the Jacobi exchange, that is the abscissa
of the step before; WheelSoil's ``ground.x`` moves the plane from there).
See readme.md for the variables, surface codes and models.
"""
import ctypes
import math
from operator import itemgetter

from pythonfmu import Fmi2Slave  # noqa: F401  (pythonfmu looks for this import)

from terrain_profile.fmi_support import LunarSlave, NativeStep
from terrain_profile.profile import (CROSS_SLOPE_RAMP, DEFAULT_LENGTH, DEFAULT_RESOLUTION,
                                     DEFAULT_RUN_IN, DEFAULT_TRACK_WIDTH, MAX_CROSS_SLOPE,
                                     MAX_LENGTH, MAX_RUN_IN, MAX_SEED, MAX_TRACK_WIDTH,
                                     SURFACES, TRACKS, build_profile)
from terrain_profile.obstacles import MAX_HEIGHT, MAX_TOP_LENGTH
from terrain_profile.rim_envelope import RimEnvelope

WHEELS = (1, 2, 3)
#: (wheel, input name, height output, slope output) of every wheel station.
QUERIES = tuple((i, f"x[{i}]", f"height[{i}]", f"slope[{i}]") for i in WHEELS)
#: The echo of each query abscissa: the x[i] height[i] and slope[i] were answered at.
ORIGINS = tuple(f"origin.x[{i}]" for i in WHEELS)
#: values -> the query abscissae x[i], in the order of QUERIES.
_QUERY_INPUTS = itemgetter(*(x_name for _, x_name, _, _ in QUERIES))


class TerrainProfile(LunarSlave):
    description = ("Lunar terrain profile (PSD roughness, the paper's obstacles, landing-area "
                   "cuts): ground height and slope at three query abscissae")
    can_handle_state = True  # no state apart from the profile, rebuilt from the parameters

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        codes = ", ".join(f"{k} {v}" for k, v in SURFACES.items())
        self.parameter("surface", 0, kind=int, min=0, max=max(SURFACES),
                       description=f"surface code: {codes}")
        self.parameter("seed", 0, kind=int, min=0, max=MAX_SEED,
                       description="seed of the random phases (and of the generated landing area)")
        self.parameter("length", DEFAULT_LENGTH, unit="m", min=0.0, max=MAX_LENGTH,
                       description="length of the rough section, (0, 1e5] m; obstacle surfaces: "
                                   "section holding the obstacle, >= its base length")
        self.parameter("resolution", DEFAULT_RESOLUTION, unit="m", min=0.0,
                       max=0.5 * MAX_LENGTH,
                       description="sample spacing of the profile, (0, length/2] m; adjusted to "
                                   "length/round(length/resolution)")
        self.parameter("run_in", DEFAULT_RUN_IN, unit="m", min=0.0, max=MAX_RUN_IN,
                       description="flat run-in before the rough section starts "
                                   "(x from 0 to run_in)")
        self.parameter("obstacle.height", 0.0, unit="m", min=0.0, max=MAX_HEIGHT,
                       description="obstacle height (0 = surface default: 0.10 two-side, "
                                   "0.15 one-side)")
        self.parameter("obstacle.length", 0.0, unit="m", min=0.0, max=MAX_TOP_LENGTH,
                       description="obstacle length along x of its flat top (0 = default 0.20)")
        self.parameter("obstacle.angle", 0.0, unit="rad", min=0.0, max=math.pi / 2.0,
                       description="ramp inclination, < pi/2 (0 = default: 25 deg two-side, "
                                   "40 deg one-side)")
        self.parameter("track.side", 0, kind=int, min=0, max=max(TRACKS),
                       description="the track the profile is cut along: "
                                   + ", ".join(f"{k} {name}" for k, name in TRACKS.items())
                                   + " (left and right: the wheel tracks of the spatial "
                                     "rover; readme.md, 'Tracks')")
        self.parameter("track.width", DEFAULT_TRACK_WIDTH, unit="m", min=0.0,
                       max=MAX_TRACK_WIDTH,
                       description="distance between the left and right tracks (> 0)")
        self.parameter("track.cross_slope", 0.0, unit="rad", min=-MAX_CROSS_SLOPE,
                       max=MAX_CROSS_SLOPE,
                       description="cross slope of the section: the track at lateral "
                                   "position y (+width/2 left, -width/2 right, 0 centre) "
                                   "rises by y tan(cross_slope), coming in over the first "
                                   f"{CROSS_SLOPE_RAMP:g} m of the section")
        self.parameter("wheel.radius", 0.15, unit="m", min=0.0, max=1.0,
                       description="radius of the rigid rim whose contact plane is reported "
                                   "(the envelope of the rim over the profile); 0: the "
                                   "profile point under x[i] (default: the paper's "
                                   "300 mm wheel)")
        for i in WHEELS:
            self.input(f"x[{i}]", 0.0, unit="m",
                       description=f"query abscissa of wheel {i} (its centre)")
        for i in WHEELS:
            self.output(f"height[{i}]", unit="m", depends=(f"x[{i}]",),
                        description=f"height at x[{i}] of the plane the rim touches there")
        for i in WHEELS:
            self.output(f"slope[{i}]", unit="rad", depends=(f"x[{i}]",),
                        description=f"slope angle of that plane (of the contact normal "
                                    f"from the vertical) at x[{i}]")
        for i, name in zip(WHEELS, ORIGINS):
            self.output(name, unit="m", depends=(f"x[{i}]",),
                        description=f"x[{i}] that height[{i}] and slope[{i}] were answered "
                                    "at (a wheel's ground.x)")
        self.output("rms", unit="m", description="RMS height of the synthesized rough section")
        self._profile = None
        self._envelope = None
        # per wheel: whether a query before the start, beyond the end, has been reported
        # (shared with the compiled step, which leaves an unreported one to Python)
        self._reported = (ctypes.c_int * (2 * len(WHEELS)))()

    def build(self):
        self._profile = build_profile(
            self["surface"], self["seed"], self["length"], self["resolution"], self["run_in"],
            self["obstacle.height"], self["obstacle.length"], self["obstacle.angle"],
            self["track.side"], self["track.width"], self["track.cross_slope"])
        self._envelope = RimEnvelope(self._profile, self["wheel.radius"])

    def setup(self):
        self.build()
        self["rms"] = self._profile.rms
        self._answer_queries()

    def step(self, t, h):
        self._answer_queries()

    def feedthrough(self):
        self._answer_queries()

    def _answer_queries(self):
        values = self._values
        xs = _QUERY_INPUTS(values)
        answers = self._envelope.planes(xs)
        x_end = self._profile.x_end
        for (i, _, height_name, slope_name), origin, x, (height, slope) in zip(
                QUERIES, ORIGINS, xs, answers):
            values[height_name] = height
            values[slope_name] = slope
            values[origin] = x
            if not 0.0 <= x <= x_end:
                self._report_outside(i, x, height)

    def native_step(self):
        """The compiled envelope as the step (RimEnvelope.compiled_step): each query's
        height and slope into its outputs and its abscissa into origin.x[i], as
        _answer_queries; a query outside the
        profile that has not been reported goes to Python, which reports it."""
        compiled = self._envelope.compiled_step(self._reported)
        if compiled is None:
            return None
        first = len(QUERIES)  # the results follow the inputs: 3 per query
        written = [(first + 3 * k + j, name) for k, (_, _, height, slope) in enumerate(QUERIES)
                   for j, name in ((0, height), (1, slope))]
        written += list(enumerate(ORIGINS))  # the inputs come first in the buffer
        return NativeStep(*compiled, [x for _, x, _, _ in QUERIES], 3 * len(QUERIES), written)

    def _report_outside(self, wheel, x, height):
        """Log once per wheel and end that a query left the profile, with fmi2OK: the
        ground there is defined, the flat continuation (readme.md, "Profiles"); a host
        that treats fmi2Warning as failure (PyFMI's get_real) carries on."""
        side = "before the start" if x < 0.0 else "beyond the end"
        reported = 2 * (wheel - 1) + (x >= 0.0)
        if self._reported[reported]:
            return
        self._reported[reported] = 1
        self.log(f"x[{wheel}] = {x:g} m is outside the profile [0, "
                 f"{self._profile.x_end:g}] m ({side}): flat continuation at height "
                 f"{height:g} m, slope 0 (logged once per wheel and end)")

"""Terrain profiles for the planar rover: assembly, interpolation and fast queries.

Layout along x (m): a flat run-in at height 0 from x = 0 to ``run_in``, then the
section of ``length`` metres that carries the surface (rough, obstacle or landing-area
cut), ending at ``x_end = run_in + length``. Outside [0, x_end] the ground continues
flat at the end height (0 before the start; after the end, the section's end height:
0 except for landing-area cuts) and queries report ``inside = False`` (the FMU logs a
warning).

Samples. The section is sampled at N = round(length / resolution) equal intervals,
dx = length / N (the resolution is adjusted by less than half a sample so that the
section holds an integer number of intervals; dx is what :class:`Profile` reports).
The same grid continues backwards over the run-in to the first knot at or before
x = 0.

Blending. PSD and landing-area sections are first shifted so that they start at the
run-in height 0 (a datum shift; a periodic PSD section then also ends at 0), then
flattened towards their end heights by a raised-cosine weight w = (1 - cos(pi s/T))/2
over T = min(0.5 m, 5 % of length) at both ends (s the distance from the nearer end):
h -> h_ref + (h - h_ref) w with h_ref = 0 at the start and the end height at the end.
The section thus meets the run-in and the flat continuation with equal height and
zero slope (no step, no kink) and no ramp is added. Obstacles need no blending (the
bump starts and ends at 0) and start at the foot of the up ramp at x = run_in; the
section must be long enough to hold the whole obstacle base.

Interpolation. Between knots the height is a piecewise cubic with continuous value
and slope (C1): for PSD and landing-area sections a cubic spline through the section
samples with clamped (zero-slope) ends (C2 inside the section, follows band-limited
data closely), joined to the exactly flat run-in (zero cubics) and flat continuation
with equal height and slope 0; for flat and obstacle profiles the shape-
preserving PCHIP (Fritsch-Carlson) over the whole grid (no overshoot at the obstacle
corners, which are rounded within one sample interval of each corner). The slope
angle is atan of the cubic's derivative, so height and slope always agree.
Queries use the precomputed cubic coefficients, an O(1) index on the uniform grid
and plain float arithmetic (see benchmarks/bench_terrain.py for the cost). The
coefficients come from :mod:`terrain_profile.piecewise_cubic` (numpy alone): PCHIP as
scipy.interpolate.PchipInterpolator to the last bit, the clamped spline as
scipy.interpolate.CubicSpline to round-off.
"""
import math
from dataclasses import dataclass, field

import numpy as np
from terrain_profile import obstacles, psd, synthesis
# (imported here, not where a landing-area profile is built: a host that loads the FMU a
# second time in one process, after deleting the first extraction, such as fmpy's
# simulate_fmu, finds the package's modules only in sys.modules)
from terrain_profile.landing_area import cut_profile
from terrain_profile.piecewise_cubic import clamped_spline_slopes, hermite_coefficients, \
    pchip_slopes

#: Surface codes of the ``surface`` parameter (room for more: add a code here).
SURFACES = {0: "flat", 1: "smooth_mare", 2: "rough_mare", 3: "rough_upland",
            4: "obstacle_two_side", 5: "obstacle_one_side", 6: "landing_area"}
DEFAULT_LENGTH = 10.0       # m, the paper's road models (section 5.3)
DEFAULT_RESOLUTION = 0.05   # m, idem
#: Default flat run-in [m]: the RoverPlanar defaults put the front wheel at x = 1 m, so the
#: rover has 1 m of flat ground to settle and reach its speed.
DEFAULT_RUN_IN = 2.0
MAX_LENGTH = 1.0e5          # m
MAX_RUN_IN = 1.0e4          # m
MAX_INTERVALS = 10_000_000  # samples of run-in + section
MAX_SEED = 2 ** 31 - 1      # FMI 2.0 Integer
#: The tracks a profile can be cut along (section_heights).
TRACKS = {0: "centre", 1: "left", 2: "right"}
#: Distance between the left and right tracks [m]: rover_spatial's track.
DEFAULT_TRACK_WIDTH = 1.0
#: Largest track width [m] (landing_area.MAX_CUT_OFFSET on each side).
MAX_TRACK_WIDTH = 10.0
#: The surface whose obstacle lies under the left track only.
ONE_SIDED = "obstacle_one_side"
#: Largest cross slope [rad] (40 deg: beyond the rover's static tip-over margin, 48 deg).
MAX_CROSS_SLOPE = 0.7
#: Length over which the cross slope comes in at the section's start [m]: about the
#: rover's wheelbase (our choice).
CROSS_SLOPE_RAMP = 1.0


def track_offset(track, track_width):
    """Lateral position y of a track (TRACKS) [m]: 0 for the centre line, +-width/2
    for the left and right tracks."""
    return {"centre": 0.0, "left": 0.5 * track_width, "right": -0.5 * track_width}[TRACKS[track]]


def cross_slope_heights(s, y, cross_slope):
    """Heights [m] a cross slope adds to the track at lateral position ``y`` [m] at the
    section abscissae ``s`` [m]: y tan(cross_slope), coming in linearly over the first
    CROSS_SLOPE_RAMP of the section (0 before; the surface continues at its end height
    after the section). The ground rises to the left for a positive cross slope [rad]."""
    s = np.asarray(s, dtype=float)
    return y * math.tan(cross_slope) * np.clip(s / CROSS_SLOPE_RAMP, 0.0, 1.0)
TAPER_MAX = 0.5             # m
TAPER_FRACTION = 0.05       # of the section length


def surface_name(code):
    """Name of a surface code.

    Parameters
    ----------
    code : int
        Surface code [1], a key of :data:`SURFACES`.

    Returns
    -------
    str
        Surface name.

    References
    ----------
    docs/architecture.md, TerrainProfile table.
    """
    if isinstance(code, (bool, np.bool_)) or not isinstance(code, (int, np.integer)) \
            or code not in SURFACES:
        valid = ", ".join(f"{k} {v}" for k, v in SURFACES.items())
        raise ValueError(f"surface code {code!r} is out of range: must be one of {valid}")
    return SURFACES[code]


def _finite(value, what):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value):
        raise ValueError(f"{what} {value!r} is not a finite number")
    return float(value)


def check_grid(length, resolution, run_in):
    """Check the profile dimensions and return the number of section intervals.

    Parameters
    ----------
    length : float
        Section length [m], in (0, 1e5].
    resolution : float
        Requested sample spacing [m], in (0, length/2] (at least two intervals, so
        that the synthesis band [1/length, 1/(2 resolution)] is not empty).
    run_in : float
        Flat run-in [m], in [0, 1e4].

    Returns
    -------
    int
        N = round(length / resolution) [1].

    References
    ----------
    This project, docs/terrain.md.
    """
    length = _finite(length, "profile length")
    resolution = _finite(resolution, "resolution")
    run_in = _finite(run_in, "run-in")
    if not 0.0 < length <= MAX_LENGTH:
        raise ValueError(f"profile length {length:g} m is out of range: "
                         f"must be in (0, {MAX_LENGTH:g}] m")
    if not 0.0 < resolution <= 0.5 * length:
        raise ValueError(f"resolution {resolution:g} m is out of range: must be in "
                         f"(0, length/2] = (0, {0.5 * length:g}] m for length {length:g} m")
    if not 0.0 <= run_in <= MAX_RUN_IN:
        raise ValueError(f"run-in {run_in:g} m is out of range: must be in [0, {MAX_RUN_IN:g}] m")
    intervals = (run_in + length) / resolution
    if intervals > MAX_INTERVALS:
        raise ValueError(f"(run_in + length) / resolution = {intervals:.4g} samples is out of "
                         f"range: must be <= {MAX_INTERVALS:g} (coarser resolution or shorter "
                         "profile)")
    return round(length / resolution)


def cosine_taper(n_intervals, n_taper):
    """Raised-cosine end weights over n_taper intervals at both ends.

    Parameters
    ----------
    n_intervals : int
        Number of section intervals N [1]; the taper has N + 1 weights.
    n_taper : int
        Taper length in intervals [1], 1 <= n_taper <= N/2.

    Returns
    -------
    numpy.ndarray
        Weights w_j = (1 - cos(pi j / n_taper)) / 2 for j <= n_taper, mirrored at
        the end, 1 in between [1]; w = 0 and dw/dj = 0 at both ends.

    References
    ----------
    Tukey (tapered cosine) window; Harris, Proc. IEEE 66:51 (1978).
    """
    j = np.arange(n_intervals + 1)
    s = np.minimum(j, n_intervals - j)
    return np.where(s < n_taper, 0.5 * (1.0 - np.cos(math.pi * s / n_taper)), 1.0)


def blend_ends(heights, n_taper):
    """Flatten a section towards its end heights: h_ref + (h - h_ref) w.

    Parameters
    ----------
    heights : numpy.ndarray
        N + 1 section heights [m].
    n_taper : int
        Blend length in intervals [1], 1 <= n_taper <= N/2.

    Returns
    -------
    numpy.ndarray
        Heights [m] equal to the input's first and last values at the ends, with zero
        slope there; unchanged farther than n_taper intervals from both ends.

    References
    ----------
    Raised-cosine weights of :func:`cosine_taper`; this project (module docstring).
    """
    n_intervals = heights.size - 1
    j = np.arange(n_intervals + 1)
    ref = np.where(2 * j <= n_intervals, heights[0], heights[-1])
    return ref + (heights - ref) * cosine_taper(n_intervals, n_taper)


def taper_intervals(length, n_intervals):
    """Taper length in intervals for a section: T = min(0.5 m, 0.05 length) [1].

    Parameters
    ----------
    length : float
        Section length [m].
    n_intervals : int
        Number of section intervals [1].

    Returns
    -------
    int
        round(T / dx), at least 1 [1].

    References
    ----------
    This project (module docstring).
    """
    taper = min(TAPER_MAX, TAPER_FRACTION * length)
    return max(1, round(taper * n_intervals / length))


def section_heights(surface, seed, length, n_intervals, obstacle=None, track=0,
                    track_width=DEFAULT_TRACK_WIDTH, cross_slope=0.0):
    """Heights of the section at s_j = j length / N, j = 0 .. N (before placement), on
    one track (:data:`TRACKS`).

    The tracks: 0 the centre line (the planar rover's path); 1 and 2 the left and right
    wheel tracks of a rover whose wheel planes are ``track_width`` apart. Left is the
    centre line's profile on every surface but the landing area, so that a spatial rover's
    left wheels meet what the planar rover meets. Right: on a PSD surface the parallel
    track ``track_width`` beside it on an isotropic surface of the same PSD
    (synthesis.synthesize_track: long waves common to both tracks, short ones
    independent; the paper gives one PSD per surface and nothing across it, isotropy is
    our statement); the one-sided obstacle is not under it (flat ground), the two-sided
    one is; on the landing area both are cuts of the same generated area at
    y = +-track_width / 2 (landing_area.cut_profile).

    Parameters
    ----------
    surface : str
        Surface name (a value of :data:`SURFACES`).
    seed : int
        Seed of the random phases / landing area [1].
    length : float
        Section length [m].
    n_intervals : int
        Number of section intervals N [1].
    obstacle : Trapezoid or None
        Obstacle geometry, for the obstacle surfaces.
    track : int
        0 centre, 1 left, 2 right (above).
    track_width : float
        Distance between the left and right tracks [m] (landing area).
    cross_slope : float
        Cross slope of the section [rad] (:func:`cross_slope_heights`; 0: none).

    Returns
    -------
    numpy.ndarray
        N + 1 heights [m], starting at 0; PSD and landing surfaces blended flat at
        both ends (:func:`blend_ends`).

    References
    ----------
    :mod:`terrain_profile.synthesis` (PSD surfaces), :mod:`terrain_profile.obstacles`.
    """
    if track not in TRACKS:
        raise ValueError(f"track {track!r} is out of range: valid tracks are "
                         + ", ".join(f"{k} {name}" for k, name in TRACKS.items()))
    heights = _surface_heights(surface, seed, length, n_intervals, obstacle, track,
                               track_width)
    return heights + cross_slope_heights(np.arange(n_intervals + 1) * (length / n_intervals),
                                         track_offset(track, track_width), cross_slope)


def _surface_heights(surface, seed, length, n_intervals, obstacle, track, track_width):
    """section_heights without the cross slope."""
    dx = length / n_intervals
    if surface == "flat" or (surface == ONE_SIDED and TRACKS[track] == "right"):
        return np.zeros(n_intervals + 1)
    if surface in obstacles.DEFAULTS:
        return obstacle.heights(np.arange(n_intervals + 1) * dx)
    if surface in psd.MODELS:
        if TRACKS[track] == "right":
            period = synthesis.synthesize_track(psd.MODELS[surface], length, n_intervals,
                                                seed, track_width)
        else:
            period = synthesis.synthesize(psd.MODELS[surface], length, n_intervals, seed)
        raw = np.append(period, period[0])
    else:  # landing_area
        raw = np.asarray(cut_profile(length, dx, seed, track_offset(track, track_width)),
                         dtype=float)
        if raw.shape != (n_intervals + 1,) or not np.all(np.isfinite(raw)):
            raise ValueError(f"landing-area cut has shape {raw.shape} or non-finite heights: "
                             f"expected {n_intervals + 1} finite heights")
    return blend_ends(raw - raw[0], taper_intervals(length, n_intervals))


@dataclass(frozen=True, eq=False)
class Profile:
    """A built terrain profile with its piecewise-cubic interpolant.

    Attributes
    ----------
    surface : str
        Surface name.
    x0 : float
        First knot, at or before x = 0 [m].
    dx : float
        Knot spacing [m].
    heights : numpy.ndarray
        Heights at the knots x0 + k dx [m].
    x_end : float
        End of the profile, run_in + length [m].
    section_start : float
        Start of the section, run_in [m].
    rms : float
        RMS height of the section samples as delivered, about their mean [m].
    coefficients : tuple
        Per interval (a, b, c, d) of h = ((a t + b) t + c) t + d, t = x - x_k.
    columns : numpy.ndarray
        The same coefficients as four rows a, b, c, d (for :meth:`evaluate`, made once).
    """

    surface: str
    x0: float
    dx: float
    heights: np.ndarray
    x_end: float
    section_start: float
    rms: float
    coefficients: tuple
    columns: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "columns", np.asarray(self.coefficients).T)

    @property
    def knots(self):
        """Knot abscissae x0 + k dx [m]."""
        return self.x0 + np.arange(self.heights.size) * self.dx

    def query(self, x):
        """Ground height and slope angle at x (plain floats, for per-step use).

        Parameters
        ----------
        x : float
            Abscissa [m].

        Returns
        -------
        tuple of (float, float, bool)
            Height [m], slope angle atan(dh/dx) [rad], and whether x lies inside
            [0, x_end]. Outside, the ground continues flat at the height of the
            nearer end knot (slope 0).

        References
        ----------
        Piecewise cubic of :mod:`terrain_profile.piecewise_cubic` (module docstring).
        """
        if not 0.0 <= x <= self.x_end:
            if x < 0.0:
                return float(self.heights[0]), 0.0, False
            if x > self.x_end:
                return float(self.heights[-1]), 0.0, False
            raise ValueError(f"query abscissa {x} m is not a finite number")
        i = int((x - self.x0) / self.dx)
        last = len(self.coefficients) - 1
        if i > last:
            i = last
        t = x - (self.x0 + i * self.dx)
        a, b, c, d = self.coefficients[i]
        return ((a * t + b) * t + c) * t + d, math.atan((3.0 * a * t + 2.0 * b) * t + c), True

    def evaluate(self, x):
        """Vectorized height and slope angle at the abscissae x (for tests, export).

        Parameters
        ----------
        x : array_like
            Abscissae [m].

        Returns
        -------
        tuple of numpy.ndarray
            Heights [m] and slope angles [rad], flat continuation outside [0, x_end].

        References
        ----------
        As :meth:`query`.
        """
        x = np.asarray(x, dtype=float)
        xq = np.clip(x, 0.0, self.x_end)
        i = np.minimum(((xq - self.x0) / self.dx).astype(int), len(self.coefficients) - 1)
        t = xq - (self.x0 + i * self.dx)
        a, b, c, d = self.columns[:, i]
        height = ((a * t + b) * t + c) * t + d
        slope = np.arctan((3.0 * a * t + 2.0 * b) * t + c)
        before, after = x < 0.0, x > self.x_end
        height = np.where(before, self.heights[0], np.where(after, self.heights[-1], height))
        slope = np.where(before | after, 0.0, slope)
        return height, slope


def build_profile(surface=0, seed=0, length=DEFAULT_LENGTH, resolution=DEFAULT_RESOLUTION,
                  run_in=DEFAULT_RUN_IN, obstacle_height=0.0, obstacle_length=0.0,
                  obstacle_angle=0.0, track=0, track_width=DEFAULT_TRACK_WIDTH,
                  cross_slope=0.0):
    """Build a terrain profile from the FMU's parameters.

    Parameters
    ----------
    surface : int
        Surface code [1], see :data:`SURFACES`.
    seed : int
        Seed of the random phases (and of the landing area) [1], 0 .. 2^31 - 1.
    length : float
        Section length [m], (0, 1e5].
    resolution : float
        Sample spacing [m], (0, length/2]; adjusted to length / round(length/resolution).
    run_in : float
        Flat run-in before the section [m], [0, 1e4].
    obstacle_height, obstacle_length, obstacle_angle : float
        Obstacle height [m], top length [m] and ramp angle [rad]; 0 = surface default.
        Checked for every surface, used by the obstacle surfaces.
    track : int
        The track cut (:data:`TRACKS`; :func:`section_heights`): 0 centre (default), 1
        left, 2 right.
    track_width : float
        Distance between the left and right tracks [m], (0, MAX_TRACK_WIDTH].
    cross_slope : float
        Cross slope of the section [rad], [-MAX_CROSS_SLOPE, MAX_CROSS_SLOPE]
        (:func:`cross_slope_heights`: the left track rises, the right one falls).

    Returns
    -------
    Profile
        The profile with its interpolant.

    References
    ----------
    Module docstring; docs/terrain.md.
    """
    name = surface_name(surface)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) \
            or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"seed {seed!r} is out of range: must be an integer in [0, {MAX_SEED}]")
    n_intervals = check_grid(length, resolution, run_in)
    dims = [_finite(v, what) for v, what in ((obstacle_height, "obstacle height"),
                                              (obstacle_length, "obstacle length"),
                                              (obstacle_angle, "obstacle angle"))]
    length, run_in = float(length), float(run_in)
    obstacle = None
    if name not in obstacles.DEFAULTS:
        obstacles.overrides(*dims)
    else:
        obstacle = obstacles.resolve(name, *dims)
        if obstacle.base_length > length:
            raise ValueError(f"obstacle base length {obstacle.base_length:.4g} m exceeds the "
                             f"profile length {length:g} m: length must be >= the base "
                             "(top + 2 height / tan(angle))")
    if not (math.isfinite(track_width) and 0.0 < track_width <= MAX_TRACK_WIDTH):
        raise ValueError(f"track width {track_width!r} m is out of range: must be in "
                         f"(0, {MAX_TRACK_WIDTH:g}] m")
    if not (math.isfinite(cross_slope) and abs(cross_slope) <= MAX_CROSS_SLOPE):
        raise ValueError(f"cross slope {cross_slope!r} rad is out of range: must be in "
                         f"[-{MAX_CROSS_SLOPE:g}, {MAX_CROSS_SLOPE:g}] rad")
    section = section_heights(name, int(seed), length, n_intervals, obstacle, track,
                              float(track_width), float(cross_slope))
    dx = length / n_intervals
    n_before = math.ceil(run_in / dx - 1e-9)
    heights = np.concatenate((np.zeros(n_before), section))
    x0 = run_in - n_before * dx
    knots = x0 + np.arange(heights.size) * dx
    if name in psd.MODELS or name == "landing_area":
        curve = hermite_coefficients(knots[n_before:], section,
                                     clamped_spline_slopes(section, dx))
        c = np.concatenate((np.zeros((4, n_before)), curve), axis=1)
    else:
        c = hermite_coefficients(knots, heights, pchip_slopes(knots, heights))
    coefficients = tuple(map(tuple, c.T.tolist()))
    rms = float(np.std(section[:-1]))
    return Profile(name, x0, dx, heights, run_in + length, run_in, rms, coefficients)

"""Generate a lunar landing area and write it out: ``python -m cosim.lunar_terrain
--size 30 --resolution 0.05 --seed 1 --out DIR``.

Builds the paper's landing-area terrain (fBm base, craters, boulders;
:mod:`terrain_profile.landing_area`) and writes, into DIR, with prefix
``landing_area``:

- ``.npy``: the height grid [m], shape (ny, nx), row j at y = j dx, column i at x = i dx;
- ``.asc``: the same as an ESRI ASCII grid (rows north to south, cell centres);
- ``.obj`` and ``.stl``: a triangle mesh (two triangles per cell, normals up, metres,
  z up; binary STL), for Chrono, Gazebo or Blender;
- ``_hillshade.png``: a hillshade (sun from the north-west, 30 deg above the horizon),
  north up, as the paper's Figures 15 to 18;
- ``_craters.csv``, ``_boulders.csv``: the craters and boulders that reach the grid;
- ``.json``: the parameters, grid, counts and file list.

Exit codes: 0 done; 2 bad command line or parameter (the message says which).
"""
import csv
import json
import sys
from dataclasses import asdict
from pathlib import Path

from cosim import cli

if __name__ == "__main__":  # Ctrl-C and SIGTERM while the modules import: one line, 130
    cli.quiet_interrupts()

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "fmus") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmus"))

from cosim.outputs.staging import whole_file  # noqa: E402
from terrain_profile.landing_area import boulders, craters, mesh_export  # noqa: E402
from terrain_profile.landing_area import LandingAreaConfig, generate, grid_points  # noqa: E402

FORMATS = ("npy", "asc", "obj", "stl", "png")
PREFIX = "landing_area"
#: Hillshade light: azimuth clockwise from north and elevation above the horizon [deg].
SUN_AZIMUTH = 315.0
SUN_ELEVATION = 30.0
#: Peak memory per grid point with every format [bytes]: measured 207 MB for 601 x 601
#: points and 717 MB for 1201 x 1201 (``/usr/bin/time -f %M python -m
#: cosim.lunar_terrain --size 30|60 --resolution 0.05``), so about 470 bytes a point.
BYTES_PER_POINT = 500


def build_parser():
    defaults = LandingAreaConfig()
    parser = cli.ArgumentParser(
        prog="python -m cosim.lunar_terrain",
        description="Generate a lunar landing-area terrain (fBm base, craters, boulders; "
                    "the paper's section 4) and write heightmap, ESRI grid, OBJ/STL mesh "
                    "and hillshade.")
    parser.add_argument("--size", type=float, default=30.0,
                        help="side of the square area along x [m] (default 30: 900 m^2)")
    parser.add_argument("--size-y", type=float, default=None,
                        help="extent along y [m] (default: --size)")
    parser.add_argument("--resolution", type=float, default=0.05, help="grid spacing [m]")
    parser.add_argument("--seed", type=cli.seed, default=1,
                        help=f"random seed, 0 to {cli.MAX_SEED} (default 1)")
    parser.add_argument("--out", type=cli.folder, required=True, help="output folder")
    parser.add_argument("--hurst", type=float, default=defaults.hurst,
                        help="Hurst exponent of the fBm base, 0 < H < 1")
    parser.add_argument("--sigma", type=float, default=defaults.sigma,
                        help="RMS height increment of the base at 1 m lag [m]")
    parser.add_argument("--crater-law", default=defaults.crater_law,
                        choices=[*craters.CRATER_LAWS, "none"],
                        help="cumulative crater law of the random craters ('none': only "
                             "--known-craters)")
    parser.add_argument("--crater-min", type=float, default=defaults.crater_d_min,
                        help="smallest random crater diameter [m]")
    parser.add_argument("--crater-max", type=float, default=None,
                        help="largest random crater diameter [m] (default: shorter side)")
    parser.add_argument("--crater-shape", default=defaults.crater_shape,
                        choices=craters.SHAPE_LAWS, help="fresh crater shape law")
    parser.add_argument("--known-craters", type=Path, default=None,
                        help="CSV file of known craters with columns x, y, diameter "
                             "[, age] (m; age 0 fresh .. 3 old); header line optional")
    parser.add_argument("--boulder-law", default=defaults.boulder_law,
                        choices=[*boulders.BOULDER_LAWS, "none"],
                        help="cumulative boulder law")
    parser.add_argument("--boulder-min", type=float, default=defaults.boulder_d_min,
                        help="smallest boulder (longest dimension) [m]")
    parser.add_argument("--boulder-max", type=float, default=defaults.boulder_d_max,
                        help="largest boulder (longest dimension) [m]")
    parser.add_argument("--min-cells", type=float, default=defaults.min_cells,
                        help="smallest crater or boulder drawn, in grid cells across")
    parser.add_argument("--formats", default=",".join(FORMATS),
                        help=f"comma-separated subset of {','.join(FORMATS)} "
                             "(CSV and JSON are always written)")
    return parser


def read_known_craters(path):
    """Rows (x, y, diameter[, age]) of a CSV file; a first line that is not numeric is a header."""
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for number, row in enumerate(csv.reader(f)):
            if not row or all(not cell.strip() for cell in row):
                continue
            try:
                rows.append([float(cell) for cell in row])
            except ValueError:
                if number == 0:
                    continue
                raise ValueError(f"{path}, line {number + 1}: {row} is not numeric") from None
    return tuple(tuple(r) for r in rows)


def config_from_args(args):
    """The LandingAreaConfig of the command-line arguments."""
    known = read_known_craters(args.known_craters) if args.known_craters else ()
    return LandingAreaConfig(
        hurst=args.hurst, sigma=args.sigma,
        crater_law=None if args.crater_law == "none" else args.crater_law,
        crater_d_min=args.crater_min, crater_d_max=args.crater_max,
        crater_shape=args.crater_shape, known_craters=known,
        boulder_law=None if args.boulder_law == "none" else args.boulder_law,
        boulder_d_min=args.boulder_min, boulder_d_max=args.boulder_max,
        min_cells=args.min_cells)


def check_grid_size(size_x, size_y, resolution):
    """ValueError if the grid would not fit in the memory (cli.check_memory)."""
    nx, ny = grid_points(size_x, resolution), grid_points(size_y, resolution)
    cli.check_memory(nx * ny * BYTES_PER_POINT, f"a grid of {nx} x {ny} points",
                     "use a coarser --resolution or a smaller --size")


def write_hillshade(path, heights, resolution):
    """Grey hillshade PNG of a height grid, north up (matplotlib LightSource)."""
    from matplotlib.colors import LightSource
    from matplotlib.image import imsave

    north_up = heights[::-1]
    shade = LightSource(azdeg=SUN_AZIMUTH, altdeg=SUN_ELEVATION).hillshade(
        north_up, vert_exag=1.0, dx=resolution, dy=resolution)
    imsave(path, shade, cmap="gray", vmin=0.0, vmax=1.0)


def write_table(path, columns):
    """CSV file with a header line from a dict of equal-length columns."""
    names = list(columns)
    with open(path, "w", newline="", encoding="ascii") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerows(zip(*(np.asarray(columns[n]).tolist() for n in names)))


def crater_columns(crater_set):
    return {"x_m": crater_set.x, "y_m": crater_set.y, "diameter_m": crater_set.diameter,
            "depth_m": crater_set.depth, "rim_height_m": crater_set.rim_height,
            "rim_width_m": crater_set.rim_width,
            "age": [craters.AGE_CLASSES[a] for a in crater_set.age]}


def boulder_columns(boulder_set):
    return {"x_m": boulder_set.x, "y_m": boulder_set.y, "length_m": boulder_set.length,
            "width_m": boulder_set.width, "height_m": boulder_set.height,
            "yaw_rad": boulder_set.yaw,
            "shape": [boulders.SHAPES[s] for s in boulder_set.shape]}


def write_all(area, out, formats, config, seed):
    """Write the chosen formats plus the CSV tables and the JSON summary; return the file names."""
    out.mkdir(parents=True, exist_ok=True)
    files = []

    def target(suffix):
        files.append(PREFIX + suffix)
        return whole_file(out / (PREFIX + suffix))

    if "npy" in formats:
        with target(".npy") as path:
            np.save(path, area.heights)
    if "asc" in formats:
        with target(".asc") as path:
            mesh_export.write_esri_ascii(path, area.heights, area.resolution, area.x0,
                                         area.y0)
    if "obj" in formats or "stl" in formats:
        vertices, faces = mesh_export.grid_mesh(area.heights, area.resolution, area.x0, area.y0)
        if "obj" in formats:
            with target(".obj") as path:
                mesh_export.write_obj(path, vertices, faces)
        if "stl" in formats:
            with target(".stl") as path:
                mesh_export.write_stl(path, vertices, faces)
    if "png" in formats:
        with target("_hillshade.png") as path:
            write_hillshade(path, area.heights, area.resolution)
    with target("_craters.csv") as path:
        write_table(path, crater_columns(area.craters))
    with target("_boulders.csv") as path:
        write_table(path, boulder_columns(area.boulders))
    ny, nx = area.heights.shape
    summary = {
        "seed": seed, "config": asdict(config),
        "grid": {"nx": nx, "ny": ny, "resolution_m": area.resolution, "x0_m": area.x0,
                 "y0_m": area.y0, "height_min_m": float(area.heights.min()),
                 "height_max_m": float(area.heights.max()),
                 "height_rms_m": float(area.heights.std())},
        "craters": len(area.craters), "boulders": len(area.boulders),
        "diameter_limits_m": area.diameter_limits, "files": files + [PREFIX + ".json"],
    }
    with whole_file(out / (PREFIX + ".json")) as path:
        path.write_text(json.dumps(summary, indent=2) + "\n")
    return summary["files"]


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    cli.interrupts_raise()
    formats = {f.strip() for f in args.formats.split(",") if f.strip()}
    if not formats <= set(FORMATS):
        parser.error(f"--formats {args.formats!r}: each must be one of {', '.join(FORMATS)}")
    try:
        config = config_from_args(args)
        size_y = args.size if args.size_y is None else args.size_y
        check_grid_size(args.size, size_y, args.resolution)
        cli.writable_folder(args.out)
        area = generate(args.size, size_y, args.resolution, args.seed, config)
        files = write_all(area, args.out, formats, config, args.seed)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # writing (a full disk ...): the files written are whole
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM (cli.quiet_interrupts)
        return cli.files_interrupted()
    ny, nx = area.heights.shape
    print(f"landing area {nx} x {ny} points at {args.resolution} m: {len(area.craters)} "
          f"craters, {len(area.boulders)} boulders; wrote {', '.join(files)} to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

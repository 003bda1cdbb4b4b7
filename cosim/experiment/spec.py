"""Experiment specifications: a TOML file that names factors and their levels; the runs
are the full factorial of the levels.

::

    [experiment]
    name = "paper_study"          # default: the file name without .toml
    description = "..."
    backend = "fmi"               # "fmi" (the built FMUs, default) or "direct" (in-process)
    outputs = "all"               # per run: "all" (default), "data" (no plots), "summary"
    timeseries = "csv"            # the time series file: "csv" (default), "parquet", "both"
    mounts = ["payload=0.2,0.3"]  # mount points of every run (cosim/run.py --mount): their
                                  # environment, and the report's P95/50 envelope
    max_runs = 1000               # refuse a larger factorial (default 10000)

    [fixed]                       # values shared by every run
    length = 10.0                 # m
    "rover.step.internal" = 0.0005

    [factors]                     # the full factorial, in the order written: last varies fastest
    surface = ["smooth_mare", "rough_mare", "rough_upland"]
    speed = [100.0, 200.0]        # m/h
    seed = { first = 1, last = 8 } # an inclusive integer range
    "wheels.soil.c" = [100.0, 170.0]

Names are the fields of ``cosim.master.Case`` (surface, speed [m/h], length [m], seed,
step [s], soil, rover, exchange) or ``INSTANCE.VARIABLE`` for any FMU parameter, INSTANCE being terrain,
wheel1, wheel2, wheel3, wheels (all three wheels) or rover. FMU parameter names must be
quoted keys: an unquoted dotted key makes nested tables in TOML.

Every run has a key: the SHA-256 of its canonical parameters (numbers as floats, keys
sorted) and backend, so the same run has the same key whatever spec it comes from.
"""
import dataclasses
import difflib
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser from PyPI (see pyproject.toml)
    import tomli as tomllib

from cosim import cli, master, spatial, systems
from cosim.cli import MAX_SEED, check_speed
from cosim.outputs.run_summary import OUTPUTS
from cosim.outputs.time_series import TIMESERIES, check_timeseries
from cosim.runs import (RESERVED, Run, canonical, is_number, parse_mount, run_key,
                        with_mounts)

CASE_FIELDS = ("surface", "speed", "length", "seed", "step", "soil", "rover", "exchange")
#: The instances a setting may name: the planar system's, the spatial one's (cosim.spatial),
#: and the groups ("wheels": every wheel of the run's system).
GROUP_INSTANCES = tuple(dict.fromkeys([name for s in systems.SYSTEMS.values()
                                       for name in s.instances] + ["wheels"]))
WHEEL_INSTANCES = tuple(f"wheel{i}" for i in spatial.WHEELS)
BACKENDS = ("fmi", "direct")
DEFAULT_MAX_RUNS = 10_000
TABLES = ("experiment", "fixed", "factors")
EXPERIMENT_KEYS = ("name", "description", "backend", "max_runs", "outputs", "timeseries",
                   "mounts")
_CASE_DEFAULTS = {f.name: f.default for f in dataclasses.fields(master.Case)
                  if f.name in CASE_FIELDS}


class SpecError(ValueError):
    """A bad experiment specification; the message names the entry and what is wrong."""


@dataclass(frozen=True)
class Factor:
    """A factor: its name and its levels (a tuple or a range)."""
    name: str
    levels: object


@dataclass(frozen=True)
class Spec:
    """A parsed, checked experiment specification."""
    name: str
    description: str
    backend: str
    max_runs: int
    fixed: dict
    factors: tuple
    text: str = ""
    outputs: str = "all"
    timeseries: str = "csv"
    mounts: tuple = ()

    @property
    def n_runs(self):
        return math.prod(len(f.levels) for f in self.factors)

    def runs(self):
        """The runs of the full factorial, last factor varying fastest (a generator)."""
        names = [f.name for f in self.factors]
        for levels in itertools.product(*(f.levels for f in self.factors)):
            values = dict(self.fixed)
            values.update(zip(names, levels))
            parameters = self._parameters(values)
            yield Run(parameters, self.backend, run_key(parameters, self.backend))

    def keys(self):
        """The runs' keys, in the order of :meth:`runs` (a generator: no Run is made)."""
        names = [f.name for f in self.factors]
        for levels in itertools.product(*(f.levels for f in self.factors)):
            values = dict(self.fixed)
            values.update(zip(names, levels))
            yield run_key(self._parameters(values), self.backend)

    def case_combinations(self):
        """The parameters of one run per combination of the levels of the factors that
        are case fields other than the seed, every other factor at its first level: what
        the cases' checks depend on (CaseRunner.check), without the whole factorial (a
        Monte Carlo's seeds)."""
        varying = [f for f in self.factors if f.name in CASE_FIELDS and f.name != "seed"]
        base = dict(self.fixed)
        base.update({f.name: f.levels[0] for f in self.factors})
        for levels in itertools.product(*(f.levels for f in varying)):
            values = dict(base)
            values.update(zip((f.name for f in varying), levels))
            yield self._parameters(values)

    def _parameters(self, values):
        """run_parameters of ``values``, with the spec's mount points (runs.with_mounts,
        as cosim/run.py's)."""
        return with_mounts(run_parameters(values), self.mounts)

    def values_of(self, name):
        """Every value the spec gives ``name`` (fixed or levels); empty if it gives none."""
        if name in self.fixed:
            return [self.fixed[name]]
        for factor in self.factors:
            if factor.name == name:
                return list(factor.levels)
        return []

    def names(self):
        return list(self.fixed) + [f.name for f in self.factors]


def split_name(name):
    """("case", field) or ("setting", instance, variable); SpecError for anything else."""
    if name in CASE_FIELDS:
        return ("case", name)
    instance, dot, variable = name.partition(".")
    if dot and variable and instance in GROUP_INSTANCES:
        field = RESERVED.get((instance, variable))
        if field == "mount":
            raise SpecError(f"{name!r} is set by [experiment] mounts: use mounts = "
                            "[\"NAME=X,Z\"] instead")
        if field is not None:
            raise SpecError(f"{name!r} is set by the case field {field!r}: use {field!r} "
                            "instead")
        return ("setting", instance, variable)
    hint = difflib.get_close_matches(name, CASE_FIELDS, n=1)
    hint = f" (did you mean {hint[0]!r}?)" if hint else ""
    raise SpecError(f"unknown name {name!r}{hint}: valid names are {', '.join(CASE_FIELDS)}"
                    f", or INSTANCE.VARIABLE for an FMU parameter with INSTANCE one of "
                    f"{', '.join(GROUP_INSTANCES)}")


def check_value(name, value):
    """The value, normalised (speed, length and step as float); SpecError if invalid."""
    kind = split_name(name)
    if kind[0] == "setting":
        if not is_number(value) or not math.isfinite(value):
            raise SpecError(f"value {value!r} is not a finite number")
        return value
    if name in ("surface", "soil", "rover", "exchange"):
        if not isinstance(value, str):
            raise SpecError(f"value {value!r} is not a string")
        if name == "exchange" and value not in master.EXCHANGES:
            raise SpecError(f"unknown exchange {value!r}: valid exchanges are "
                            f"{', '.join(master.EXCHANGES)}")
        if name == "rover" and value not in master.ROVERS:
            raise SpecError(f"unknown rover {value!r}: valid rovers are "
                            f"{', '.join(master.ROVERS)}")
        if name == "surface" and value not in master.SURFACES:
            raise SpecError(f"unknown surface {value!r}: valid surfaces are "
                            f"{', '.join(master.SURFACES)}")
        return value
    if name == "seed":
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= MAX_SEED:
            raise SpecError(f"seed {value!r} is out of range: must be an integer in "
                            f"[0, {MAX_SEED}]")
        return value
    if not is_number(value):
        raise SpecError(f"value {value!r} is not a number")
    try:
        if name == "speed":
            check_speed(float(value))
        master.Case(**{name: float(value)}).parameters({})
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    return float(value)


def _levels(name, raw):
    """The levels of one factor from its TOML value."""
    if isinstance(raw, dict):
        if set(raw) != {"first", "last"}:
            raise SpecError(f"factor {name!r}: a range is {{ first = INTEGER, last = INTEGER }}"
                            f", got keys {sorted(raw)}")
        first, last = raw["first"], raw["last"]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (first, last)):
            raise SpecError(f"factor {name!r}: range bounds must be integers, got "
                            f"first = {first!r}, last = {last!r}")
        levels = range(first, last + 1)
        if not levels:
            raise SpecError(f"factor {name!r} has no levels: range first = {first} > "
                            f"last = {last}")
        for value in (levels[0], levels[-1]):  # a range is checked by its ends
            _check_level(name, value)
        return levels
    if not isinstance(raw, list):
        raise SpecError(f"factor {name!r}: levels must be a list or a range "
                        f"{{ first = ..., last = ... }}, got {raw!r}")
    if not raw:
        raise SpecError(f"factor {name!r} has no levels (empty list)")
    levels = tuple(_check_level(name, v) for v in raw)
    seen = set()
    for value in levels:
        if canonical(value) in seen:
            raise SpecError(f"factor {name!r} lists the level {value!r} twice")
        seen.add(canonical(value))
    return levels


def _check_not_dotted(name, value):
    """SpecError with a hint for an unquoted dotted key (TOML makes it a nested table)."""
    if name in GROUP_INSTANCES and isinstance(value, dict):
        raise SpecError(f"{name!r} is a table: write an FMU parameter as a quoted key, e.g. "
                        f"\"{name}.VARIABLE\" = ... (an unquoted dotted key makes nested "
                        "tables in TOML)")


def _check_level(name, value):
    try:
        return check_value(name, value)
    except SpecError as exc:
        raise SpecError(f"factor {name!r}, level {value!r}: {exc}") from None


def _check_overlap(names):
    """SpecError if "wheels.V" and "wheel<i>.V" both appear (which would win is unclear)."""
    settings = {(split_name(n)[1], split_name(n)[2]) for n in names
                if split_name(n)[0] == "setting"}
    for instance, variable in settings:
        if instance in WHEEL_INSTANCES and ("wheels", variable) in settings:
            raise SpecError(f"'wheels.{variable}' and '{instance}.{variable}' both set "
                            f"{variable!r} on {instance}: give only one")


def check_name(name):
    """The experiment's name, which names its default output folder
    (results/experiments/<name>): SpecError unless it is a plain folder name (issue 25:
    ``../../..`` or an absolute name wrote outside results/experiments, ``""`` into it)."""
    if not (isinstance(name, str) and re.fullmatch(r"\w[\w .+-]*", name)
            and name.strip() == name):
        raise SpecError(f"[experiment] name {name!r} is not a plain folder name: give "
                        "letters, digits, '_', '-', '+', '.' or spaces, starting with a "
                        "letter, digit or '_' (it names the output folder "
                        "results/experiments/<name>)")
    return name


def parse(text, name="experiment", max_runs=None):
    """Spec from TOML text. ``max_runs`` (if given) overrides the spec's limit."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"not valid TOML: {exc}") from None
    _check_keys("table", data, TABLES)
    head = data.get("experiment", {})
    _check_keys("[experiment] key", head, EXPERIMENT_KEYS)
    backend = head.get("backend", "fmi")
    if backend not in BACKENDS:
        raise SpecError(f"[experiment] backend {backend!r} is unknown: valid backends are "
                        f"{', '.join(BACKENDS)}")
    outputs = head.get("outputs", "all")
    if outputs not in OUTPUTS:
        raise SpecError(f"[experiment] outputs {outputs!r} is unknown: valid are "
                        f"{', '.join(OUTPUTS)}")
    timeseries = head.get("timeseries", "csv")
    if timeseries not in TIMESERIES:
        raise SpecError(f"[experiment] timeseries {timeseries!r} is unknown: valid are "
                        f"{', '.join(TIMESERIES)}")
    if "timeseries" in head and outputs == "summary":
        raise SpecError("[experiment] timeseries names the time series file, which outputs "
                        "= \"summary\" does not write")
    try:
        check_timeseries(timeseries)
    except ValueError as exc:
        raise SpecError(f"[experiment] {exc}") from None
    raw_mounts = head.get("mounts", [])
    if not isinstance(raw_mounts, list) or not all(isinstance(m, str) for m in raw_mounts):
        raise SpecError(f"[experiment] mounts {raw_mounts!r}: a list of \"NAME=X,Z\" strings")
    try:
        mounts = master.check_mounts([parse_mount(text) for text in raw_mounts])
    except ValueError as exc:
        raise SpecError(f"[experiment] mounts: {exc}".replace("--mount ", "")) from None
    limit = head.get("max_runs", DEFAULT_MAX_RUNS) if max_runs is None else max_runs
    if not isinstance(limit, int) or isinstance(limit, bool) or limit < 1:
        raise SpecError(f"max_runs {limit!r} is out of range: must be an integer >= 1")
    fixed = {}
    for key, value in data.get("fixed", {}).items():
        try:
            _check_not_dotted(key, value)
            split_name(key)
            fixed[key] = check_value(key, value)
        except SpecError as exc:
            raise SpecError(f"[fixed] {key!r}: {exc}") from None
    factors = []
    for key, raw in data.get("factors", {}).items():
        if key in fixed:
            raise SpecError(f"{key!r} is both in [fixed] and in [factors]: give it once")
        try:
            _check_not_dotted(key, raw)
            split_name(key)
        except SpecError as exc:
            raise SpecError(f"[factors]: {exc}") from None
        factors.append(Factor(key, _levels(key, raw)))
    _check_overlap(list(fixed) + [f.name for f in factors])
    spec = Spec(name=check_name(head.get("name", name)), description=head.get("description", ""),
                backend=backend, max_runs=limit, fixed=fixed, factors=tuple(factors),
                text=text, outputs=outputs, timeseries=timeseries, mounts=mounts)
    if spec.n_runs > limit:
        sizes = " x ".join(f"{len(f.levels)} {f.name}" for f in spec.factors)
        raise SpecError(f"the spec has {spec.n_runs} runs ({sizes}), more than the maximum "
                        f"of {limit}: reduce the levels or raise max_runs (in [experiment] "
                        "or with --max-runs)")
    return spec


def load(path, max_runs=None):
    """Spec from a TOML file; SpecError names the file."""
    path = Path(path)
    try:
        # utf-8-sig: an editor's byte-order mark is not TOML (issue 25: "Invalid
        # statement (line 1, column 1)")
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SpecError(f"spec {str(path)!r} is not UTF-8 text: {exc.reason} at byte "
                        f"{exc.start}") from None
    except OSError as exc:
        raise SpecError(f"cannot read spec {str(path)!r}: {exc.strerror or exc}") from None
    try:
        return parse(text, name=path.stem, max_runs=max_runs)
    except SpecError as exc:
        raise SpecError(f"{path}: {exc}") from None


def _check_keys(what, table, valid):
    if not isinstance(table, dict):
        raise SpecError(f"{what} must be a table, got {table!r}")
    for key in table:
        if key not in valid:
            raise SpecError(f"unknown {what} {key!r}: valid are {', '.join(valid)}")


def run_parameters(values):
    """master.Case fields (defaults for those not given; the step, where not given, is
    the surface's default_step, so that a run is recorded with the step it ran at) from
    {name: value}."""
    parameters = dict(_CASE_DEFAULTS)
    settings = {}
    for name, value in values.items():
        kind = split_name(name)
        if kind[0] == "case":
            parameters[name] = value
        else:
            settings.setdefault(kind[1], {})[kind[2]] = value
    parameters["settings"] = settings
    if parameters["step"] is None:
        parameters["step"] = master.default_step(parameters["surface"])
    if parameters["rover"] == "planar":  # a planar run keeps the key it had before the
        del parameters["rover"]          # spatial rover (runs.with_rover)
    if parameters["exchange"] == "gauss-seidel":  # runs.with_exchange
        del parameters["exchange"]
    return parameters


def check_against_model(spec, parameters, soils):
    """SpecError for a soil or FMU parameter the model does not have.

    Parameters
    ----------
    spec : Spec
    parameters : dict
        {FMU name: {parameter name: FMI type name ("Real", "Integer", ...)}} of the FMUs
        of every rover the spec runs.
    soils : collection of str
        Valid soil set names.
    """
    for soil in spec.values_of("soil"):
        if soil not in soils:
            raise SpecError(f"soil {soil!r}: unknown soil set, valid are {', '.join(soils)}")
    rovers = spec.values_of("rover") or ["planar"]
    for name in spec.names():
        kind = split_name(name)
        if kind[0] != "setting":
            continue
        _, instance, variable = kind
        for rover in rovers:
            instances = systems.SYSTEMS[rover].instances
            if instance != "wheels" and instance not in instances:
                raise SpecError(f"{name!r}: the {rover} rover's system has no instance "
                                f"{instance!r}; its instances are "
                                f"{', '.join(list(instances) + ['wheels'])}")
            fmu = instances["wheel1" if instance == "wheels" else instance]
            known = parameters[fmu]
            if variable not in known:
                hint = difflib.get_close_matches(variable, known, n=1)
                hint = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise SpecError(f"{name!r}: {fmu} has no parameter {variable!r}{hint}; "
                                f"its parameters are {', '.join(sorted(known))}")
        if known[variable] == "Integer":
            for value in spec.values_of(name):
                try:
                    cli.check_fmi_integer(f"{fmu}.{variable}", value)
                except ValueError as exc:
                    raise SpecError(f"{name!r}: {exc}") from None

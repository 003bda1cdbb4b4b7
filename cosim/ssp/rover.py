"""The rover system of an SSP archive: checked to be the system the master runs, its
parameter sets read as cases, run with the master on the archive's FMUs.
"""
import tempfile

from cosim import master, spatial, systems
from cosim.ssp.cases import case_from_parameters, check_case
from cosim.ssp.read import read_ssp
from cosim.ssp.safe_xml import SspError


def check_rover_system(system):
    """The rover of the SSP's system (master.ROVERS: "planar", cosim.master's system, or
    "spatial", cosim.spatial's); SspError unless it is one of them, instances and
    connections."""
    models = {inst: fmu.model for inst, fmu in system.components.items()}
    rover = next((r for r, s in systems.SYSTEMS.items() if models == s.instances), None)
    if rover is None:
        raise SspError(f"{system.path.name} is not the rover system: its components are "
                       f"{models}, the master needs {master.INSTANCES} (or the spatial "
                       f"rover's {spatial.INSTANCES})")
    links = systems.SYSTEMS[rover].connections()
    missing = set(links) - set(system.connections)
    extra = set(system.connections) - set(links)
    if missing or extra:
        first = sorted(missing or extra)[0]
        raise SspError(f"{system.path.name} is not the rover system: connection "
                       f"{first[0]}.{first[1]} -> {first[2]}.{first[3]} is "
                       f"{'missing' if missing else 'not part of it'}")
    return rover


def load_case(path, parameter_set=None):
    """(SspSystem, set name, master.Case) of parameter set ``parameter_set`` of an SSP.

    ``parameter_set`` None: the set the system binds (the default case).
    """
    system = read_ssp(path)
    rover = check_rover_system(system)
    name = parameter_set
    if name is None:
        if len(system.bound) != 1 or system.bound[0] is None:
            raise SspError(f"{system.path.name} binds no single parameter set at the system "
                           f"level: choose one of {', '.join(system.names)}")
        name = system.bound[0]
    if system.step is None:
        raise SspError(f"{system.path.name} gives no communication step (DefaultExperiment "
                       "annotation osp:FixedStepAlgorithm baseStepSize)")
    case = case_from_parameters(system.parameters(name), system.step, rover)
    try:
        check_case(case)
    except ValueError as exc:
        raise SspError(f"parameter set {name!r}: {exc}") from None
    return system, name, case


def simulate_case(system, case, workdir=None, progress=None, max_time=None, record=None):
    """Run ``case`` with the master on the FMUs of ``system`` (an SspSystem of the rover
    system); returns a master.Result. The FMUs are extracted into a temporary folder
    inside ``workdir`` (default: the system's temporary folder), removed afterwards;
    ``progress``, ``max_time`` [s] and ``record`` are those of master.simulate."""
    with tempfile.TemporaryDirectory(prefix="ssp_", dir=workdir) as folder:
        backend = master.FmiBackend(system.extract_fmus(folder))
        return systems.simulate(case, backend, progress=progress, max_time=max_time,
                                record=record)


def simulate_ssp(path, parameter_set=None, workdir=None, progress=None, max_time=None,
                 exchange="gauss-seidel"):
    """Run parameter set ``parameter_set`` of an SSP (:func:`load_case`) with the master
    (:func:`simulate_case`) in its exchange ``exchange`` (master.EXCHANGES: the
    master's choice, not the archive's); returns (set name, master.Result)."""
    system, name, case = load_case(path, parameter_set)
    case.exchange = exchange
    return name, simulate_case(system, case, workdir, progress, max_time)

"""The system a case runs, by its rover (master.Case.rover): the planar rover's
(cosim.master) or the spatial one's (cosim.spatial). The commands that take either rover
call these; cosim.master knows only the planar system (cosim.spatial builds on it)."""
from cosim import master, spatial

#: {rover: its system}.
SYSTEMS = {"planar": master.PLANAR, "spatial": spatial.SYSTEM}


def system_of(case):
    """The master.System of ``case``'s rover; ValueError for an unknown rover."""
    if case.rover not in SYSTEMS:
        raise ValueError(f"unknown rover {case.rover!r}: valid rovers are "
                         f"{', '.join(master.ROVERS)}")
    return SYSTEMS[case.rover]


def parameters(case, soil_codes):
    """{instance: {variable: value}} of ``case`` on its rover's system."""
    return system_of(case).parameters(case, soil_codes)


def simulate(case, backend=None, progress=None, max_time=None, record=None):
    """cosim.master.simulate of ``case`` on its rover's system."""
    return master.simulate(case, backend, progress, max_time, record, system_of(case))

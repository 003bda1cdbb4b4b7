"""The summary's sinkage_past_vanes_s: the time a wheel ran deeper than its vanes,
outside the wheel-soil model's range, with the vane height of the settings."""
import numpy as np

from cosim import master
from cosim.outputs import run_summary


def deep_result(settings=None):
    """100 steps of 10 ms; wheel 2 sinks to 25 mm during steps 40..49, wheel 3 to 15 mm."""
    n = 100
    columns = master.record_columns()
    data = np.zeros((n, len(columns)))
    data[:, 0] = np.arange(n) * 0.01
    data[:, columns.index("rover.query[1].x")] = 1.0   # every row in the analysis window
    sinkage = np.full((n, 3), 0.005)
    sinkage[40:50, 1] = 0.025
    sinkage[60:80, 2] = 0.015
    for i in master.WHEELS:
        data[:, columns.index(f"wheel{i}.sinkage")] = sinkage[:, i - 1]
    case = master.Case(surface="flat", step=0.01, settings=settings or {})
    return master.Result(case, columns, data, 0.0, 10.0)


def past_vanes(settings=None):
    return run_summary.summary(deep_result(settings))["sinkage_past_vanes_s"]


def test_time_past_the_vanes_counts_the_steps_any_wheel_is_deeper_than_its_vanes():
    # the default 20 mm vanes: wheel 2's ten steps
    assert past_vanes() == 0.1
    # 12 mm vanes on every wheel: wheel 2's ten and wheel 3's twenty steps
    assert past_vanes({"wheels": {"vane.height": 0.012}}) == 0.3
    # the wheel's own setting first; a smooth rim has no vanes to pass
    assert past_vanes({"wheels": {"vane.height": 0.012}, "wheel3": {"vane.height": 0.03}}) == 0.1
    assert past_vanes({"wheel2": {"vane.count": 0}}) == 0.0

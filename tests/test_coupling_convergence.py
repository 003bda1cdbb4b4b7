"""Acceptance of the coupled system through master.simulate: at the default
communication step (2.5 ms) a flat run is stable over the full 10 m and holds the
commanded vehicle speed, the middle and rear wheels run in the front wheel's rut, and
halving the step changes the centroid acceleration's RMS by less than 5 % on rough mare
(docs/architecture.md, "Why the soil force's linearization crosses the interface" and
"The soil remembers"; fmus/rover_planar/readme.md, "Drive and speed control").

The in-process runs come first: after the FMI backend has loaded the FMUs, their
resource copies of the packages shadow the source packages, and the in-process backend
cannot import the FMU classes any more (reported; cosim/master.py is not this file's).

Start-up, excluded from every figure here: the first 20 s, in which the rover settles
from its set-down start, the vehicle speed loop takes up the slip, and the middle and
rear wheels pass the start craters of the wheels ahead (at 9 and 18 s: the soil
remembers them).
"""
import numpy as np
import pytest

from cosim import analysis, master

START_UP = 20.0          # s
V_200 = 200.0 * master.MPH


def after_start_up(result, name):
    return result[name][result["time"] >= START_UP]


def az_figures(result):
    """(peak |chassis.az|, RMS chassis.az) after start-up [m/s2]."""
    az = after_start_up(result, "rover.chassis.az")
    return float(np.max(np.abs(az))), float(np.sqrt(np.mean(az ** 2)))


def window_peak(result, window=0.02):
    """Peak of the means of chassis.az over fixed windows of absolute time after start-up
    [m/s2] (cosim.analysis.window_means): the same stretches of time at every step."""
    t = after_start_up(result, "time")
    az = after_start_up(result, "rover.chassis.az")
    return analysis.peak(analysis.window_means(t, az, result.case.step, window)[1])


def test_wheel_spin_control_alone_runs_slow_by_the_slip():
    """speed_control.mode = 0: the spin follows v / r, so the vehicle is slow by the slip
    (the contrast to the tests below; within 2 %: the rolling radius of the vaned wheel,
    the contact radius, is up to 3.1 % below r)."""
    case = master.Case(surface="flat", length=2.0,
                       settings={"rover": {"speed_control.mode": 0}})
    result = master.simulate(case, master.DirectBackend())
    mean = np.mean(after_start_up(result, "rover.chassis.vx"))
    slip = np.mean(after_start_up(result, "wheel2.slip"))
    assert mean == pytest.approx(V_200 * (1.0 - slip), rel=0.02)
    # 0.8 % since the middle and rear wheels run in the front wheel's rut (issue 24)
    assert slip > 0.005 and mean < V_200 * (1.0 - 0.5 * slip)


def halving_runs(surface, length):
    """The runs at the surface's default step and at half of it, in process (the FMI
    layer changes nothing: tests/test_master.py compares the two backends)."""
    step = master.default_step(surface)
    runs = []
    for h in (step, 0.5 * step):
        result = master.simulate(master.Case(surface=surface, length=length, step=h),
                                 master.DirectBackend())
        assert result.complete
        runs.append(result)
    return runs


def halving_figures(surface, length):
    """((peak, RMS) at the surface's default step, (peak, RMS) at half of it)."""
    return [az_figures(result) for result in halving_runs(surface, length)]


def test_halving_the_default_step_changes_the_rms_acceleration_by_less_than_5_percent():
    """Rough mare (the default case), 3 m (52 s after start-up: some 30 vane passages of
    each wheel and the terrain's roughness): the RMS within 5 % (2.5 / 1.25 ms:
    0.134 / 0.136 m/s2). The peak of the step means is the extreme of many vane strikes on
    the elastic soil (the contact mode near 30 Hz), which a shorter step resolves more
    sharply: within 40 % (0.85 / 0.89 m/s2, docs/results.md, "Communication step")."""
    assert master.Case().step == master.DEFAULT_STEP == 0.0025
    (peak, rms), (peak_half, rms_half) = halving_figures("rough_mare", 3.0)
    assert rms_half == pytest.approx(rms, rel=0.05)
    assert peak_half == pytest.approx(peak, rel=0.4)
    assert rms > 0.01   # there is something to compare (m/s2)


def test_one_sided_obstacle_at_the_default_step():
    """The 150 mm, 40 deg ramp (the whole obstacle within 2 m), 2.5 / 1.25 ms: the RMS
    within 10 % (0.405 / 0.428 m/s2) and the peak of the means over fixed 20 ms windows
    within 10 % (2.45 / 2.49 m/s2). The largest step mean, where a wheel rolls off the
    ramp's foot onto the flat (the rim's contact plane turns within one step, the load
    jumps, the elastic soil rings at its contact mode), is not converged: 7.88 / 11.73
    m/s2 (+49 %: since the wheel's own memory is the tip circle's depth it unloads
    elastically at every lift; docs/results.md, "Communication step"); it only has to
    show the obstacle."""
    assert master.Case(surface="obstacle_one_side").step == 0.0025
    runs = halving_runs("obstacle_one_side", 2.0)
    (peak, rms), (peak_half, rms_half) = (az_figures(r) for r in runs)
    assert rms_half == pytest.approx(rms, rel=0.1)
    window, window_half = (window_peak(r) for r in runs)
    assert window_half == pytest.approx(window, rel=0.1)
    assert min(peak, peak_half) > window > 0.6   # the obstacle is in the window: about
    #                                             0.2 m/s2 without it


@pytest.fixture(scope="module")
def flat_fmi():
    """The default case on flat ground, through the built FMUs: 10 m at 200 m/h, 2.5 ms."""
    return master.simulate(master.Case(surface="flat"), master.FmiBackend())


def test_flat_run_at_the_default_step_is_stable_over_the_full_length(flat_fmi):
    assert flat_fmi.case.step == master.DEFAULT_STEP and flat_fmi.case.length == 10.0
    assert flat_fmi.complete
    assert flat_fmi["rover.query[3].x"][-1] > flat_fmi.profile_end   # the rear wheel is past
    # the failure this guards against: wheel spin and Fx alternating from step to step
    for i in master.WHEELS:
        omega = after_start_up(flat_fmi, f"rover.wheel[{i}].omega")
        assert np.std(omega) < 0.02 * np.mean(omega)
        fx = after_start_up(flat_fmi, f"wheel{i}.force.x")
        # N per step: a vane strike on the elastic soil changes Fx by up to 9.5 N; the
        # alternation, by 90..290 N
        assert np.max(np.abs(np.diff(fx))) < 20.0
    assert np.max(np.abs(after_start_up(flat_fmi, "rover.chassis.az"))) < 1.0


def test_vehicle_speed_holds_the_command_after_start_up(flat_fmi):
    mean = np.mean(after_start_up(flat_fmi, "rover.chassis.vx"))
    assert mean == pytest.approx(V_200, rel=0.02)
    # the wheels turn faster than the command by the slip the soil takes (0.8 % since the
    # middle and rear wheels run in the front wheel's rut, issue 24; about 2 % since the
    # interface friction mobilises over K_i, issue 23; 16 % before)
    slip = np.mean(after_start_up(flat_fmi, "wheel2.slip"))
    assert 0.005 < slip < 0.25
    rim = np.mean(after_start_up(flat_fmi, "rover.wheel[2].omega")) * 0.15
    assert rim > V_200 * (1.0 + 0.5 * slip)


def test_the_middle_and_rear_wheels_run_in_the_front_wheels_rut(flat_fmi):
    """Through the built FMUs on flat ground: each wheel's added sinkage, how far its tip
    circle sinks below the floor of the rut the wheels ahead left (sinkage + R -
    contact_radius - rut.floor; the front wheel's floor is the virgin surface), is
    smaller behind: 3.75, 0.37 and 0.17 mm, the middle and rear wheels reloading the
    compacted rut elastically (soil_memory)."""
    added = []
    for i in master.WHEELS:
        circle = (after_start_up(flat_fmi, f"wheel{i}.sinkage") + 0.15
                  - after_start_up(flat_fmi, f"wheel{i}.contact_radius"))
        floor = after_start_up(flat_fmi, f"wheel{i}.rut.floor")
        added.append(float(np.mean(circle - floor)))
    assert np.all(after_start_up(flat_fmi, "wheel1.rut.floor") == 0.0)   # virgin soil
    assert added[0] > 2e-3                                  # the front wheel's rut
    assert added[1] < 0.25 * added[0] and added[2] < 0.25 * added[0]
    assert np.mean(after_start_up(flat_fmi, "wheel2.rut.floor")) > 0.8 * added[0]

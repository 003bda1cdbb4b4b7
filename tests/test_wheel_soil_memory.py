"""The soil's memory (fmus/wheel_soil/soil_memory.py) and the wheel-soil model with it:
the reloading law against hand calculations, one spot loaded, unloaded and reloaded
(in the model and through the built FMU), the trace of the wheel ahead, the
linearization on the reloading line and in a rut against finite differences, and the
two-slope law the rover gets."""
import dataclasses
import math
import random

import pytest

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuInstance
from wheel_soil.bekker import compaction_resistance, normal_force
from wheel_soil.contact import WheelSoilModel
from wheel_soil.geometry import GEOMETRY, VaneWheel
from wheel_soil.soil_memory import (DEFAULT, Reloading, Trace, check_reloading, own_memory,
                                    reloaded_load, remaining_compaction, rut_floor)
from wheel_soil.soils import SOIL_SETS

LRV = SOIL_SETS["lrv_medium"]
WHEEL = VaneWheel(**{field: start for field, start, *_ in GEOMETRY})
SMOOTH = dataclasses.replace(WHEEL, vane_count=0)
R = 0.15


# -- the law -----------------------------------------------------------------------------
def test_rut_floor_is_wongs_reloading_line_at_zero_pressure():
    # z_r = z_u - p_u / (k0 + Au z_u): 5 mm pressed under 10 kPa
    assert rut_floor(5e-3, 1e4, Reloading(2e8, 0.0)) == pytest.approx(5e-3 - 5e-5, rel=1e-12)
    assert rut_floor(5e-3, 1e4, Reloading(2e8, 2e10)) == pytest.approx(5e-3 - 1e4 / 3e8,
                                                                      rel=1e-12)
    assert rut_floor(1e-5, 1e4, DEFAULT) == 0.0           # rebounds to the surface
    assert rut_floor(0.0, 0.0, DEFAULT) == 0.0            # virgin soil


def test_reloaded_load_is_the_straight_line_from_the_floor():
    load, slope = reloaded_load(4.98e-3, 5e-3, 4.95e-3, 30.0)
    assert slope == pytest.approx(30.0 / 5e-5, rel=1e-12)
    assert load == pytest.approx(30.0 * 3e-5 / 5e-5, rel=1e-12)
    assert reloaded_load(4.9e-3, 5e-3, 4.95e-3, 30.0) == (0.0, 0.0)


def test_own_memory_follows_the_rims_arc():
    assert own_memory(5e-3, 0.0, R) == 5e-3
    assert own_memory(5e-3, 0.03, R) == pytest.approx(5e-3 - 0.03 ** 2 / 0.3, rel=1e-12)
    assert own_memory(5e-3, 0.05, R) == 0.0               # past the arc: fresh soil


def test_remaining_compaction_is_bekkers_from_the_ruts_depth():
    modulus, n = LRV.kc + 0.1225 * LRV.kphi, 0.8
    full, slope = remaining_compaction(6e-3, 0.0, modulus, n)
    assert full == pytest.approx(compaction_resistance(6e-3, LRV, 0.1225, n), rel=1e-12)
    assert remaining_compaction(6e-3, 6e-3, modulus, n) == (0.0, 0.0)
    part, _ = remaining_compaction(6e-3, 4e-3, modulus, n)
    assert part == pytest.approx(full - compaction_resistance(4e-3, LRV, 0.1225, n), rel=1e-12)
    h = 1e-9
    numeric = (remaining_compaction(6e-3 + h, 4e-3, modulus, n)[0]
               - remaining_compaction(6e-3 - h, 4e-3, modulus, n)[0]) / (2 * h)
    assert slope == pytest.approx(numeric, rel=1e-5)


@pytest.mark.parametrize("reloading, text", [(Reloading(0.0, 0.0), "memory.k0 = 0 Pa/m"),
                                             (Reloading(2e8, -1.0), "memory.Au = -1 Pa/m^2"),
                                             (Reloading(math.inf, 0.0), "memory.k0 = inf")])
def test_bad_reloading_values_are_named(reloading, text):
    with pytest.raises(ValueError, match=text.replace("^", r"\^")):
        check_reloading(reloading)


# -- the trace of the wheel ahead --------------------------------------------------------
def test_trace_interpolates_what_the_wheel_ahead_left_and_keeps_the_deepest():
    trace = Trace(0.002, 1.0)
    assert trace.read(0.3) == (0.0, 0.0)                  # virgin soil
    trace.write(0.1, 0.2, 4e-3, 6e-3, 1e4, 2e4)
    depth, pressure = trace.read(0.15)
    assert depth == pytest.approx(5e-3, rel=1e-9) and pressure == pytest.approx(1.5e4, rel=1e-9)
    trace.write(0.14, 0.16, 3e-3, 3e-3, 1e3, 1e3)          # shallower: kept as it was
    assert trace.read(0.15)[0] == pytest.approx(5e-3, rel=1e-9)
    trace.write(0.14, 0.16, 8e-3, 8e-3, 3e4, 3e4)          # deeper: the soil remembers it
    assert trace.read(0.15) == pytest.approx((8e-3, 3e4), rel=1e-9)
    trace.write(0.3, 0.3, 1.0, 1.0, 1.0, 1.0)              # no move: nothing written
    trace.write(math.nan, 0.5, 1.0, 1.0, 1.0, 1.0)         # no sample before: nothing
    assert trace.read(0.3) == (0.0, 0.0) and trace.read(0.45) == (0.0, 0.0)


def test_trace_knows_when_the_wheel_ahead_ran_a_window_past():
    trace = Trace(0.01, 0.5)                               # 50 nodes
    trace.write(0.0, 0.3, 5e-3, 5e-3, 1e4, 1e4)
    assert not trace.lost(0.1)
    trace.write(0.3, 0.65, 5e-3, 5e-3, 1e4, 1e4)           # node 60 takes node 10's slot
    assert trace.lost(0.1) and not trace.lost(0.2)


def test_trace_state_restores_every_node():
    trace, other = Trace(0.002, 0.2), Trace(0.002, 0.2)
    trace.write(0.0, 0.15, 1e-3, 4e-3, 1e3, 9e3)
    other.restore(trace.state())
    assert [other.read(0.001 * k) for k in range(200)] == [trace.read(0.001 * k)
                                                          for k in range(200)]


@pytest.mark.parametrize("spacing, window, text", [(0.0, 1.0, "track.spacing = 0 m"),
                                                   (0.01, 0.015, "track.window = 0.015 m"),
                                                   (1e-9, 1.0, "nodes is out of range")])
def test_bad_trace_values_are_named(spacing, window, text):
    with pytest.raises(ValueError, match=text):
        Trace(spacing, window)


# -- one spot, loaded, unloaded and reloaded ---------------------------------------------
def at_rest(model, depth, own=(0.0, 0.0), rut=(0.0, 0.0)):
    """The model's state for the smooth rim at rest, its bottom ``depth`` deep."""
    return (R - depth, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) + rut + own


def test_one_spot_loaded_unloaded_and_reloaded_follows_the_reloading_law():
    """The smooth rim at rest (no travel, no damping) pressed to z_u, lifted and pressed
    again: the load follows Wong's line N = N_u (1 - k_u (z_u - z) / p_u) back to N_u,
    is 0 above the floor, and beyond z_u the soil yields along Bekker's curve and
    remembers the new depth."""
    model = WheelSoilModel(SMOOTH, LRV, 0.0, 0.01)
    n = model._exponent_base
    z_u = 6e-3
    state = at_rest(model, z_u)
    loaded = model.evaluate(*state)
    bekker = normal_force(z_u, LRV, 0.1225, 0.3, n)
    assert loaded.normal_force == pytest.approx(bekker, rel=1e-12)
    p_u = (LRV.kc / 0.1225 + LRV.kphi) * z_u ** n
    assert loaded.memory_depth == pytest.approx(z_u, abs=1e-15)
    assert loaded.memory_pressure == pytest.approx(p_u, rel=1e-12)
    own = model.advance(state, model.values(state), 0.01)[1:]
    assert own == (loaded.memory_depth, 0.0)              # at rest: it stays there
    rebound = p_u / DEFAULT.k0
    for fraction in (0.1, 0.5, 0.9):
        lifted = model.evaluate(*at_rest(model, z_u - fraction * rebound, own))
        assert lifted.normal_force == pytest.approx(bekker * (1.0 - fraction), rel=1e-9)
        assert lifted.memory_depth == own[0]              # unloading forgets nothing
    assert model.evaluate(*at_rest(model, z_u - 1.1 * rebound, own)).normal_force == 0.0
    again = model.evaluate(*at_rest(model, z_u, own))
    assert again.normal_force == pytest.approx(bekker, rel=1e-12)
    deeper = at_rest(model, 7e-3, own)
    assert model.evaluate(*deeper).normal_force == pytest.approx(
        normal_force(7e-3, LRV, 0.1225, 0.3, n), rel=1e-12)
    assert model.advance(deeper, model.values(deeper), 0.01)[1] == pytest.approx(7e-3,
                                                                                abs=1e-15)


def test_the_vane_wheel_remembers_the_depth_of_its_tip_circle():
    """With the vanes, the lowest tip is above the bottom of the tip circle except where a
    tip stands at the bottom (the vane ripple: 1.2 mm at this angle, ten times the
    elastic rebound): the wheel's own memory is the circle's depth (memory_depth, the
    measure the model reads it in), not the lowest tip's sinkage, so that lifting the
    wheel just pressed unloads it along the elastic reloading line."""
    model = WheelSoilModel(WHEEL, LRV, 0.0, 0.01)
    z = R - 9e-3
    state = (z, 0.0, 0.0, 0.0, 0.665, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    pressed = model.evaluate(*state)
    assert pressed.memory_depth - pressed.sinkage > 1e-3    # the ripple
    own = model.advance(state, model.values(state), 0.01)[1:]
    assert own == (pressed.memory_depth, 0.0)
    rebound = pressed.memory_pressure / DEFAULT.k0
    lifted = model.evaluate(z + 0.5 * rebound, *state[1:10], *own)
    assert lifted.normal_force == pytest.approx(0.5 * pressed.normal_force, rel=1e-9)
    assert model.evaluate(*state[:10], *own).normal_force == pytest.approx(
        pressed.normal_force, rel=1e-12)


def test_the_built_fmu_loads_unloads_and_reloads_one_spot():
    """The same path through the built WheelSoil FMU, a step at each height."""
    inst = FmuInstance(ensure_fmu("WheelSoil"), "spot")
    try:
        inst.initialize({"vane.count": 0, "contact.damping": 0.0})
        z_u, names = 6e-3, ["normal_force", "track.sinkage", "track.pressure"]
        inst.set({"wheel.z": R - z_u})
        inst.step(0.0, 0.01)
        bekker, depth, p_u = inst.get(names)
        assert depth == pytest.approx(z_u, abs=1e-15)
        rebound = p_u / DEFAULT.k0
        path = []
        for k, fraction in enumerate((0.5, 1.5, 0.5, 0.0)):
            inst.set({"wheel.z": R - z_u + fraction * rebound})
            inst.step(0.01 * (k + 1), 0.01)
            path.append(inst.get(names)[0])
        assert path[0] == pytest.approx(0.5 * bekker, rel=1e-9)
        assert path[1] == 0.0                             # lifted off its floor
        assert path[2] == pytest.approx(0.5 * bekker, rel=1e-9)
        assert path[3] == pytest.approx(bekker, rel=1e-9)
    finally:
        inst.close()


# -- the linearization and the two-slope law ---------------------------------------------
LINEARIZED = (("stiffness", "force_z", 0, -1.0), ("damping", "force_z", 2, -1.0),
              ("dfx_dz", "force_x", 0, 1.0), ("dfx_dvx", "force_x", 1, 1.0),
              ("dmy_dz", "torque", 0, 1.0), ("dmy_domega", "torque", 3, 1.0))


def memory_states(rng, count):
    """States on the reloading line (own memory 0.1 to 0.8 of the rebound below) and
    in a rut of the wheel ahead 1 to 3 mm shallower than the bottom (plastic), on the
    semistep wheel."""
    model = WheelSoilModel(WHEEL, LRV, 5.0, 0.01)
    while count:
        base = [0.15 - rng.uniform(3e-3, 0.02), rng.uniform(0.02, 0.08),
                rng.uniform(-0.02, 0.02), rng.uniform(0.2, 0.6), rng.uniform(0.0, 6.3),
                0.0, rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.5)]
        f = model.evaluate(*base)
        circle = f.sinkage + R - f.contact_radius
        if f.sinkage <= 1e-3:
            continue
        rebound = f.memory_pressure / DEFAULT.k0
        if count % 2:
            yield base + [0.0, 0.0, circle + rng.uniform(0.1, 0.8) * rebound, 0.0]
        else:
            yield base + [circle - rng.uniform(1e-3, 3e-3), 1e4, 0.0, 0.0]
        count -= 1


def test_linearization_with_memory_equals_finite_differences():
    model = WheelSoilModel(WHEEL, LRV, 5.0, 0.01)
    for state in memory_states(random.Random(21), 120):
        f = model.evaluate(*state)
        assert f.normal_force > 0.0
        for output, field, index, sign in LINEARIZED:
            up, down = list(state), list(state)
            up[index] += 1e-9
            down[index] -= 1e-9
            numeric = sign * (getattr(model.evaluate(*up), field)
                              - getattr(model.evaluate(*down), field)) / 2e-9
            assert getattr(f, output) == pytest.approx(numeric, rel=1e-4, abs=1e-3), \
                (output, state)


def test_the_laws_height_changes_are_downward_within_the_declared_bound():
    """yield.dz and floor.dz are <= 0 (their max in the model description, and the
    rovers' inputs' bound), on the reloading line, in a rut and above the floor
    (floor.dz < 0 there), on slopes of either sign."""
    model = WheelSoilModel(WHEEL, LRV, 5.0, 0.01)
    rng = random.Random(5)
    above = 0
    for state in memory_states(rng, 60):
        f = model.evaluate(*state)
        circle = f.sinkage + R - f.contact_radius
        lifted = state[:10] + [circle + rng.uniform(1.5, 4.0) * f.memory_pressure / DEFAULT.k0,
                               0.0]
        for g in (f, model.evaluate(*lifted)):
            assert g.yield_offset <= 0.0 and g.floor_offset <= 0.0, state
            if g.normal_force == 0.0 and g.unload_stiffness > 0.0:
                assert g.floor_offset < 0.0
                above += 1
    assert above > 10


def test_the_two_slope_law_holds_the_slopes_either_side_of_the_depth_remembered():
    """Pressing plastically, the rover gets the Bekker slope (the stiffness itself) and
    the elastic one of unloading from there (the reloading line through the point); on
    the reloading line the elastic slope is the stiffness and yield.dz reaches the depth
    remembered; without the memory all three are 0. (Level ground: on a slope the other
    branch's slope keeps this branch's drawbar-pull term, an approximation.)"""
    model = WheelSoilModel(WHEEL, LRV, 5.0, 0.01)
    base = (0.142, 0.05, 0.0, 0.38, 0.3, 0.0, 0.0, 0.1)
    plastic = model.evaluate(*base)
    circle = plastic.sinkage + R - plastic.contact_radius
    assert plastic.memory_depth == circle and plastic.yield_offset == 0.0
    assert plastic.yield_stiffness == plastic.stiffness
    assert plastic.unload_stiffness > 30.0 * plastic.stiffness
    # the elastic slope is that of the reloading line the point leaves behind
    own = (circle, 0.0)
    h = 1e-7
    lifted = model.evaluate(*base[:1], *base[1:], 0.0, 0.0, *own)   # at the same point
    risen = model.evaluate(base[0] + h, *base[1:], 0.0, 0.0, *own)
    assert lifted.force_z == pytest.approx(plastic.force_z, rel=1e-12)
    assert (lifted.force_z - risen.force_z) / h == pytest.approx(plastic.unload_stiffness,
                                                                  rel=2e-3)
    elastic = model.evaluate(base[0] + 2e-5, *base[1:], 0.0, 0.0, *own)
    assert elastic.unload_stiffness == elastic.stiffness
    assert elastic.yield_offset == pytest.approx(-2e-5, rel=1e-6)
    assert elastic.yield_stiffness == pytest.approx(plastic.yield_stiffness, rel=0.02)
    without = WheelSoilModel(WHEEL, LRV, 5.0, 0.01, reloading=None).evaluate(*base)
    assert (without.unload_stiffness, without.yield_stiffness, without.yield_offset) == (0.0,) * 3


def test_a_wheel_ahead_beyond_the_window_is_logged_and_read_as_virgin_soil():
    """The wheel ahead 0.1 m on with a window of 0.05 m: its trace where this wheel
    rolls has been overwritten; the FMU says so once and reads virgin soil there."""
    inst = FmuInstance(ensure_fmu("WheelSoil"), "lost")
    try:
        inst.initialize({"track.window": 0.05})
        for k in range(40):
            inst.set({"wheel.z": 0.146, "wheel.x": 0.001 * k, "lead.x": 0.1 + 0.001 * k,
                      "lead.sinkage": 5e-3, "lead.pressure": 1e4})
            inst.step(0.01 * k, 0.01)
        assert inst.get(["rut.sinkage"])[0] == 0.0
        lost = [m for m in inst.messages if "is lost" in m]
        assert len(lost) == 1 and "track.window = 0.05 m" in lost[0], inst.messages
    finally:
        inst.close()


def test_a_lost_trace_in_initialization_mode_is_logged_at_fmi2ok():
    """In initialization mode the trace holds the set-down alone, and a host that solves
    its coupling by iterating (PyFMI's Master) tries wheel positions anywhere: a get of
    such a guess logs the lost trace at fmi2OK, as PyFMI fails on a get's fmi2Warning
    (issue 26); in stepping mode it stays a warning (the test above)."""
    inst = FmuInstance(ensure_fmu("WheelSoil"), "lost_in_init", logging=True)
    try:
        inst.enter_initialization({})
        inst.set({"wheel.x": -6.0, "wheel.z": 0.146})
        assert inst.get(["rut.sinkage"]) == [0.0]
        lost = [m for m in inst.messages if "is lost" in m]
        assert len(lost) == 1 and lost[0].startswith("[ok] "), inst.messages
        inst.exit_initialization()
    finally:
        inst.close()

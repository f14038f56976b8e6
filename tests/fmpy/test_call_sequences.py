"""Legal and illegal FMI 2.0 call sequences through fmpy's FMU2Slave (FMI 2.0 section 4.2.4,
the co-simulation state machine): a call in the wrong state, on the wrong variable or with a
bad value returns fmi2Error, and the error is logged naming what was wrong."""

import math

import pytest

from support import expect_fmi_error

# One input of each FMU, with a legal value, and one output.
PROBES = {
    "powertrain": {"input": ("engine.torqueCommand", 50.0), "output": "vehicle.speed"},
    "driver": {"input": ("cycle.speed", 5.0), "output": "driver.acceleratorPedal"},
}


@pytest.fixture(params=["powertrain", "driver"])
def new_instance(request, powertrain, driver):
    """`new_instance()` makes a fresh instance of the parametrized FMU; `.model` names it."""
    factory = {"powertrain": powertrain, "driver": driver}[request.param]
    factory.model = request.param
    return factory


def test_full_life_cycle_is_accepted(new_instance):
    slave = new_instance()
    name, value = PROBES[new_instance.model]["input"]
    slave.fmu.setupExperiment(startTime=0.0, stopTime=10.0)
    slave.fmu.enterInitializationMode()
    slave.set_values({name: value})
    # Outputs may be read in initialization mode (their initial values).
    assert math.isfinite(slave.get(PROBES[new_instance.model]["output"]))
    slave.fmu.exitInitializationMode()
    for n in range(10):
        slave.set_values({name: value})
        slave.fmu.doStep(n * 0.01, 0.01)
    assert math.isfinite(slave.get(PROBES[new_instance.model]["output"]))
    slave.fmu.terminate()


def test_do_step_before_initialization_is_refused(new_instance):
    slave = new_instance()
    expect_fmi_error(slave.fmu.doStep, 0.0, 0.01)


def test_do_step_in_initialization_mode_is_refused(new_instance):
    slave = new_instance()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    expect_fmi_error(slave.fmu.doStep, 0.0, 0.01)


def test_do_step_after_terminate_is_refused(new_instance):
    slave = new_instance()
    slave.initialize()
    slave.fmu.doStep(0.0, 0.01)
    slave.fmu.terminate()
    expect_fmi_error(slave.fmu.doStep, 0.01, 0.01)


def test_setting_an_output_is_refused(new_instance):
    slave = new_instance()
    slave.initialize()
    output = PROBES[new_instance.model]["output"]
    expect_fmi_error(slave.fmu.setReal, [slave.vr(output)], [1.0])
    assert output in slave.messages(), f"the error message does not name `{output}`:\n{slave.messages()}"


def test_an_unknown_value_reference_is_refused(new_instance):
    slave = new_instance()
    slave.initialize()
    unknown = max(v.valueReference for v in slave.variables.values()) + 1000
    expect_fmi_error(slave.fmu.getReal, [unknown])
    assert str(unknown) in slave.messages(), f"the error message does not name {unknown}:\n{slave.messages()}"


def test_a_reference_of_another_type_is_refused(new_instance):
    # FMI 2.0 value references are per type: an Integer's reference is no Real's.
    slave = new_instance()
    slave.initialize()
    integer = next(v for v in slave.variables.values() if v.type == "Integer")
    expect_fmi_error(slave.fmu.getReal, [integer.valueReference])


def test_a_nan_input_is_refused(new_instance):
    slave = new_instance()
    slave.initialize()
    name, _ = PROBES[new_instance.model]["input"]
    expect_fmi_error(slave.fmu.setReal, [slave.vr(name)], [math.nan])
    assert name in slave.messages(), f"the error message does not name `{name}`:\n{slave.messages()}"


def test_an_out_of_range_gear_is_refused(powertrain):
    slave = powertrain()
    slave.initialize()
    gear = slave.variable("transmission.gearCommand")
    top_gear = int(gear.max) if gear.max is not None else 4
    slave.fmu.setInteger([gear.valueReference], [top_gear])
    expect_fmi_error(slave.fmu.setInteger, [gear.valueReference], [top_gear + 1])
    expect_fmi_error(slave.fmu.setInteger, [gear.valueReference], [-1])


def test_fixed_parameters_are_refused_after_initialization(new_instance):
    slave = new_instance()
    fixed = [
        v for v in slave.variables.values()
        if v.causality == "parameter" and v.variability == "fixed" and v.type == "Real"
    ]
    assert fixed, "expected fixed Real parameters"
    parameter = fixed[0]
    # Legal before initialization ...
    slave.fmu.setReal([parameter.valueReference], [float(parameter.start)])
    slave.initialize()
    # ... not after it.
    expect_fmi_error(slave.fmu.setReal, [parameter.valueReference], [float(parameter.start)])


def test_reset_after_an_error_allows_a_new_run_with_the_same_result(powertrain):
    slave = powertrain()
    inputs = {"transmission.gearCommand": 1, "engine.torqueCommand": 120.0}

    def run():
        slave.initialize(inputs)
        for n in range(100):
            slave.set_values(inputs)
            slave.fmu.doStep(n * 0.01, 0.01)
        return slave.get_reals(["vehicle.speed", "engine.speed", "engine.fuelMass"])

    first = run()
    expect_fmi_error(slave.fmu.setReal, [slave.vr("vehicle.speed")], [1.0])
    slave.fmu.reset()
    second = run()
    assert second == first, "a reset instance must repeat the run exactly"
    assert first[0] > 0.0, "120 N.m in first gear for 1 s must move the car"


def test_two_instances_are_independent(powertrain):
    moving, standing = powertrain("moving"), powertrain("standing")
    for slave in (moving, standing):
        slave.initialize({"transmission.gearCommand": 1})
    for n in range(100):
        moving.set_values({"engine.torqueCommand": 150.0})
        standing.set_values({"brake.torqueCommand": 3000.0})
        moving.fmu.doStep(n * 0.01, 0.01)
        standing.fmu.doStep(n * 0.01, 0.01)
    assert moving.get("vehicle.speed") > 0.5
    assert abs(standing.get("vehicle.speed")) < 1e-3


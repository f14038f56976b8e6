"""A controller from outside vehsim: the PI speed controller of pi_controller_slave.py, built
into an FMU with pythonfmu in a temporary folder, drives powertrain.fmu over UDDS in an fmpy
co-simulation loop (the default coupling: Gauss-Seidel, controller then plant, 0.01 s) and
follows the trace within the EPA tolerance (2 mph, 1 s)."""

import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import support
from cosim_loop import cosimulate, load_cycle

HERE = pathlib.Path(__file__).resolve().parent
MPH = 0.44704


def epa_violation_s(time, speed, trace_time, trace_speed):
    """Time outside the EPA band: a sample counts for the interval to the next one when its
    speed is above the highest trace speed within +-1 s plus 2 mph, or below the lowest minus
    2 mph (the trace is linear between its samples)."""
    violation = 0.0
    for i in range(len(time) - 1):
        lo, hi = time[i] - 1.0, time[i] + 1.0
        inside = trace_speed[(trace_time > lo) & (trace_time < hi)]
        window = np.concatenate([np.interp([lo, hi], trace_time, trace_speed), inside])
        if speed[i] > window.max() + 2 * MPH or speed[i] < window.min() - 2 * MPH:
            violation += time[i + 1] - time[i]
    return violation


@pytest.fixture(scope="module")
def controller_fmu(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pythonfmu")
    built = subprocess.run(
        [sys.executable, "-m", "pythonfmu", "build", "-f", str(HERE / "pi_controller_slave.py"), "-d", str(folder)],
        capture_output=True, text=True, timeout=300,
    )
    assert built.returncode == 0, built.stderr[-2000:]
    fmus = list(folder.glob("*.fmu"))
    assert [f.name for f in fmus] == ["PiController.fmu"]
    return fmus[0]


@pytest.fixture(scope="module")
def python_controller_run(controller_fmu, powertrain_fmu, powertrain_dir):
    folder = support.unpack(controller_fmu)
    try:
        with support.Slave(controller_fmu, folder, "controller") as controller, \
                support.Slave(powertrain_fmu, powertrain_dir, "powertrain") as plant:
            yield cosimulate(controller, plant, "udds")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def test_the_pythonfmu_controller_has_the_interface_of_a_driver(controller_fmu):
    description = support.read_model_description(str(controller_fmu))
    variables = {v.name: v for v in description.modelVariables}
    for name in ["cycle.speed", "cycle.speedAhead", "vehicle.speed", "engine.speed"]:
        assert variables[name].causality == "input", name
    for name, kind in [("engine.torqueCommand", "Real"), ("brake.torqueCommand", "Real"),
                       ("transmission.gearCommand", "Integer")]:
        assert variables[name].causality == "output", name
        assert variables[name].type == kind, name


def test_the_pythonfmu_controller_follows_udds_within_the_epa_tolerance(python_controller_run):
    run = python_controller_run
    time_s, speed_mps, _ = load_cycle("udds")
    violation = epa_violation_s(run.time, run.speed, time_s, speed_mps)
    assert violation == 0.0, f"{violation:.2f} s outside the EPA band"
    trace_distance_m = float(np.sum(np.diff(time_s) * (speed_mps[1:] + speed_mps[:-1]) / 2))
    assert run.distance_m == pytest.approx(trace_distance_m, rel=1e-2)
    km_per_l = run.distance_m / 1000.0 / (run.fuel_mass_g / 745.0)  # gasoline, 745 g/L
    assert 8.0 < km_per_l < 20.0, f"{km_per_l:.2f} km/L is no midsize car's figure on UDDS"

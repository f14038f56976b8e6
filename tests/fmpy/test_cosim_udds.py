"""An independent master: the default system (cycle -> driver -> powertrain) co-simulated from
Python through fmpy's FMI 2.0 API over UDDS, with the coupling the Rust master documents
(fixed step 0.01 s, Gauss-Seidel in the order cycle, driver, powertrain). Its fuel mass and
distance must agree with `vehsim run --cycle udds` within 0.1 %."""

import json

import numpy as np
import pytest

import support
from cosim_loop import cosimulate, load_cycle

AGREEMENT = 1e-3


@pytest.fixture(scope="module")
def python_master(powertrain_fmu, powertrain_dir, driver_fmu, driver_dir):
    with support.Slave(driver_fmu, driver_dir, "driver") as driver, \
            support.Slave(powertrain_fmu, powertrain_dir, "powertrain") as plant:
        return cosimulate(driver, plant, "udds")


@pytest.fixture(scope="module")
def rust_master(tmp_path_factory, python_master):
    out = tmp_path_factory.mktemp("vehsim-udds")
    support.run_vehsim("run", "--cycle", "udds", "--out", str(out))
    summary_path = out / "summary.json"
    assert summary_path.is_file(), f"vehsim run wrote no {summary_path}"
    return json.loads(summary_path.read_text())


def test_python_master_follows_the_trace(python_master):
    run = python_master
    time_s, speed_mps, _ = load_cycle("udds")
    trace_distance_m = float(np.sum(np.diff(time_s) * (speed_mps[1:] + speed_mps[:-1]) / 2))
    assert run.distance_m == pytest.approx(trace_distance_m, rel=1e-2)
    # The driver keeps within the EPA band of 2 mph (0.894 m/s) of the trace most of the time.
    within_band = float(np.mean(np.abs(run.speed - run.target) < 0.894))
    assert within_band > 0.95
    final_speed = float(run.speed[-1])
    assert abs(final_speed) < 1e-3, f"UDDS ends standing, the car ends at {final_speed:.4f} m/s"
    km_per_l = run.distance_m / 1000.0 / (run.fuel_mass_g / 745.0)  # gasoline, 745 g/L
    assert 6.0 < km_per_l < 30.0, f"{km_per_l:.2f} km/L is no midsize car's figure on UDDS"


def test_rust_and_python_masters_agree_on_fuel_and_distance(python_master, rust_master):
    assert rust_master["fuel_mass_g"] == pytest.approx(python_master.fuel_mass_g, rel=AGREEMENT)
    assert rust_master["distance_km"] == pytest.approx(python_master.distance_m / 1000.0, rel=AGREEMENT)


"""vehsim.sweep in this process: the rows of `vehsim sweep` over the same points, bit for bit
(grid and list), a failing point alone marked failed with the command line's error, a bad
first point refused with its message."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import vehsim
from package_support import assert_same_rows, cli_table, vehsim_cli


def test_a_grid_gives_the_rows_of_vehsim_sweep_bit_for_bit(short_cycle, tmp_path):
    masses = [1300, 1500.5, 1700]
    drags = [0.28, 0.33]
    cycle = str(short_cycle)
    vehsim_cli("sweep", "--grid", "powertrain.vehicle.mass=1300,1500.5,1700",
               "--grid", "powertrain.vehicle.dragCoefficient=0.28,0.33",
               "--cycle", f"{cycle},hwfet", "--jobs", "2", "-q", "--out", str(tmp_path))
    frame = vehsim.sweep(grid={"powertrain.vehicle.mass": masses,
                               "powertrain.vehicle.dragCoefficient": drags},
                         cycles=[cycle, "hwfet"], jobs=2)
    table = cli_table(tmp_path / "sweep.csv")
    assert_same_rows(frame, table, ["powertrain.vehicle.mass",
                                    "powertrain.vehicle.dragCoefficient"])
    assert (frame["status"] == "ok").all()
    # The heavier car burns more on each cycle and drag.
    for _, group in frame.groupby(["cycle", "powertrain.vehicle.dragCoefficient"]):
        assert group["fuel_mass_g"].is_monotonic_increasing


def test_a_sweep_runs_at_the_fast_setting_unless_told_otherwise(short_cycle):
    assert (vehsim.DEFAULT_STEP_S, vehsim.SWEEP_STEP_S) == (0.01, 0.1)
    grid = {"powertrain.vehicle.mass": [1500]}
    fast = vehsim.sweep(grid=grid, cycles=[str(short_cycle)], jobs=1)
    explicit = vehsim.sweep(grid=grid, cycles=[str(short_cycle)], jobs=1, step=0.1)
    converged = vehsim.sweep(grid=grid, cycles=[str(short_cycle)], jobs=1,
                             step=vehsim.DEFAULT_STEP_S)
    run = vehsim.run(cycle=str(short_cycle), params={"powertrain.vehicle.mass": 1500})
    assert fast["fuel_mass_g"][0] == explicit["fuel_mass_g"][0]
    # At vehsim.run's step the sweep gives its figure bit for bit; the fast one is near it.
    assert converged["fuel_mass_g"][0] == run.summary["fuel_mass_g"]
    assert fast["fuel_mass_g"][0] != converged["fuel_mass_g"][0]
    assert abs(fast["fuel_mass_g"][0] / converged["fuel_mass_g"][0] - 1) < 0.01


def test_points_with_a_cycle_column_give_the_rows_of_a_list(short_cycle, tmp_path):
    points = pd.DataFrame({
        "powertrain.vehicle.mass": [1400, 1600, 1250],
        "driver.tcu.shiftSpeedScale": [1.0, 0.9, 1.1],
        "cycle": [str(short_cycle), "hwfet", str(short_cycle)],
    })
    list_csv = tmp_path / "points.csv"
    points.to_csv(list_csv, index=False)
    vehsim_cli("sweep", "--list", str(list_csv), "-q", "--out", str(tmp_path / "out"))
    frame = vehsim.sweep(points=points)
    table = cli_table(tmp_path / "out" / "sweep.csv")
    # The command line's table puts `cycle` first whatever the list's column order.
    assert_same_rows(frame, table, ["powertrain.vehicle.mass", "driver.tcu.shiftSpeedScale"])


def test_a_failing_point_fails_alone_with_the_command_lines_error(short_cycle, tmp_path):
    cycle = str(short_cycle)
    done = vehsim_cli("sweep", "--grid", "powertrain.vehicle.mass=1300,-5,1700",
                      "--cycle", cycle, "-q", "--out", str(tmp_path), check=False)
    assert done.returncode == 1
    frame = vehsim.sweep(grid={"powertrain.vehicle.mass": [1300, -5, 1700]}, cycles=[cycle])
    assert list(frame["status"]) == ["ok", "failed", "ok"]
    assert np.isnan(frame.loc[1, "fuel_mass_g"])
    assert "`vehicle.mass`" in frame.loc[1, "error"]
    assert_same_rows(frame, cli_table(tmp_path / "sweep.csv"), ["powertrain.vehicle.mass"])


def test_a_bad_first_point_refuses_the_sweep_with_the_command_lines_message(tmp_path):
    with pytest.raises(vehsim.SetupError) as raised:
        vehsim.sweep(grid={"powertrain.vehicle.mas": [1300, 1500]})
    done = vehsim_cli("sweep", "--grid", "powertrain.vehicle.mas=1300,1500", "-q",
                      "--out", str(tmp_path), check=False)
    assert done.returncode == 1
    assert done.stderr.strip() == f"error: {raised.value}"
    with pytest.raises(ValueError, match="one of grid= .* or points="):
        vehsim.sweep()

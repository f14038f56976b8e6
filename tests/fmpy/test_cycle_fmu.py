"""cycle.fmu (crate fmu/cycle), the drive cycle as an FMU for SSP tools, under fmpy: it passes
fmpy's model-description validation and its outputs are the packaged UDDS table (speed and
grade at the time, speedAhead 1 s later), held beyond the table's end."""

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import support
from cosim_loop import load_cycle


def test_cycle_fmu_is_valid_and_plays_the_udds_table():
    path = support.fmu_path("cycle")
    assert validate_fmu(str(path)) == []
    result = simulate_fmu(
        str(path), fmi_type="CoSimulation", start_time=0.0, stop_time=1400.0, output_interval=0.5,
        output=["speed", "speedAhead", "grade"],
    )
    time_s, speed_mps, _ = load_cycle("udds")
    t = result["time"]
    np.testing.assert_allclose(result["speed"], np.interp(t, time_s, speed_mps), rtol=0, atol=1e-12)
    np.testing.assert_allclose(result["speedAhead"], np.interp(t + 1.0, time_s, speed_mps), rtol=0, atol=1e-12)
    assert np.all(result["grade"] == 0.0)
    # UDDS's top speed, 91.2 km/h, is in the table and so in the output.
    assert abs(result["speed"].max() * 3.6 - 91.25) < 0.1

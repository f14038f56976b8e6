"""vehsim's car in another SSP tool: `vehsim export-ssp` writes the default car (cycle, driver
and powertrain FMUs, the cycle as a small FMU holding the UDDS table) as car.ssp; libcosim
(PyPI libcosimpy) runs it from its SystemStructure.ssd and gets the fuel mass and distance of
`vehsim run --cycle udds` within 0.5 %. libcosim's fixed-step master moves every value after all
components have stepped (Jacobi), so the driver sees the plant and the plant the driver one
step later than in vehsim's Gauss-Seidel run: close, not equal."""

import csv
import json
import subprocess
import sys

import pytest

import support

AGREEMENT = 5e-3
NANOSECONDS = 1_000_000_000


def last_row(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows[-1]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp")
    ssp = folder / "car.ssp"
    support.run_vehsim("export-ssp", "--out", str(ssp))
    own = folder / "own"
    support.run_vehsim("run", "--cycle", "udds", "--out", str(own), "--no-plots", "--quiet")
    return ssp, last_row(own / "result.csv")


# libcosim runs in a process of its own: its native libraries and the FMU libraries it loads
# stay out of the pytest process, where other tests hold instances of the same FMUs.
LIBCOSIM_RUN = """
import json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

log_output_level(CosimLogLevel.ERROR)
ssp, step_ns, stop_ns = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
execution = CosimExecution.from_ssp_file(ssp, step_size=step_ns)
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
plant = execution.slave_index_from_instance_name("powertrain")
references = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}
ok = execution.simulate_until(stop_ns)
fuel_g, distance_m = observer.last_real_values(
    plant, [references["engine.fuelMass"], references["vehicle.distance"]]
)
names = sorted(s.name.decode() for s in execution.slave_infos())
print(json.dumps({"ok": bool(ok), "slaves": names, "fuel_mass_g": fuel_g, "distance_m": distance_m}))
"""


def test_libcosim_runs_the_exported_ssp_to_vehsims_fuel_and_distance(exported):
    ssp, own = exported
    # The SSD's default experiment is 0..1369 s; its step (0.01 s) is given as libcosim wants it.
    completed = subprocess.run(
        [sys.executable, "-c", LIBCOSIM_RUN, str(ssp), str(NANOSECONDS // 100), str(1369 * NANOSECONDS)],
        capture_output=True, text=True, timeout=600,
    )
    assert completed.returncode == 0, completed.stderr[-3000:]
    result = json.loads(completed.stdout.strip().splitlines()[-1])
    assert result["ok"], completed.stderr[-3000:]
    assert result["slaves"] == ["cycle", "driver", "powertrain"]
    fuel_g, distance_m = result["fuel_mass_g"], result["distance_m"]
    own_fuel_g = float(own["powertrain.engine.fuelMass"])
    own_distance_m = float(own["powertrain.vehicle.distance"])
    assert own_fuel_g > 100.0 and own_distance_m > 11_000.0
    assert fuel_g == pytest.approx(own_fuel_g, rel=AGREEMENT)
    assert distance_m == pytest.approx(own_distance_m, rel=AGREEMENT)
    # And it is a different master: not vehsim's numbers to the last digit.
    assert fuel_g != own_fuel_g

"""vehsim from Python: the car (a driver FMU and a powertrain FMU, embedded in the package) over
drive cycles, single runs and sweeps, on this machine's cores or on a Dask cluster.

    >>> import vehsim
    >>> result = vehsim.run(cycle="udds", params={"powertrain.vehicle.mass": 1600})
    >>> vehsim.run(cycle="hwfet", vehicle="toyota-corolla-2016")   # a car of vehsim.vehicles()
    >>> result.summary["fuel_economy_km_per_l"]
    >>> result.frame()            # the recorded series, result.csv's columns, SI units
    >>> vehsim.sweep(grid={"powertrain.vehicle.mass": [1300, 1500]}, cycles=["udds", "hwfet"])

Every run releases the GIL (Python threads run alongside it). Errors are VehsimError
subclasses carrying the one-line message `vehsim` prints.
"""

from __future__ import annotations

import itertools
import json
import math
import os
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import _native
from ._native import CycleError, FmuError, RunError, SetupError, VehsimError

__all__ = [
    "run",
    "cycles",
    "vehicles",
    "sweep",
    "Result",
    "OUTCOME_COLUMNS",
    "STATUS_COLUMNS",
    "DEFAULT_STEP_S",
    "SWEEP_STEP_S",
    "VehsimError",
    "CycleError",
    "FmuError",
    "SetupError",
    "RunError",
]

#: The figures of a sweep's row, as in `vehsim sweep`'s table (after `cycle` and the parameters).
OUTCOME_COLUMNS: list[str] = list(_native.OUTCOME_COLUMNS)
#: The last two columns of a sweep's row: `ok` or `failed`, and why it failed.
STATUS_COLUMNS: list[str] = ["status", "error"]
DEFAULT_STEP_S: float = _native.DEFAULT_STEP_S
#: The communication step of a sweep unless another is given, s: the fast setting (one solver
#: step per communication step), as `vehsim sweep`'s default.
SWEEP_STEP_S: float = _native.SWEEP_STEP_S


def _text(value: Any) -> str:
    """A parameter value as the FMUs read it: numbers in their shortest exact text."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, str):
        return value
    raise TypeError(f"a parameter value must be a number or a string, not {type(value).__name__}")


def _assignments(params: Mapping[str, Any] | None) -> list[tuple[str, str]]:
    return [(str(name), _text(value)) for name, value in (params or {}).items()]


class Result:
    """A finished run: `.summary` (the fields of summary.json) and `.frame()` (the recorded
    series)."""

    def __init__(self, summary: dict, names: list[str], columns: list[bytes]):
        self.summary: dict = summary
        self._names = names
        self._columns = columns

    @property
    def columns(self) -> list[str]:
        """The recorded columns, `time` first, as in result.csv."""
        return list(self._names)

    def frame(self) -> pd.DataFrame:
        """The recorded series as a DataFrame: `time` and `component.variable` columns, SI
        units, the values bit for bit those of result.csv."""
        return pd.DataFrame(
            {n: np.frombuffer(c, dtype="<f8") for n, c in zip(self._names, self._columns)}
        )

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<vehsim.Result {s['cycle']}: {s['distance_km']:.4f} km, {s['fuel_mass_g']:.2f} g, "
            f"{s['fuel_economy_km_per_l']:.3f} km/L>"
        )


def run(
    cycle: str | os.PathLike = "udds",
    params: Mapping[str, Any] | None = None,
    vehicle: str | os.PathLike | None = None,
    step: float = DEFAULT_STEP_S,
    stop: float | None = None,
    output_interval: float | None = None,
    record: Sequence[str] | None = None,
) -> Result:
    """Run the car over `cycle` (a bundled name, see `cycles()`, or a CSV file
    `time_s,speed_mps[,grade]`), as `vehsim run` does: `params` maps `component.variable` names
    to values, `vehicle` is a car of the vehicle library by name (see `vehicles()`) or a
    vehicle data file (TOML or JSON) [default: the built-in reference vehicle], `step` the
    communication step, `stop` the stop time, `output_interval` the time between recorded rows,
    `record` the variables to record (besides speed, distance and fuel), all in s."""
    summary, names, columns = _native.run(
        os.fspath(cycle),
        _assignments(params),
        vehicle=None if vehicle is None else os.fspath(vehicle),
        step=float(step),
        stop=None if stop is None else float(stop),
        output_interval=None if output_interval is None else float(output_interval),
        record=None if record is None else [str(r) for r in record],
    )
    return Result(json.loads(summary), names, columns)


def cycles() -> pd.DataFrame:
    """The bundled drive cycles with their statistics (SI units), one row each."""
    return pd.DataFrame(_native.cycles())


def vehicles() -> pd.DataFrame:
    """The vehicle library (the names `run(vehicle=...)` takes), the reference first, one row
    each: `name`, `description`, `mass_kg`, `rated_power_w`, the road load on the level at 50 and
    100 km/h (`road_load_50_km_h_n`, `road_load_100_km_h_n`) and the EPA label's figures
    (`label_city_mpg`, `label_highway_mpg`, mpg US; NaN where the file gives none), as
    `vehsim vehicles` lists them."""
    return pd.DataFrame(_native.vehicles())


def _points(
    grid: Mapping[str, Iterable[Any]] | None,
    points: pd.DataFrame | None,
    cycles: Sequence[str | os.PathLike] | None,
) -> tuple[list[str], list[tuple[str, dict[str, Any]]]]:
    """The sweep's points in the order of `vehsim sweep`: (parameter names, [(cycle, values)])."""
    cycle_names = [os.fspath(c) for c in (cycles if cycles is not None else ["udds"])]
    if isinstance(cycles, (str, os.PathLike)):
        cycle_names = [os.fspath(cycles)]
    if (grid is None) == (points is None):
        raise ValueError("give one of grid= (name -> values) or points= (a DataFrame)")
    if grid is not None:
        names = [str(n) for n in grid]
        axes = []
        for name in names:
            values = grid[name]
            values = [values] if isinstance(values, (str, bytes)) else list(values)
            if not values:
                raise ValueError(f"grid: `{name}` has no values")
            axes.append(values)
        # Every combination, the last axis fastest, for each cycle (the cycle slowest).
        combos = list(itertools.product(*axes))
        out = [(c, dict(zip(names, combo))) for c in cycle_names for combo in combos]
        return names, out
    if not isinstance(points, pd.DataFrame):
        raise TypeError("points= must be a pandas DataFrame (one point per row)")
    names = [str(c) for c in points.columns if c != "cycle"]
    for name in names:
        if "." not in name:
            raise ValueError(
                f"points: column `{name}` is neither `cycle` nor a component.variable name"
            )
    out = []
    for row in points.to_dict("records"):
        values = {n: row[n] for n in names}
        if "cycle" in points.columns:
            out.append((str(row["cycle"]), values))
        else:
            out.extend((c, dict(values)) for c in cycle_names)
    if not out:
        raise ValueError("points: no rows")
    return names, out


def _native_points(names, points) -> list[tuple[str, list[tuple[str, str]]]]:
    def assignments(values):
        return [
            (n, _text(values[n]))
            for n in names
            if not (isinstance(values[n], float) and math.isnan(values[n]))
        ]

    return [(cycle, assignments(values)) for cycle, values in points]


def _frame(names, points, rows) -> pd.DataFrame:
    """The sweep's table: `cycle`, the parameters, the figures (NaN for a failed point),
    `status` and `error`."""
    table: dict[str, Any] = {"cycle": [c for c, _ in points]}
    for n in names:
        table[n] = [values[n] for _, values in points]
    figures = np.full((len(rows), len(OUTCOME_COLUMNS)), np.nan)
    for i, (values, _) in enumerate(rows):
        if values is not None:
            figures[i] = values
    for k, n in enumerate(OUTCOME_COLUMNS):
        table[n] = figures[:, k]
    table["status"] = ["ok" if values is not None else "failed" for values, _ in rows]
    table["error"] = [error for _, error in rows]
    return pd.DataFrame(table)


def sweep(
    grid: Mapping[str, Iterable[Any]] | None = None,
    points: pd.DataFrame | None = None,
    cycles: Sequence[str | os.PathLike] | None = None,
    step: float = SWEEP_STEP_S,
    client: Any = None,
    chunk_size: int | None = None,
    jobs: int | None = None,
    on_chunk: Any = None,
) -> pd.DataFrame:
    """Run every point over each cycle, as `vehsim sweep` does, and return its table as a
    DataFrame, one row per point and cycle: `cycle`, the parameters, the figures
    (OUTCOME_COLUMNS) and `status` (`ok` or `failed`) and `error`.

    grid: {`component.variable`: values} — every combination, for each of `cycles`.
    points: a DataFrame of `component.variable` columns, one point per row, and optionally a
        `cycle` column (else each row runs over each of `cycles`).
    cycles: bundled names or CSV files [default: udds].
    step: the communication step, s [default: SWEEP_STEP_S, 0.1, the fast setting, as `vehsim
        sweep`; DEFAULT_STEP_S, 0.01, gives `vehsim.run`'s converged figures].
    client: a `dask.distributed.Client`: the points are run on its workers in chunks of
        `chunk_size` points (each worker process keeps its FMU instances, reset between runs);
        rows are gathered as chunks finish, a chunk of a worker that dies is run again
        elsewhere. `on_chunk(done, total)` is called after each chunk.
    jobs: threads of this process without a client [default: one per core].

    A bad name or value in the first point raises SetupError before anything runs; a point
    that fails later has `status` `failed` and its `error`.
    """
    names, pts = _points(grid, points, cycles)
    native = _native_points(names, pts)
    if client is None:
        threads = jobs if jobs is not None else (os.cpu_count() or 1)
        rows = _native.sweep_rows(native, step=float(step), threads=max(1, int(threads)))
        if on_chunk is not None:
            on_chunk(len(rows), len(rows))
    else:
        from . import _dask

        rows = _dask.sweep_rows(client, native, float(step), chunk_size, on_chunk)
    return _frame(names, pts, rows)

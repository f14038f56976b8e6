"""Throughput of sweeps, in one invocation: runs per second of `vehsim sweep --jobs 1` and
`--jobs 2` (the command line, a process per sweep), of vehsim.sweep in this process on 1 and 2
threads, and of vehsim.sweep on a Dask LocalCluster of 1 and 2 worker processes (one thread
each); and the Dask overhead per run, against the in-process sweep of as many threads.

    .venv/bin/python scripts/bench_dask.py [--points 24] [--cycle udds] [--repeats 3] [--step 0.01]

The step is 0.01 s unless --step says otherwise (the figures of BENCHMARKS.md were taken there;
a sweep's own default is the fast setting, 0.1 s).

Needs the vehsim wheel in .venv (see docs/python.md) and the release build of `vehsim`
(cargo build --release). Each figure is the best of --repeats; the clusters are started, and
each worker has run one point (its FMUs unpacked), before they are timed. The load average of
the machine before and after is printed with the figures: on a shared machine it says how far
they can be trusted.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import vehsim

ROOT = pathlib.Path(__file__).resolve().parents[1]


def grid(points: int) -> dict:
    return {"powertrain.vehicle.mass": [1200 + 10 * k for k in range(points)]}


def best(repeats: int, run) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        run()
        times.append(time.perf_counter() - started)
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=24)
    parser.add_argument("--cycle", default="udds")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--step", type=float, default=vehsim.DEFAULT_STEP_S)
    parser.add_argument("--vehsim", default=str(ROOT / "target" / "release" / "vehsim"))
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    points = args.points
    load_before = os.getloadavg()
    masses = ",".join(str(m) for m in grid(points)["powertrain.vehicle.mass"])
    results: list[tuple[str, float]] = []
    with tempfile.TemporaryDirectory() as out:
        for jobs in (1, 2):
            command = [args.vehsim, "sweep", "--grid", f"powertrain.vehicle.mass={masses}",
                       "--cycle", args.cycle, "--step", str(args.step), "--jobs", str(jobs),
                       "-q", "--out", out]
            seconds = best(args.repeats, lambda: subprocess.run(command, check=True))
            results.append((f"vehsim sweep --jobs {jobs}", seconds))
    step = args.step
    vehsim.sweep(grid=grid(1), cycles=[args.cycle], step=step, jobs=1)  # FMUs unpacked here
    for jobs in (1, 2):
        seconds = best(args.repeats, lambda: vehsim.sweep(grid=grid(points), cycles=[args.cycle],
                                                          step=step, jobs=jobs))
        results.append((f"vehsim.sweep, {jobs} thread(s)", seconds))
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            # Each worker unpacks its FMUs before the timing.
            vehsim.sweep(grid=grid(workers), cycles=[args.cycle], step=step, client=client,
                         chunk_size=1)
            seconds = best(args.repeats, lambda: vehsim.sweep(
                grid=grid(points), cycles=[args.cycle], step=step, client=client))
            results.append((f"vehsim.sweep on Dask, {workers} worker(s)", seconds))
    load_after = os.getloadavg()
    print(f"{points} runs of {args.cycle} at {step} s per sweep, best of {args.repeats}; "
          f"{os.cpu_count()} cores, load average (1, 5, 15 min) "
          f"{' '.join(f'{x:.2f}' for x in load_before)} before, "
          f"{' '.join(f'{x:.2f}' for x in load_after)} after")
    for name, seconds in results:
        print(f"  {name:<36} {seconds:7.3f} s  {points / seconds:7.2f} runs/s")
    timing = dict(results)
    for n in (1, 2):
        local = timing[f"vehsim.sweep, {n} thread(s)"]
        dask = timing[f"vehsim.sweep on Dask, {n} worker(s)"]
        cli = timing[f"vehsim sweep --jobs {n}"]
        print(f"  Dask overhead, {n} worker(s): {(dask - local) / points * 1000:+.2f} ms per run "
              f"against vehsim.sweep on {n} thread(s), {(dask - cli) / points * 1000:+.2f} ms "
              f"against vehsim sweep --jobs {n}; Dask / --jobs {n}: {cli / dask:.2f}x the runs/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

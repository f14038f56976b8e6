"""Code shared by the fmpy tests: where the packaged FMUs are, and a thin wrapper over
fmpy's FMU2Slave that addresses variables by name and records what the FMU logs."""

from __future__ import annotations

import ctypes
import os
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = range(5)


def target_dir() -> pathlib.Path:
    """cargo's target directory: CARGO_TARGET_DIR (relative to the repository root) or target/."""
    configured = os.environ.get("CARGO_TARGET_DIR")
    return REPO_ROOT / configured if configured else REPO_ROOT / "target"


def fmu_dir() -> pathlib.Path:
    """Where the build script packages the FMUs (it also tells the Rust code as VEHSIM_FMU_DIR)."""
    configured = os.environ.get("VEHSIM_FMU_DIR")
    return pathlib.Path(configured) if configured else target_dir() / "fmu"


def fmu_path(model_identifier: str) -> pathlib.Path:
    """The packaged FMU, or an AssertionError saying how to build it."""
    path = fmu_dir() / f"{model_identifier}.fmu"
    if not path.is_file():
        raise AssertionError(
            f"{path} does not exist: build and package the FMUs first with scripts/build_fmus.sh "
            "(cargo build --release runs the packaging build script)"
        )
    return path


def vehsim_command() -> list[str]:
    """The master's command line: `cargo run --release` rebuilds it when it is stale."""
    cargo = os.environ.get("CARGO") or shutil.which("cargo")
    if cargo is None:
        raise AssertionError("cargo is not on PATH: the comparison runs the vehsim master through cargo")
    return [cargo, "run", "--quiet", "--release", "--bin", "vehsim", "--"]


def run_vehsim(*arguments: str, timeout_s: float = 1200) -> subprocess.CompletedProcess:
    command = vehsim_command() + list(arguments)
    completed = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=timeout_s)
    if completed.returncode != 0:
        raise AssertionError(
            f"`{' '.join(command)}` exited with {completed.returncode}\n"
            f"stdout:\n{completed.stdout}\nstderr:\n{completed.stderr}"
        )
    return completed


class Slave:
    """One instance of an FMU through fmpy's FMI 2.0 co-simulation API.

    Variables are addressed by name; `logged` collects the (formatted) messages the FMU sends to
    the logger callback, so tests can check that an error names what went wrong."""

    def __init__(self, path: pathlib.Path, unzip_dir: pathlib.Path, instance_name: str | None = None):
        self.description = read_model_description(str(path))
        self.unzip_dir = unzip_dir
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.logged: list[tuple[int, str, str]] = []
        self._callbacks = self._make_callbacks()
        cs = self.description.coSimulation
        self.fmu = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=cs.modelIdentifier,
            instanceName=instance_name or cs.modelIdentifier,
        )
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=False)
        self._freed = False

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        def logger(_environment, _instance, status, category, message):
            self.logged.append((status, _decode(category), _decode(message)))

        callbacks = fmi2CallbackFunctions()
        # Kept on the instance: ctypes callbacks must outlive every call into the FMU.
        self._logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.logger = self._logger
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # A native proxy formats the variadic message before it reaches Python.
        addLoggerProxy(ctypes.byref(callbacks))
        return callbacks

    def messages(self) -> str:
        return "\n".join(message for _, _, message in self.logged)

    # Variables -------------------------------------------------------------------------------

    def variable(self, name: str):
        try:
            return self.variables[name]
        except KeyError:
            raise AssertionError(
                f"{self.description.coSimulation.modelIdentifier} has no variable `{name}`"
            ) from None

    def vr(self, name: str) -> int:
        return self.variable(name).valueReference

    def start(self, name: str) -> float:
        """A variable's start value from the model description, as a number."""
        start = self.variable(name).start
        if start is None:
            raise AssertionError(f"`{name}` has no start value in the model description")
        return float(start == "true") if start in ("true", "false") else float(start)

    def set_values(self, values: dict[str, float | int | bool | str]) -> None:
        for name, value in values.items():
            variable = self.variable(name)
            if variable.type == "Real":
                self.fmu.setReal([variable.valueReference], [float(value)])
            elif variable.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([variable.valueReference], [int(value)])
            elif variable.type == "Boolean":
                self.fmu.setBoolean([variable.valueReference], [bool(value)])
            else:
                self.fmu.setString([variable.valueReference], [str(value)])

    def get(self, name: str):
        variable = self.variable(name)
        if variable.type == "Real":
            return self.fmu.getReal([variable.valueReference])[0]
        if variable.type in ("Integer", "Enumeration"):
            return self.fmu.getInteger([variable.valueReference])[0]
        if variable.type == "Boolean":
            return self.fmu.getBoolean([variable.valueReference])[0]
        return self.fmu.getString([variable.valueReference])[0].decode()

    def get_reals(self, names: list[str]) -> list[float]:
        return self.fmu.getReal([self.vr(name) for name in names])

    # Life cycle ------------------------------------------------------------------------------

    def initialize(self, values: dict | None = None, start_time: float = 0.0, stop_time: float | None = None) -> None:
        """setupExperiment, then parameters and start inputs in initialization mode, then exit."""
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.set_values(values or {})
        self.fmu.exitInitializationMode()

    def free(self) -> None:
        if not self._freed:
            self._freed = True
            self.fmu.freeInstance()

    def __enter__(self) -> "Slave":
        return self

    def __exit__(self, *_exc) -> None:
        self.free()


def _decode(text: bytes | None) -> str:
    return text.decode("utf-8", "replace") if text else ""


def expect_fmi_error(call, *args, status: int = FMI2_ERROR) -> FMICallException:
    """Call an fmpy function that must fail with `status` (fmi2Error by default)."""
    try:
        call(*args)
    except FMICallException as error:
        assert error.status == status, f"{error.function} returned status {error.status}, expected {status}"
        return error
    raise AssertionError(f"{getattr(call, '__name__', call)}{args} succeeded but must fail")


class Trace:
    """Outputs of a stepped simulation, as numpy arrays by variable name (`trace["vehicle.speed"]`)."""

    def __init__(self, names: list[str]):
        self.names = names
        self.rows: list[list[float]] = []

    def record(self, time: float, values: list[float]) -> None:
        self.rows.append([time, *values])

    def __getitem__(self, name: str) -> np.ndarray:
        column = 0 if name == "time" else self.names.index(name) + 1
        return np.array([row[column] for row in self.rows])


def step_plant(slave: Slave, inputs, stop_time: float, step: float, outputs: list[str]) -> Trace:
    """Steps an initialized instance from t = 0 to `stop_time`. `inputs(t)` gives the inputs for
    the step t -> t + step as a dict of name -> value; outputs are recorded at every
    communication point, t = 0 included."""
    trace = Trace(outputs)
    vrs = [slave.vr(name) for name in outputs]
    trace.record(0.0, slave.fmu.getReal(vrs))
    steps = round(stop_time / step)
    for n in range(steps):
        t = n * step
        slave.set_values(inputs(t))
        slave.fmu.doStep(t, step)
        trace.record((n + 1) * step, slave.fmu.getReal(vrs))
    return trace


def unpack(path: pathlib.Path) -> pathlib.Path:
    """Extracts an FMU into a new temporary folder (removed by the caller's fixture)."""
    return pathlib.Path(extract(str(path), unzipdir=tempfile.mkdtemp(prefix=path.stem + "-")))

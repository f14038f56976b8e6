"""Fixtures of the fmpy tests: the packaged FMUs (target/fmu/*.fmu, built by
scripts/build_fmus.sh), unpacked once per test run, and instances freed after each test.
A missing FMU fails every test that needs it, with the command that builds it."""

import shutil

import pytest

import support


def _packaged(model_identifier: str):
    try:
        return support.fmu_path(model_identifier)
    except AssertionError as missing:
        pytest.fail(str(missing), pytrace=False)


@pytest.fixture(scope="session")
def powertrain_fmu():
    return _packaged("powertrain")


@pytest.fixture(scope="session")
def driver_fmu():
    return _packaged("driver")


@pytest.fixture(params=["powertrain", "driver"])
def any_fmu(request):
    """Each FMU in turn, for the checks both must pass."""
    return _packaged(request.param)


def _unpacked(path):
    folder = support.unpack(path)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="session")
def powertrain_dir(powertrain_fmu):
    yield from _unpacked(powertrain_fmu)


@pytest.fixture(scope="session")
def driver_dir(driver_fmu):
    yield from _unpacked(driver_fmu)


def _factory(path, folder):
    created = []

    def new(instance_name=None):
        slave = support.Slave(path, folder, instance_name)
        created.append(slave)
        return slave

    yield new
    for slave in created:
        slave.free()


@pytest.fixture
def powertrain(powertrain_fmu, powertrain_dir):
    """`powertrain()` instantiates the plant; every instance is freed after the test."""
    yield from _factory(powertrain_fmu, powertrain_dir)


@pytest.fixture
def driver(driver_fmu, driver_dir):
    """`driver()` instantiates the driver/controller; every instance is freed after the test."""
    yield from _factory(driver_fmu, driver_dir)

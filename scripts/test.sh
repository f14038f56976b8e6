#!/usr/bin/env bash
# The test command. From a fresh Debian machine with a Rust toolchain: installs what the tests
# need (libclang for the bindgen bindings of the FMI headers, valgrind for the memcheck test of
# the FMUs, the Python test environment, and the cross toolchains of the FMU platforms: mingw-w64
# and wine for win64, zig with cargo-zigbuild for linux64 against glibc 2.17, aarch64 Linux and
# darwin64, qemu-user for running aarch64), builds and packages the FMUs for every platform,
# cross-builds vehsim for Windows and for glibc 2.17, then runs every check: formatting, clippy,
# the Rust tests (tests/platforms.rs runs the platform checks) and the fmpy tests. A failing
# setup or build stops at once; the checks all run, and the last line says which failed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export DEBIAN_FRONTEND=noninteractive
started=$SECONDS

elapsed() {
    local seconds=$(($SECONDS - $1))
    printf '%dm%02ds' $((seconds / 60)) $((seconds % 60))
}

# Each section's heading carries the time since the start, so a slow step shows in the log.
section() {
    echo
    echo "==> [$(elapsed "$started")] $*"
}

# Debian packages the build needs; installed only when missing (needs root, as on CI).
install_system_packages() {
    # binutils: objdump for the symbol-version and DLL checks; llvm: llvm-objdump for the Mach-O
    # checks of the macOS binaries; the rest: the platform toolchains.
    local wanted=(libclang-dev valgrind binutils llvm gcc-mingw-w64-x86-64 wine64 qemu-user
        libc6-arm64-cross)
    python3 -c 'import ensurepip, venv' 2>/dev/null || wanted+=(python3-venv)
    local missing=() package
    for package in "${wanted[@]}"; do
        dpkg -s "$package" >/dev/null 2>&1 || missing+=("$package")
    done
    if ((${#missing[@]} == 0)); then
        echo "system packages present: ${wanted[*]}"
        return
    fi
    if ((EUID != 0)); then
        echo "test.sh: missing Debian packages ${missing[*]}; install them as root: apt-get install ${missing[*]}" >&2
        exit 1
    fi
    apt-get update
    apt-get install -y --no-install-recommends "${missing[@]}"
}

for tool in cargo python3; do
    command -v "$tool" >/dev/null || { echo "test.sh: $tool is not on PATH" >&2; exit 1; }
done

section "system packages"
install_system_packages

section "Python test environment"
bash scripts/setup_venv.sh

# The Rust standard libraries of the FMU platforms' targets; added only when missing.
install_rust_targets() {
    local wanted=(x86_64-pc-windows-gnu aarch64-unknown-linux-gnu x86_64-apple-darwin
        aarch64-apple-darwin)
    local installed missing=() target
    installed="$(rustup target list --installed)"
    for target in "${wanted[@]}"; do
        grep -qx "$target" <<<"$installed" || missing+=("$target")
    done
    if ((${#missing[@]} == 0)); then
        echo "Rust targets present: ${wanted[*]}"
        return
    fi
    rustup target add "${missing[@]}"
}

# zig and cargo-zigbuild, both pinned, from PyPI into target/tools/zig (build.rs looks there);
# made again only when the pins change.
zig_pins=("ziglang==0.17.0" "cargo-zigbuild==0.24.0")
install_zig_tools() {
    local tools="$target/tools/zig"
    local pins
    pins="$(printf '%s\n' "${zig_pins[@]}")"
    if [[ -f "$tools/pins.txt" && "$(cat "$tools/pins.txt")" == "$pins" ]] \
        && "$tools/bin/python3" -m ziglang version >/dev/null 2>&1 \
        && "$tools/bin/cargo-zigbuild" --version >/dev/null 2>&1; then
        echo "zig tools present: ${zig_pins[*]}"
        return
    fi
    rm -rf "$tools"
    python3 -m venv "$tools"
    "$tools/bin/pip" install --quiet --disable-pip-version-check "${zig_pins[@]}"
    # Written last: build.rs reruns when it changes.
    printf '%s\n' "$pins" >"$tools/pins.txt"
    echo "zig tools installed: ${zig_pins[*]}"
}

target="${CARGO_TARGET_DIR:-target}"
[[ "$target" = /* ]] || target="$root/$target"

section "cross toolchains"
install_rust_targets
install_zig_tools
# Every platform, so a missing toolchain fails the build instead of leaving a platform out.
export VEHSIM_FMU_PLATFORMS=linux64,win64,darwin64,aarch64-linux

# --- fmi-sim (rust-fmi), for the importer matrix (tests/fmpy/test_importer_matrix.py) -------
# Pinned, and built only when missing: into cargo's own bin folder, which outlives a fresh clone.
# A debug build (about a third of the release build's compile time): it only runs each FMU's
# short default experiment.
FMI_SIM_VERSION=0.7.0
install_fmi_sim() {
    local root="${CARGO_HOME:-$HOME/.cargo}"
    if cargo install --list --root "$root" | grep -qx "fmi-sim v$FMI_SIM_VERSION:"; then
        echo "fmi-sim $FMI_SIM_VERSION is installed in $root/bin"
        return
    fi
    cargo install fmi-sim --version "$FMI_SIM_VERSION" --locked --debug --force --root "$root"
}
section "fmi-sim"
install_fmi_sim
# --- end of fmi-sim ----------------------------------------------------------------------------

section "build and package the FMUs"
step_started=$SECONDS
bash scripts/build_fmus.sh
echo "built in $(elapsed "$step_started")"

# vehsim itself for Windows (run under wine by tests/platforms.rs) and against glibc 2.17, in the
# `portable` profile (unoptimised: these builds only check that vehsim builds and runs there).
section "cross-build vehsim: win64, linux64 (glibc 2.17)"
step_started=$SECONDS
cargo build --profile portable --target x86_64-pc-windows-gnu --bin vehsim
PATH="$target/tools/zig/bin:$PATH" "$target/tools/zig/bin/cargo-zigbuild" zigbuild --profile portable \
    --target x86_64-unknown-linux-gnu.2.17 --bin vehsim
echo "cross-built in $(elapsed "$step_started")"

# The Python package (python/): its wheel built by maturin (pinned in scripts/requirements.txt)
# into target/wheels at manylinux2014 (glibc 2.17, whatever the build host's glibc): `--zig`
# links it with the zig of target/tools/zig (maturin finds it as `python3 -m ziglang` there),
# and maturin checks the result against that policy; installed into .venv without its
# dependencies (pinned there already). tests/python/test_package_wheel.py checks the tag and
# the glibc symbol versions of the installed module.
section "the vehsim wheel"
step_started=$SECONDS
rm -rf "$target/wheels"
PATH="$target/tools/zig/bin:$PATH" PYO3_PYTHON="$root/.venv/bin/python" .venv/bin/maturin build \
    --release --zig --compatibility manylinux2014 --manifest-path python/Cargo.toml \
    --out "$target/wheels"
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --force-reinstall \
    "$target"/wheels/vehsim-*.whl
echo "built and installed $(basename "$target"/wheels/vehsim-*.whl) in $(elapsed "$step_started")"

# The checks. Each runs even when an earlier one failed.
failed=()
passed=()
check() {
    local name=$1
    shift
    section "$name: $*"
    local step_started=$SECONDS
    if "$@"; then
        passed+=("$name")
        echo "$name: ok in $(elapsed "$step_started")"
    else
        failed+=("$name")
        echo "$name: FAILED in $(elapsed "$step_started")"
    fi
}

# pytest exits 5 when it collected no test: that is a failure here, not a pass.
pytest_fmpy() {
    local status=0
    .venv/bin/python -m pytest --durations=25 tests/fmpy tests/python "$@" || status=$?
    if ((status == 5)); then
        echo "pytest collected no tests in tests/fmpy and tests/python" >&2
    fi
    return "$status"
}

check fmt cargo fmt --all --check
# --release: the build scripts and proc-macros of the release build above serve it too.
check clippy cargo clippy --release --workspace --all-targets -- -D warnings
# Release: the closed-loop car tests simulate whole drive cycles, and the release build of the
# dependencies is already there from packaging the FMUs.
# The property-based fuzz tests draw their cases from this seed, so a CI run is reproducible;
# set PROPTEST_RNG_SEED (and PROPTEST_CASES) to explore other cases.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261213}"
check cargo-test cargo test --workspace --release
# The crates a Rust user depends on, as they would be published (in this order: fmi2, vehicle,
# powertrain, driver, cycle, vehsim), each verified by a build of the packaged crate alone
# against the others as packaged (cargo's temporary local registry): the packaged vehsim builds
# the FMUs it embeds from the packaged FMU crates' sources. For linux64 only: the other
# platforms' libraries are the same sources, built and tested above.
# Cargo takes a registry crate's version for immutable, also in its temporary local registry:
# it reuses the source it unpacked (in a folder named `-<hash>`) and what it built from it, so
# an earlier run's crates would be verified instead of today's. Both are removed first.
workspace_crates=(fmi2 vehicle powertrain driver cycle vehsim)
for crate in "${workspace_crates[@]}"; do
    rm -rf "${CARGO_HOME:-$HOME/.cargo}"/registry/src/-*/"$crate"-0.1.0 \
        target/debug/.fingerprint/"$crate"-* target/debug/build/"$crate"-* \
        target/debug/deps/lib"$crate"-* target/debug/deps/"$crate"-*
done
check package env VEHSIM_FMU_PLATFORMS=linux64 \
    cargo package --workspace --exclude vehsim-python --allow-dirty --quiet
check pytest pytest_fmpy

echo
if ((${#failed[@]} == 0)); then
    echo "test.sh: all checks passed (${passed[*]}) in $(elapsed "$started")"
else
    echo "test.sh: FAILED: ${failed[*]}; passed: ${passed[*]:-none} ($(elapsed "$started"))"
    exit 1
fi

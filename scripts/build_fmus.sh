#!/usr/bin/env bash
# Builds the FMU libraries in release and packages target/fmu/powertrain.fmu, driver.fmu and
# cycle.fmu. The work is done by the master's build script (build.rs), which a
# release build of the master runs; this also builds the `vehsim` binary.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

target="${CARGO_TARGET_DIR:-target}"
[[ "$target" = /* ]] || target="$root/$target"
fmu_dir="$target/fmu"
ids=(powertrain driver cycle)

missing() {
    local id
    for id in "${ids[@]}"; do
        [[ -f "$fmu_dir/$id.fmu" ]] || return 0
    done
    return 1
}

cargo build --release -p vehsim
if missing; then
    # The build script reruns only when its inputs change; an archive deleted since the last
    # build is made again by marking the build script changed.
    touch build.rs
    cargo build --release -p vehsim
fi
if missing; then
    echo "build_fmus: the build did not produce $fmu_dir/{powertrain,driver,cycle}.fmu" >&2
    exit 1
fi

for id in "${ids[@]}"; do
    printf 'build_fmus: %s (%s bytes)\n' "$fmu_dir/$id.fmu" "$(stat -c %s "$fmu_dir/$id.fmu")"
done

#!/usr/bin/env bash
# Time ambidex against Pinocchio C++ and MuJoCo on this machine, in one go, and print a Markdown
# table of medians and ratios (ambidex / other). See tools/speed/README.md.
#
#   tools/speed/run.sh
#
# Environment: SHARED_MODELS (default: the repo's ../shared/models), SPEED_PINOCCHIO_LIB=1 (call
# the algorithms compiled into the wheel's libpinocchio_default.so instead of compiling them from
# the headers), PYTHON (for tools/crosscheck/setup.sh).
# Outputs (raw side outputs, logs, the table) go to target/speed/; criterion's files to
# target/speed/criterion (CRITERION_HOME), so target/criterion's baselines are left alone.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
models="${SHARED_MODELS:-$root/../shared/models}"
out="$root/target/speed"
export CRITERION_HOME="$out/criterion"

die() {
    echo "speed: $*" >&2
    exit 1
}
show_log() {  # the tail of a failed step's log
    echo "--- last lines of $1:" >&2
    tail -n 30 "$1" >&2 || true
}

for f in two_gripper.urdf dual_arm_hand.urdf arm_hand.urdf two_gripper_box_planar_rk4.xml; do
    [[ -f "$models/$f" ]] || die "missing $models/$f (set SHARED_MODELS)"
done
command -v g++ >/dev/null || die "g++ not found"
command -v cargo >/dev/null || die "cargo not found"
mkdir -p "$out"

# --- The venv: Pinocchio (tools/crosscheck/setup.sh), plus build-only headers and MuJoCo. ---
bash "$root/tools/crosscheck/setup.sh" || die "tools/crosscheck/setup.sh failed"
py="$root/tools/crosscheck/.venv/bin/python"
site="$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
prefix="$site/cmeel.prefix"
[[ -f "$prefix/lib/libpinocchio_default.so" && -d "$prefix/include/pinocchio" ]] \
    || die "no Pinocchio C++ files under $prefix"
pip_install() {
    timeout 600 "$py" -m pip install --quiet --disable-pip-version-check --no-input "$@"
}
need=()
# Eigen 3.4.1 (eigenpy's build pin) and urdfdom-headers 3 (the version libpinocchio_parsers was
# built against, PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3): headers only, for the build.
[[ -f "$prefix/include/eigen3/Eigen/Core" ]] || need+=("cmeel-eigen==3.4.1")
[[ -f "$prefix/include/urdfdom_headers/urdf_model/model.h" ]] || need+=("cmeel-urdfdom-headers==3.0.0")
if ((${#need[@]})); then
    echo "speed: installing ${need[*]} into tools/crosscheck/.venv" >&2
    pip_install "${need[@]}" || die "pip install ${need[*]} failed"
fi
mujoco_skip=""
if ! "$py" -c 'import mujoco' 2>/dev/null; then
    echo "speed: installing mujoco==4.0.0 into tools/crosscheck/.venv" >&2
    if ! pip_install "mujoco==4.0.0" >"$out/mujoco_install.log" 2>&1 \
        || ! "$py" -c 'import mujoco' 2>/dev/null; then
        mujoco_skip="skipped: mujoco could not be installed ($(tail -n 1 "$out/mujoco_install.log"))"
        echo "speed: $mujoco_skip" >&2
    fi
fi

# --- Build the Pinocchio benchmark (reused while its source, flags and compiler are the same). ---
# -march=x86-64 -mtune=generic: the baseline target of Rust's default x86_64-unknown-linux-gnu
# (SSE2, no AVX), which the ambidex benches are built for (no target-cpu set in the repo).
cxxflags=(-std=c++17 -O3 -DNDEBUG -march=x86-64 -mtune=generic
    -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
    -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12)
bin="$out/pinocchio_bench"
if [[ "${SPEED_PINOCCHIO_LIB:-0}" == 1 ]]; then
    cxxflags+=(-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
    bin="$out/pinocchio_bench_lib"
fi
src="$here/pinocchio_bench.cpp"
cmd=(g++ "${cxxflags[@]}" -I"$prefix/include" -I"$prefix/include/eigen3"
    -I"$prefix/include/urdfdom_headers" "$src" -o "$bin.tmp"
    -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_parsers -lpinocchio_default)
stamp="$( { sha256sum "$src"; printf '%s\n' "${cmd[@]}"; g++ --version | head -n 1; } | sha256sum)"
if [[ -x "$bin" && -f "$bin.stamp" && "$(cat "$bin.stamp")" == "$stamp" ]]; then
    echo "speed: reusing $bin" >&2
else
    echo "speed: compiling $src (one g++ job, about 2 min)" >&2
    rm -f "$bin" "$bin.stamp"
    "${cmd[@]}" >"$out/pinocchio_build.log" 2>&1 \
        || { show_log "$out/pinocchio_build.log"; die "the Pinocchio benchmark did not compile"; }
    mv "$bin.tmp" "$bin"
    echo "$stamp" >"$bin.stamp"
fi

# --- Build the ambidex benches first, so no compile runs between the timed halves. ---
echo "speed: building the ambidex benches (cargo -j 1)" >&2
(cd "$root" && cargo bench -j 1 -p ambidex --bench dynamics --bench sim --no-run) \
    >"$out/cargo_build.log" 2>&1 || { show_log "$out/cargo_build.log"; die "cargo bench --no-run failed"; }

# --- Time, each engine back to back with ambidex. ---
load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
rm -f "$out"/pinocchio.txt "$out"/mujoco.txt "$out"/ambidex_dynamics.txt "$out"/ambidex_sim.txt
echo "speed: timing Pinocchio" >&2
"$bin" "$models/two_gripper.urdf" "$models/dual_arm_hand.urdf" >"$out/pinocchio.txt" 2>"$out/pinocchio.err" \
    || { show_log "$out/pinocchio.err"; die "the Pinocchio benchmark failed"; }
echo "speed: timing ambidex (benches/dynamics.rs)" >&2
(cd "$root" && cargo bench -j 1 -p ambidex --bench dynamics -- --output-format bencher \
    '^(dynamics/(crba|rnea|forward_dynamics)(_dual_arm_hand)?|kinematics/fk_4_tip_jacobians)$') \
    >"$out/ambidex_dynamics.txt" 2>"$out/ambidex_dynamics.err" \
    || { show_log "$out/ambidex_dynamics.err"; die "cargo bench --bench dynamics failed"; }
if [[ -z "$mujoco_skip" ]]; then
    echo "speed: timing MuJoCo" >&2
    "$py" "$here/mujoco_bench.py" "$models/two_gripper_box_planar_rk4.xml" >"$out/mujoco.txt" 2>"$out/mujoco.err" \
        || { show_log "$out/mujoco.err"; die "the MuJoCo benchmark failed"; }
    "$py" "$here/mujoco_bench.py" --robot "$models/arm_hand.urdf" >>"$out/mujoco.txt" 2>>"$out/mujoco.err" \
        || { show_log "$out/mujoco.err"; die "the MuJoCo robot benchmark failed"; }
else
    echo "$mujoco_skip" >"$out/mujoco.txt"
fi
echo "speed: timing ambidex (benches/sim.rs)" >&2
(cd "$root" && cargo bench -j 1 -p ambidex --bench sim -- --output-format bencher \
    '^(sim/rk4_step|sim/rk4_step_robot_arm_hand|closed_loop/case_study)$') \
    >"$out/ambidex_sim.txt" 2>"$out/ambidex_sim.err" \
    || { show_log "$out/ambidex_sim.err"; die "cargo bench --bench sim failed"; }

# --- The table. ---
echo >&2
echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average $load_start before timing," \
    "$(cut -d' ' -f1-3 /proc/loadavg) after; ambidex $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')" \
    | tee "$out/table.md"
echo | tee -a "$out/table.md"
set +e
"$py" "$here/table.py" "$out" "$CRITERION_HOME" | tee -a "$out/table.md"
status="${PIPESTATUS[0]}"
set -e
((status == 0)) || die "some figures are missing (raw outputs in $out)"

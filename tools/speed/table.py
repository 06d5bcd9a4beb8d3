"""Print tools/speed/run.sh's Markdown table from the raw outputs of both sides.

    python3 table.py OUT_DIR CRITERION_HOME

OUT_DIR holds pinocchio.txt and mujoco.txt (`bench NAME MEDIAN_NS MIN_NS MAX_NS` lines; mujoco.txt
may instead hold `skipped: REASON`) and ambidex_dynamics.txt and ambidex_sim.txt (criterion's
`--output-format bencher` lines, `test ID ... bench: N ns/iter (+/- SD)`, where N is criterion's
median). The ambidex median is taken with more digits from CRITERION_HOME/ID/new/estimates.json
when that file's median rounds to the printed one (i.e. it is from this run).
Exit status 1 when a row's ambidex or Pinocchio figure is missing.
"""

import json
import os
import re
import sys

BENCHER = re.compile(r"^test (\S+) \.\.\. bench:\s+([\d,]+) (ns|us|µs|ms|s)/iter")
SCALE = {"ns": 1.0, "us": 1e3, "µs": 1e3, "ms": 1e6, "s": 1e9}
RK4_STEPS = 20_000

# label, ambidex id, ambidex multiplier, other engine, its candidate ids (fastest is taken),
# figure in shared/models/README.md (ns)
ROWS = [
    ("kinematics/fk_4_tip_jacobians (two_gripper)", "kinematics/fk_4_tip_jacobians", 1,
     "Pinocchio", ["kinematics/fk_4_tip_jacobians@A", "kinematics/fk_4_tip_jacobians@B"], 860),
    ("dynamics/crba (two_gripper)", "dynamics/crba", 1,
     "Pinocchio", ["dynamics/crba@world", "dynamics/crba@local"], 730),
    ("dynamics/rnea (two_gripper)", "dynamics/rnea", 1,
     "Pinocchio", ["dynamics/rnea"], 1800),
    ("dynamics/forward_dynamics (two_gripper; Pinocchio: aba)", "dynamics/forward_dynamics", 1,
     "Pinocchio", ["dynamics/forward_dynamics@world", "dynamics/forward_dynamics@local"], None),
    ("dynamics/crba_dual_arm_hand", "dynamics/crba_dual_arm_hand", 1,
     "Pinocchio", ["dynamics/crba_dual_arm_hand@world", "dynamics/crba_dual_arm_hand@local"], 4200),
    ("dynamics/rnea_dual_arm_hand", "dynamics/rnea_dual_arm_hand", 1,
     "Pinocchio", ["dynamics/rnea_dual_arm_hand"], 6300),
    ("dynamics/forward_dynamics_dual_arm_hand (Pinocchio: aba)", "dynamics/forward_dynamics_dual_arm_hand", 1,
     "Pinocchio", ["dynamics/forward_dynamics_dual_arm_hand@world",
                   "dynamics/forward_dynamics_dual_arm_hand@local"], None),
    (f"sim/rk4_step × {RK4_STEPS}", "sim/rk4_step", RK4_STEPS,
     "MuJoCo", [f"mujoco/rk4_{RK4_STEPS}"], 0.64e9),
    ("closed_loop/case_study (4 s task)", "closed_loop/case_study", 1,
     "MuJoCo", [f"mujoco/rk4_{RK4_STEPS}"], 0.64e9),
    ("sim/rk4_step_robot_arm_hand (arm_hand.urdf alone, one RK4 step)", "sim/rk4_step_robot_arm_hand", 1,
     "MuJoCo", ["mujoco/rk4_robot_step"], None),
]

VARIANTS = {
    "A": "computeJointJacobians + updateFramePlacements + 4 × getFrameJacobian",
    "B": "forwardKinematics + updateFramePlacements + 4 × computeFrameJacobian(q, …)",
    "world": "Convention::WORLD",
    "local": "Convention::LOCAL",
}


def read(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read().splitlines()
    except FileNotFoundError:
        return []


def other_side(lines):
    out = {}
    for line in lines:
        parts = line.split()
        if len(parts) == 5 and parts[0] == "bench":
            out[parts[1]] = float(parts[2])
    return out


def ambidex_side(lines, criterion_home):
    out = {}
    for line in lines:
        m = BENCHER.match(line.strip())
        if not m:
            continue
        bench_id, value, unit = m.group(1), m.group(2), m.group(3)
        ns = float(value.replace(",", "")) * SCALE[unit]
        est = os.path.join(criterion_home, *bench_id.split("/"), "new", "estimates.json")
        try:
            with open(est, encoding="utf-8") as f:
                precise = json.load(f)["median"]["point_estimate"]
            if abs(precise - ns) <= 0.5 * SCALE[unit] + 1e-9:
                ns = precise
        except (OSError, KeyError, ValueError):
            pass
        out[bench_id] = ns
    return out


def fmt(ns):
    if ns is None:
        return "—"
    if ns < 1e6:
        return f"{ns / 1e3:.2f} µs"
    if ns < 1e9:
        return f"{ns / 1e6:.1f} ms"
    return f"{ns / 1e9:.3f} s"


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    out_dir, criterion_home = sys.argv[1], sys.argv[2]
    pin_lines = read(os.path.join(out_dir, "pinocchio.txt"))
    mj_lines = read(os.path.join(out_dir, "mujoco.txt"))
    other = other_side(pin_lines) | other_side(mj_lines)
    amb = ambidex_side(read(os.path.join(out_dir, "ambidex_dynamics.txt")), criterion_home)
    amb |= ambidex_side(read(os.path.join(out_dir, "ambidex_sim.txt")), criterion_home)
    mujoco_skipped = next((l for l in mj_lines if l.startswith("skipped:")), None)

    missing = []
    chosen = []
    print("| bench | ambidex median | other engine | other median | ratio ambidex / other | other, shared/models/README.md |")
    print("| --- | ---: | --- | ---: | ---: | ---: |")
    for label, amb_id, mult, engine, other_ids, readme in ROWS:
        a = amb.get(amb_id)
        a = a * mult if a is not None else None
        found = [(other[i], i) for i in other_ids if i in other]
        o, oid = min(found) if found else (None, None)
        if a is None:
            missing.append(f"ambidex {amb_id}")
        if o is None and engine == "Pinocchio":
            missing.append(f"Pinocchio {other_ids[0].split('@')[0]}")
        ratio = f"{a / o:.2f}" if a is not None and o is not None else "—"
        name = engine
        if oid is not None and "@" in oid:
            variant = oid.split("@")[1]
            name = f"{engine} ({variant})"
            chosen.append(f"{label}: Pinocchio variant {variant} = {VARIANTS.get(variant, variant)}")
        if o is None and engine == "MuJoCo":
            name = "MuJoCo (skipped)"
        print(f"| {label} | {fmt(a)} | {name} | {fmt(o)} | {ratio} | {fmt(readme)} |")

    print()
    print("Notes:")
    print("- Medians. The machine is noisy (2 cores, other builds may run): each side runs back to "
          "back with the other, and only medians are quoted; rerun for a second opinion.")
    print("- Pinocchio: C++ built by tools/speed/run.sh; the fastest correct variant of each "
          "bench is shown:")
    for c in chosen:
        print(f"  - {c}")
    for key in sorted(other):
        if key.endswith("+symmetrize"):
            print(f"- Pinocchio's CRBA fills the upper triangle of M only (ambidex both); "
                  f"{key} (copying it to the lower one too): {fmt(other[key])}")
    for key in sorted(other):
        if "~" in key:
            print(f"- For reference, less work than ambidex's bench: Pinocchio {key}: {fmt(other[key])}")
    for line in pin_lines:
        if line.startswith(("build ", "check crba", "check fk")):
            print(f"- Pinocchio {line}")
    if mujoco_skipped:
        print(f"- MuJoCo {mujoco_skipped}")
    else:
        for line in mj_lines:
            if line.startswith(("version", "check")):
                print(f"- MuJoCo {line}")
        print("- MuJoCo: one `mj_step(m, d, nstep=20000)` from the `grip` keyframe (position "
              "actuators held at their keyframe targets); ambidex's sim/rk4_step is one step "
              "under held torques, ×20000; closed_loop/case_study adds the planner, the "
              "controller and recording over the same 20000 steps. mujoco/rk4_robot_step: "
              "arm_hand.urdf alone, one RK4 step (contacts and constraints off), the median "
              "over runs of 1000 steps; ambidex's sim/rk4_step_robot_arm_hand is the same.")
    if missing:
        print()
        print("Missing: " + ", ".join(missing), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

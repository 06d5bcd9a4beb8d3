"""MuJoCo timing for tools/speed/run.sh: 20 000 RK4 steps of the shared MJCF, the loop in C.

    python mujoco_bench.py MJCF [RUNS]
    python mujoco_bench.py --robot URDF [RUNS]

Each run resets the data to the model's first keyframe (`grip`: the two grippers holding the box,
controls at their targets), then times one `mujoco.mj_step(m, d, nstep=20000)` (4 s of model time
at 0.2 ms) with time.perf_counter. One untimed run first. Prints `bench mujoco/rk4_20000 MEDIAN_NS
MIN_NS MAX_NS` over the runs and a `check` line (model time, contacts, box pose at the end).

With --robot, the robot of a URDF alone (MuJoCo's own importer; contacts, constraints, springs
and dampers disabled, as in tools/crosscheck/mujoco_side.py), RK4 at 0.2 ms, falling under
gravity from q = 0 for 1000 steps (0.2 s of model time) per timed run, and prints
`bench mujoco/rk4_robot_step` as the time of one step, the counterpart of ambidex's
`sim/rk4_step_robot_arm_hand`.
"""

import math
import statistics
import sys
import time

import mujoco

STEPS = 20_000


ROBOT_STEPS = 1000
DISABLED = (mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            | mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_DAMPER)


def timed(m, d, reset, steps: int, runs: int):
    """The sorted wall times (s) of `runs` runs of `steps` steps from `reset()`, after one
    untimed run; None (with a message) if the state is not finite at the end."""

    def one() -> float:
        reset()
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=steps)
        return time.perf_counter() - t0

    one()
    times = sorted(one() for _ in range(runs))
    if not all(math.isfinite(x) for x in d.qpos):
        print("mujoco_bench: the state is not finite after the run", file=sys.stderr)
        return None
    return times


def robot(path: str, runs: int) -> int:
    m = mujoco.MjModel.from_xml_path(path)
    d = mujoco.MjData(m)
    m.opt.disableflags |= DISABLED
    m.opt.timestep = 2e-4
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.gravity[:] = [0.0, 0.0, -9.81]

    times = timed(m, d, lambda: mujoco.mj_resetData(m, d), ROBOT_STEPS, runs)
    if times is None:
        return 1
    print(f"version mujoco {mujoco.__version__} timestep {m.opt.timestep} nq {m.nq}")
    print(f"check model_time {d.time:.4f} q0 {d.qpos[0]:.6f}")
    ns = [t * 1e9 / ROBOT_STEPS for t in times]
    print(f"bench mujoco/rk4_robot_step {statistics.median(ns):.0f} {ns[0]:.0f} {ns[-1]:.0f}")
    return 0


def main() -> int:
    if len(sys.argv) >= 2 and sys.argv[1] == "--robot":
        if len(sys.argv) not in (3, 4):
            print(__doc__, file=sys.stderr)
            return 2
        return robot(sys.argv[2], int(sys.argv[3]) if len(sys.argv) == 4 else 7)
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    path = sys.argv[1]
    runs = int(sys.argv[2]) if len(sys.argv) == 3 else 7
    m = mujoco.MjModel.from_xml_path(path)
    d = mujoco.MjData(m)
    if m.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4:
        print(f"mujoco_bench: {path}: integrator is not RK4", file=sys.stderr)
        return 1
    if m.nkey < 1:
        print(f"mujoco_bench: {path}: no keyframe to start from", file=sys.stderr)
        return 1

    times = timed(m, d, lambda: mujoco.mj_resetDataKeyframe(m, d, 0), STEPS, runs)
    if times is None:
        return 1
    print(f"version mujoco {mujoco.__version__} timestep {m.opt.timestep} nq {m.nq}")
    print(
        f"check model_time {d.time:.4f} ncon {d.ncon} box "
        + " ".join(f"{x:.6f}" for x in d.qpos[-3:])
    )
    ns = [t * 1e9 for t in times]
    print(f"bench mujoco/rk4_{STEPS} {statistics.median(ns):.0f} {ns[0]:.0f} {ns[-1]:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""A stand-in for the `ambidex` binary's `fk`, `dynamics` and `simulate` commands, built on Pinocchio.

Only for testing pinocchio_check.py itself (subprocess calls, JSON parsing, the comparisons, the
verdict) before or without the Rust binary:

    tools/crosscheck/pinocchio_check.py --fixtures --ambidex tools/crosscheck/fake_ambidex.py

It prints the JSON of the public contract (joints in URDF file order, frames by link name,
LOCAL_WORLD_ALIGNED Jacobians, M / bias / gravity, tau with --a, acceleration with --tau,
--armature; `simulate`: RK4 with Pinocchio's ABA, the final state only). Its joint mapping is written separately from the
checker's. Environment knobs to see the checker fail:
    AMBIDEX_FAKE_ERROR=1e-6        add this to one element of every array
    AMBIDEX_FAKE_ORDER=pinocchio   emit q-indexed results in Pinocchio's order, not the file's
    AMBIDEX_FAKE_MISSING=dynamics  make that command fail as an unknown subcommand
"""

import argparse
import json
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

VENV_PYTHON = Path(__file__).resolve().parent / ".venv" / "bin" / "python"
try:
    import numpy as np
    import pinocchio as pin
except ImportError:
    if VENV_PYTHON.exists() and os.environ.get("AMBIDEX_FAKE_REEXEC") != "1":
        os.environ["AMBIDEX_FAKE_REEXEC"] = "1"
        os.execv(str(VENV_PYTHON), [str(VENV_PYTHON), str(Path(__file__).resolve()), *sys.argv[1:]])
    sys.exit("fake_ambidex: needs pinocchio (run tools/crosscheck/setup.sh)")


def floats(text):
    return [float(x) for x in text.split(",")] if text else []


def main():
    parser = argparse.ArgumentParser(prog="ambidex")
    sub = parser.add_subparsers(dest="command", required=True)
    fk = sub.add_parser("fk")
    fk.add_argument("--urdf", required=True)
    fk.add_argument("--q", required=True)
    fk.add_argument("--frame", action="append")
    dyn = sub.add_parser("dynamics")
    dyn.add_argument("--urdf", required=True)
    dyn.add_argument("--q", required=True)
    dyn.add_argument("--v", required=True)
    dyn.add_argument("--gravity", default="0,0,-9.81")
    dyn.add_argument("--a")
    dyn.add_argument("--armature")
    dyn.add_argument("--tau")
    sim = sub.add_parser("simulate")
    sim.add_argument("--urdf", required=True)
    sim.add_argument("--q", required=True)
    sim.add_argument("--v", required=True)
    sim.add_argument("--tau")
    sim.add_argument("--gravity", default="0,0,-9.81")
    sim.add_argument("--armature")
    sim.add_argument("--duration", type=float, required=True)
    sim.add_argument("--step", type=float, default=0.0002)
    sim.add_argument("--every", type=int, default=1)
    sim.add_argument("--no-end-stops", action="store_true")
    args = parser.parse_args()
    if os.environ.get("AMBIDEX_FAKE_MISSING") == args.command:
        sys.exit(f"error: unrecognized subcommand '{args.command}'")

    robot = ET.parse(args.urdf).getroot()
    names = [j.get("name") for j in robot.findall("joint")
             if j.get("type") in ("revolute", "continuous", "prismatic")]
    links = [link.get("name") for link in robot.findall("link")]
    model = pin.buildModelFromUrdf(args.urdf)
    data = model.createData()
    q_file = floats(args.q)
    if len(q_file) != len(names):
        sys.exit(f"error: --q has {len(q_file)} values, expected {len(names)}")

    # Pinocchio configuration from file-order angles, joint by joint.
    q = pin.neutral(model)
    cols = []
    for name, value in zip(names, q_file):
        jid = model.getJointId(name)
        i = model.joints[jid].idx_q
        if model.joints[jid].nq == 2:
            q[i:i + 2] = np.cos(value), np.sin(value)
        else:
            q[i] = value
        cols.append(model.joints[jid].idx_v)
    if os.environ.get("AMBIDEX_FAKE_ORDER") == "pinocchio":
        cols = list(range(model.nv))
    err = float(os.environ.get("AMBIDEX_FAKE_ERROR", "0"))

    def bump(a):
        a = np.array(a, dtype=float)
        a.flat[0] += err
        return a.tolist()

    if args.command == "fk":
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        frames = {}
        for link in args.frame or links:
            fid = model.getFrameId(link, pin.BODY)
            jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, cols]
            frames[link] = {"position": bump(data.oMf[fid].translation),
                            "rotation": bump(data.oMf[fid].rotation), "jacobian": bump(jac)}
        print(json.dumps({"joints": names, "frames": frames}))
        return

    v = np.zeros(model.nv)
    v[cols] = floats(args.v)
    model.gravity.linear = np.array(floats(args.gravity))
    if args.armature:
        model.armature[cols] = floats(args.armature)
    if args.command == "simulate":
        # RK4 on (q, v) with Pinocchio's ABA, constant efforts; joints without end stops.
        tau = np.zeros(model.nv)
        if args.tau:
            tau[cols] = floats(args.tau)

        def rate(q, v):
            return v, pin.aba(model, data, q, v, tau).copy()

        # The file-order angles integrate the same velocities (a continuous joint's angle is
        # not wrapped, as ambidex's and MuJoCo's are not).
        angles, v0 = np.array(q_file), v[cols].copy()
        steps = round(args.duration / args.step)
        for _ in range(steps):
            h = args.step
            k1 = rate(q, v)
            k2 = rate(pin.integrate(model, q, 0.5 * h * k1[0]), v + 0.5 * h * k1[1])
            k3 = rate(pin.integrate(model, q, 0.5 * h * k2[0]), v + 0.5 * h * k2[1])
            k4 = rate(pin.integrate(model, q, h * k3[0]), v + h * k3[1])
            dq = (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]) / 6
            v = v + h * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]) / 6
            q = pin.integrate(model, q, h * dq)
            angles = angles + h * dq[cols]
        print(json.dumps({"joints": names, "step": args.step, "t": [0.0, steps * args.step],
                          "q": [q_file, bump(angles)], "v": [v0.tolist(), bump(v[cols])]}))
        return
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    bias = pin.nonLinearEffects(model, data, q, v)
    grav = pin.computeGeneralizedGravity(model, data, q)
    out = {"joints": names, "mass_matrix": bump(mass[np.ix_(cols, cols)]),
           "bias": bump(bias[cols]), "gravity": bump(grav[cols])}
    if args.a:
        a = np.zeros(model.nv)
        a[cols] = floats(args.a)
        out["tau"] = bump(pin.rnea(model, data, q, v, a)[cols])
    if args.tau:
        tau = np.zeros(model.nv)
        tau[cols] = floats(args.tau)
        out["acceleration"] = bump(pin.aba(model, data, q, v, tau)[cols])
    print(json.dumps(out))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Cross-check the `ambidex` binary's `fk` and `dynamics` commands against Pinocchio.

For each URDF and each of several seeded random configurations (q uniform within the joint limits
clipped to [-pi, pi], v standard normal) this runs

    ambidex fk --urdf FILE --q=...                  (every link frame)
    ambidex fk --urdf FILE --q=... --frame LEAF...  (once per URDF: the frame selection)
    ambidex dynamics --urdf FILE --q=... --v=... --a=... --tau=... [--gravity=...] [--armature=...]
    ambidex simulate --urdf FILE --q=... --v=... --tau=... --duration=0.05 --no-end-stops  (--mujoco)

computes the same quantities with Pinocchio (and with `--mujoco` the dynamics with MuJoCo too,
loaded by MuJoCo's own URDF importer) and prints, per URDF and quantity, the largest absolute
error and the largest relative error |ambidex - pinocchio| / max(1, |pinocchio|) (element-wise,
over all samples and frames). It exits 1 when any relative error exceeds --tol (default 1e-9) or a
contract check fails (joint order, frame set, array shapes, finite values), 2 on a usage error
(bad option, missing URDF, no ambidex binary).

Conventions (the public contract of the ambidex commands):
- q and v are in the order the movable joints (revolute, continuous, prismatic) appear in the URDF
  file. Pinocchio orders joints depth-first through its own tree, so everything is mapped by joint
  name; a continuous joint is (cos q, sin q) in Pinocchio's configuration vector.
- Frames are URDF links. Position and rotation are the link frame in the URDF root frame; the
  Jacobian is 6 x n, rows 0-2 the linear velocity of the frame origin, rows 3-5 the angular
  velocity, both in root-frame axes (Pinocchio's LOCAL_WORLD_ALIGNED), columns in URDF file order.
- mass_matrix = M(q) (CRBA), bias = C(q, v) v + g(q) (RNEA at zero acceleration),
  gravity = g(q), tau = M a + bias (RNEA), acceleration = M^-1 (tau - bias) (forward dynamics:
  Pinocchio's ABA, MuJoCo's mj_forward); gravity vector (0, 0, -9.81) in the root frame unless
  --gravity is passed.
  Odd-numbered samples pass an explicit, tilted --gravity to exercise that option.

`--selftest` runs only the Pinocchio side (no ambidex binary needed): it prints sizes and joint
orders and checks the mapping independently (finite differences in URDF file order, a copy of the
URDF with its elements in reverse order, continuous joints against equivalent revolute joints,
gravity against the potential energy, M against the kinetic energy).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
VENV_PYTHON = HERE / ".venv" / "bin" / "python"
FIXTURES = HERE / "fixtures"
DEFAULT_MODELS = REPO.parent / "shared" / "models"
MOVABLE = ("revolute", "continuous", "prismatic")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


def _import_pinocchio():
    """Import pinocchio and numpy, re-running this script with the crosscheck venv if needed."""
    try:
        import numpy  # noqa: F401
        import pinocchio  # noqa: F401
    except ImportError:
        if VENV_PYTHON.exists() and os.environ.get("AMBIDEX_CROSSCHECK_REEXEC") != "1":
            os.environ["AMBIDEX_CROSSCHECK_REEXEC"] = "1"
            os.execv(str(VENV_PYTHON), [str(VENV_PYTHON), str(Path(__file__).resolve()), *sys.argv[1:]])
        sys.exit("pinocchio_check: cannot import pinocchio/numpy; run tools/crosscheck/setup.sh "
                 "(creates tools/crosscheck/.venv) or use tools/crosscheck/run.sh")


_import_pinocchio()
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402


# ------------------------------------------------------------------------------------------------
# The URDF as ambidex sees it: file order.


@dataclass
class Joint:
    """A movable URDF joint, in file order."""

    name: str
    kind: str  # revolute | continuous | prismatic
    lower: float | None
    upper: float | None


@dataclass
class Urdf:
    """What the checker needs from a URDF file, read with a plain XML parser (file order)."""

    path: Path
    links: list[str]  # document order
    joints: list[Joint]  # movable joints, document order = ambidex q order
    leaves: list[str]  # links that are no joint's parent

    @staticmethod
    def read(path: Path) -> "Urdf":
        robot = ET.parse(path).getroot()
        links = [e.get("name") for e in robot.findall("link")]
        joints, parents = [], set()
        for e in robot.findall("joint"):
            kind = e.get("type")
            parents.add(e.find("parent").get("link"))
            if kind in ("floating", "planar"):
                raise ValueError(f"{path.name}: joint {e.get('name')!r} is {kind}; the ambidex "
                                 "contract covers revolute, continuous and prismatic joints only")
            if kind not in MOVABLE:
                continue
            limit = e.find("limit")
            lower = upper = None
            if limit is not None and kind != "continuous":
                lower = float(limit.get("lower", "0"))
                upper = float(limit.get("upper", "0"))
            joints.append(Joint(e.get("name"), kind, lower, upper))
        return Urdf(path, links, joints, [name for name in links if name not in parents])

    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]


def sample_q(urdf: Urdf, rng: np.random.Generator) -> np.ndarray:
    """q uniform within the joint limits clipped to [-pi, pi] (continuous: [-pi, pi])."""
    q = np.empty(len(urdf.joints))
    for k, j in enumerate(urdf.joints):
        lo, hi = -math.pi, math.pi
        if j.lower is not None:
            lo, hi = max(j.lower, -math.pi), min(j.upper, math.pi)
            if lo > hi:  # limits entirely outside [-pi, pi]: use them as they are
                lo, hi = j.lower, j.upper
        q[k] = rng.uniform(lo, hi)
    return q


# ------------------------------------------------------------------------------------------------
# The Pinocchio side, in ambidex's conventions.


class PinSide:
    """A Pinocchio model of a URDF whose inputs and outputs are in URDF file order.

    Pinocchio's joint k' has its coordinates at q[idx_qs[k']] (2 of them, cos and sin, for a
    continuous joint) and its velocity at v[idx_vs[k']]; `self.iv[k]` is the Pinocchio velocity
    index of file joint k, so a file-order Jacobian is `J[:, iv]` and a file-order mass matrix is
    `M[iv][:, iv]`.
    """

    def __init__(self, urdf: Urdf):
        self.urdf = urdf
        self.model = pin.buildModelFromUrdf(str(urdf.path))
        self.data = self.model.createData()
        m = self.model
        names = urdf.joint_names()
        pin_names = [m.names[i] for i in range(1, m.njoints)]
        if sorted(pin_names) != sorted(names):
            raise ValueError(f"{urdf.path.name}: Pinocchio joints {pin_names} are not the URDF "
                             f"movable joints {names}")
        if m.nv != len(names):
            raise ValueError(f"{urdf.path.name}: Pinocchio nv={m.nv}, expected {len(names)}")
        self.pin_order = pin_names
        self.iq, self.iv, self.two_coords = [], [], []
        for j in urdf.joints:
            jid = m.getJointId(j.name)
            if m.nvs[jid] != 1 or m.nqs[jid] not in (1, 2):
                raise ValueError(f"{urdf.path.name}: joint {j.name} has nq={m.nqs[jid]}, "
                                 f"nv={m.nvs[jid]} in Pinocchio")
            if (m.nqs[jid] == 2) != (j.kind == "continuous"):
                raise ValueError(f"{urdf.path.name}: joint {j.name} ({j.kind}) has nq={m.nqs[jid]}")
            self.iq.append(m.idx_qs[jid])
            self.iv.append(m.idx_vs[jid])
            self.two_coords.append(m.nqs[jid] == 2)
        self.iv = np.array(self.iv)
        self.frame_ids = {}
        for link in urdf.links:
            if not m.existFrame(link, pin.BODY):
                raise ValueError(f"{urdf.path.name}: no Pinocchio BODY frame for link {link!r}")
            self.frame_ids[link] = m.getFrameId(link, pin.BODY)

    def q_pin(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector for file-order joint positions q."""
        out = np.zeros(self.model.nq)
        for k, value in enumerate(q):
            if self.two_coords[k]:
                out[self.iq[k]], out[self.iq[k] + 1] = math.cos(value), math.sin(value)
            else:
                out[self.iq[k]] = value
        return out

    def v_pin(self, v: np.ndarray) -> np.ndarray:
        """Pinocchio's velocity vector for file-order joint velocities v."""
        out = np.zeros(self.model.nv)
        out[self.iv] = v
        return out

    def fk(self, q: np.ndarray, frames: list[str] | None = None) -> dict:
        """{link: (position (3,), rotation (3, 3), jacobian (6, n) file order)} at q."""
        m, d = self.model, self.data
        qp = self.q_pin(q)
        pin.computeJointJacobians(m, d, qp)  # also runs forward kinematics
        pin.updateFramePlacements(m, d)
        out = {}
        for link in frames if frames is not None else self.urdf.links:
            fid = self.frame_ids[link]
            placement = d.oMf[fid]
            jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            out[link] = (placement.translation.copy(), placement.rotation.copy(), jac[:, self.iv])
        return out

    def placements(self, q: np.ndarray) -> dict:
        """{link: (position, rotation)} at q, forward kinematics only."""
        pin.framesForwardKinematics(self.model, self.data, self.q_pin(q))
        return {link: (self.data.oMf[fid].translation.copy(), self.data.oMf[fid].rotation.copy())
                for link, fid in self.frame_ids.items()}

    def set_gravity(self, gravity) -> None:
        self.model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))

    def dynamics(self, q: np.ndarray, v: np.ndarray, gravity=DEFAULT_GRAVITY, a=None,
                 armature=None, tau=None) -> dict:
        """{mass_matrix (n, n), bias (n,), gravity (n,)} in file order, tau (n,) = rnea(q, v, a)
        when accelerations a are given, acceleration (n,) = aba(q, v, tau) when efforts tau are
        given; armature (file order, None for zeros) sets `model.armature`, which Pinocchio adds
        to crba's diagonal, rnea's armature * a and aba."""
        m, d = self.model, self.data
        self.set_gravity(gravity)
        iv = self.iv
        m.armature[:] = 0.0
        if armature is not None:
            m.armature[iv] = armature
        qp, vp = self.q_pin(q), self.v_pin(v)
        upper = np.triu(pin.crba(m, d, qp))
        mass = upper + np.triu(upper, 1).T
        bias = pin.rnea(m, d, qp, vp, np.zeros(m.nv)).copy()
        grav = pin.computeGeneralizedGravity(m, d, qp).copy()
        out = {"mass_matrix": mass[np.ix_(iv, iv)], "bias": bias[iv], "gravity": grav[iv]}
        if a is not None:
            out["tau"] = pin.rnea(m, d, qp, vp, self.v_pin(a)).copy()[iv]
        if tau is not None:
            out["acceleration"] = pin.aba(m, d, qp, vp, self.v_pin(tau)).copy()[iv]
        m.armature[:] = 0.0
        return out


def sample_gravity(index: int, rng: np.random.Generator):
    """None (the default, no --gravity flag) for even samples, a tilted 9.81 m/s^2 for odd ones."""
    direction = rng.normal(size=3)
    if index % 2 == 0:
        return None
    return tuple(9.81 * direction / np.linalg.norm(direction))


def samples(urdf: Urdf, count: int, seed: int):
    """Seeded (q, v, gravity-or-None, a, armature-or-None, tau) tuples; the same for a given seed
    and file name. Samples 2, 3, 6, 7, ... (index % 4 >= 2) carry a random armature, so it meets
    both gravity cases. The efforts tau come from their own stream, so the other values are the
    ones they were before tau was checked."""
    rng = np.random.default_rng([seed, zlib.crc32(urdf.path.name.encode())])
    rng_tau = np.random.default_rng([seed, zlib.crc32(urdf.path.name.encode()), 1])
    for i in range(count):
        q = sample_q(urdf, rng)
        v = rng.normal(size=len(urdf.joints))
        g = sample_gravity(i, rng)
        a = rng.normal(size=len(urdf.joints))
        armature = rng.uniform(0.0, 0.1, size=len(urdf.joints))
        tau = rng_tau.normal(size=len(urdf.joints))
        yield q, v, g, a, (armature if i % 4 >= 2 else None), tau


# ------------------------------------------------------------------------------------------------
# Comparison bookkeeping.


@dataclass
class Stat:
    """Largest absolute and relative (abs / max(1, |ref|)) element-wise error of one quantity."""

    max_abs: float = 0.0
    max_rel: float = 0.0
    worst: str = ""
    count: int = 0
    problems: list[str] = field(default_factory=list)

    def update(self, actual, reference, where: str) -> None:
        actual = np.asarray(actual, dtype=float)
        reference = np.asarray(reference, dtype=float)
        if actual.shape != reference.shape:
            self.problems.append(f"{where}: shape {actual.shape}, expected {reference.shape}")
            return
        if not np.all(np.isfinite(actual)):
            self.problems.append(f"{where}: non-finite value")
            return
        self.count += actual.size
        if actual.size == 0:
            return
        err = np.abs(actual - reference)
        rel = err / np.maximum(1.0, np.abs(reference))
        i = int(np.argmax(rel))
        self.max_abs = max(self.max_abs, float(err.max()))
        if rel.flat[i] > self.max_rel or not self.worst:
            self.max_rel = float(rel.flat[i])
            index = np.unravel_index(i, rel.shape)
            self.worst = f"{where} {list(map(int, index))}"

    def ok(self, tol: float) -> bool:
        return not self.problems and self.count > 0 and self.max_rel <= tol


class Report:
    """Prints one line per (URDF, quantity) and keeps the pass/fail count."""

    def __init__(self, tol: float):
        self.tol, self.passed, self.failed = tol, 0, 0

    def line(self, urdf: str, quantity: str, ok: bool, text: str) -> None:
        self.passed += ok
        self.failed += not ok
        print(f"{urdf:<24} {quantity:<22} {text}{'' if ok else '  FAIL'}", flush=True)

    def stat(self, urdf: str, quantity: str, stat: Stat) -> None:
        ok = stat.ok(self.tol)
        text = f"max_abs {stat.max_abs:.2e}  max_rel {stat.max_rel:.2e}"
        if stat.problems:
            text += f"  ({len(stat.problems)} problems; first: {stat.problems[0]})"
        elif stat.count == 0:
            text += "  (nothing compared)"
        elif not ok:
            text += f"  (worst: {stat.worst})"
        self.line(urdf, quantity, ok, text)


# ------------------------------------------------------------------------------------------------
# Running ambidex.


class AmbidexError(Exception):
    """The binary failed or printed something that is not the contract's JSON."""


def find_ambidex(given: str | None) -> list[str]:
    """The command for the ambidex binary: --ambidex, else target/{release,debug}/ambidex."""
    if given:
        return [given] if Path(given).exists() else shlex.split(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    if not target.is_absolute():
        target = REPO / target
    for profile in ("release", "debug"):
        candidate = target / profile / "ambidex"
        if candidate.exists():
            return [str(candidate)]
    print(f"pinocchio_check: no ambidex binary in {target}/release or {target}/debug; "
          "build it (cargo build --release -p ambidex-cli) or pass --ambidex", file=sys.stderr)
    sys.exit(2)


def csv(values) -> str:
    return ",".join(repr(float(x)) for x in values)


def run_ambidex(cmd: list[str], args: list[str]) -> dict:
    # `--q=-0.5,...` (not `--q -0.5,...`) so that a leading minus is never taken for a flag.
    try:
        proc = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise AmbidexError(f"`{' '.join(args[:1])}`: {e}") from None
    if proc.returncode != 0:
        tail = " | ".join(proc.stderr.strip().splitlines()[-3:])
        raise AmbidexError(f"`ambidex {args[0]}` exited {proc.returncode}: {tail}")
    if not proc.stdout.strip():
        raise AmbidexError(f"`ambidex {args[0]}` exited 0 but printed nothing (not implemented yet?)")
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError as e:
        raise AmbidexError(f"`ambidex {args[0]}` printed invalid JSON ({e}): "
                           f"{proc.stdout[:200]!r}") from None


def check_fk(urdf: Urdf, side: PinSide, cmd, opts, report: Report, pin_time: list) -> None:
    name = urdf.path.name
    stats = {key: Stat() for key in ("position", "rotation", "jacobian")}
    contract = Stat()
    names = urdf.joint_names()
    try:
        for i, (q, *_rest) in enumerate(samples(urdf, opts.samples, opts.seed)):
            out = run_ambidex(cmd, ["fk", "--urdf", str(urdf.path), f"--q={csv(q)}"])
            t0 = time.perf_counter()
            ref = side.fk(q)
            pin_time[0] += time.perf_counter() - t0
            compare_fk(out, ref, names, f"sample {i}", stats, contract, set(urdf.links))
        # The frame selection: only the requested frames, with the same values.
        q = next(iter(samples(urdf, 1, opts.seed)))[0]
        leaves = urdf.leaves
        args = ["fk", "--urdf", str(urdf.path), f"--q={csv(q)}"]
        for leaf in leaves:
            args += ["--frame", leaf]
        out = run_ambidex(cmd, args)
        compare_fk(out, side.fk(q, leaves), names, "--frame", stats, contract, set(leaves))
    except AmbidexError as e:
        contract.problems.append(str(e))
    ok = not contract.problems
    report.line(name, "fk.contract", ok,
                f"joints in URDF order, frame set, shapes ({len(names)} joints, "
                f"{len(urdf.links)} frames, {opts.samples} samples + --frame {len(urdf.leaves)} leaves)"
                if ok else f"{len(contract.problems)} problems; first: {contract.problems[0]}")
    for key, stat in stats.items():
        report.stat(name, f"fk.{key}", stat)


def compare_fk(out, ref, names, where, stats, contract: Stat, expected_frames) -> None:
    if not isinstance(out, dict) or out.get("joints") != names:
        contract.problems.append(f"{where}: joints {out.get('joints') if isinstance(out, dict) else out!r}"
                                 f" != URDF movable joints in file order {names}")
        return
    frames = out.get("frames")
    if not isinstance(frames, dict) or set(frames) != expected_frames:
        got = set(frames) if isinstance(frames, dict) else frames
        contract.problems.append(f"{where}: frames missing {sorted(expected_frames - set(got or ()))}, "
                                 f"extra {sorted(set(got or ()) - expected_frames)}")
        return
    for link in sorted(expected_frames):
        p, r, j = ref[link]
        entry = frames[link]
        for key, value in (("position", p), ("rotation", r), ("jacobian", j)):
            if key not in entry:
                contract.problems.append(f"{where}: frame {link} has no {key!r}")
                continue
            try:
                stats[key].update(entry[key], value, f"{where} frame {link}")
            except (TypeError, ValueError) as e:
                contract.problems.append(f"{where}: frame {link} {key}: {e}")


# The MuJoCo side (mujoco_side.MjSide), imported by main() only with --mujoco.
MjSide = None

DYNAMICS_KEYS = ("mass_matrix", "bias", "gravity", "tau", "acceleration")
# MuJoCo's side: no separate inverse dynamics (its mj_rne leaves armature out).
MUJOCO_KEYS = ("mass_matrix", "bias", "gravity", "acceleration")


def check_dynamics(urdf: Urdf, side: PinSide, cmd, opts, report: Report, pin_time: list,
                   mj_side=None) -> None:
    """`ambidex dynamics` against Pinocchio (lines `dynamics.*`) and, given `mj_side`, against
    MuJoCo too (lines `mujoco.*`), from the same ambidex output."""
    name = urdf.path.name
    engines = [("dynamics", side, DYNAMICS_KEYS)]
    if mj_side is not None:
        engines.append(("mujoco", mj_side, MUJOCO_KEYS))
    stats = {(label, key): Stat() for label, _, keys in engines for key in keys}
    contract = Stat()
    names = urdf.joint_names()
    try:
        for i, (q, v, g, a, armature, tau) in enumerate(samples(urdf, opts.samples, opts.seed)):
            args = ["dynamics", "--urdf", str(urdf.path), f"--q={csv(q)}", f"--v={csv(v)}",
                    f"--a={csv(a)}", f"--tau={csv(tau)}"]
            if g is not None:
                args.append(f"--gravity={csv(g)}")
            if armature is not None:
                args.append(f"--armature={csv(armature)}")
            out = run_ambidex(cmd, args)
            gravity = g if g is not None else DEFAULT_GRAVITY
            t0 = time.perf_counter()
            refs = {"dynamics": side.dynamics(q, v, gravity, a, armature, tau)}
            pin_time[0] += time.perf_counter() - t0
            if mj_side is not None:
                refs["mujoco"] = mj_side.dynamics(q, v, gravity, armature, tau)
            where = (f"sample {i}" + (" (--gravity)" if g is not None else "")
                     + (" (--armature)" if armature is not None else ""))
            if not isinstance(out, dict) or out.get("joints") != names:
                contract.problems.append(f"{where}: joints != URDF movable joints in file order")
                continue
            for (label, key), stat in stats.items():
                if key not in out:
                    contract.problems.append(f"{where}: no {key!r}")
                    continue
                try:
                    stat.update(out[key], refs[label][key], where)
                except (TypeError, ValueError) as e:
                    contract.problems.append(f"{where}: {key}: {e}")
    except AmbidexError as e:
        contract.problems.append(str(e))
    ok = not contract.problems
    report.line(name, "dynamics.contract", ok,
                f"joints in URDF order, shapes ({opts.samples} samples with --a and --tau, odd "
                f"ones with --gravity, index % 4 >= 2 with --armature)"
                if ok else f"{len(contract.problems)} problems; first: {contract.problems[0]}")
    for (label, key), stat in stats.items():
        report.stat(name, f"{label}.{key}", stat)


# The simulator's rigid-body integration against MuJoCo's RK4: the samples' configurations,
# velocities halved, efforts scaled down so the light links do not spin up, 50 ms of 0.2 ms steps.
SIM_SAMPLES, SIM_DURATION, SIM_STEP, SIM_TAU_SCALE = 4, 0.05, 0.0002, 1e-3


def check_simulate(urdf: Urdf, mj_side, cmd, opts, report: Report) -> None:
    """`ambidex simulate --no-end-stops` against MuJoCo's RK4 (lines `mujoco.sim_q`, `sim_v`):
    the final joint positions and velocities, file order."""
    name = urdf.path.name
    stats = {"sim_q": Stat(), "sim_v": Stat()}
    problems = []
    count = min(SIM_SAMPLES, opts.samples)
    steps = round(SIM_DURATION / SIM_STEP)
    try:
        for i, (q, v, g, _a, armature, tau) in enumerate(samples(urdf, count, opts.seed)):
            v, tau = 0.5 * v, SIM_TAU_SCALE * tau
            gravity = g if g is not None else DEFAULT_GRAVITY
            args = ["simulate", "--urdf", str(urdf.path), f"--q={csv(q)}", f"--v={csv(v)}",
                    f"--tau={csv(tau)}", f"--gravity={csv(gravity)}", f"--duration={SIM_DURATION}",
                    f"--step={SIM_STEP}", "--every=1000000000", "--no-end-stops"]
            if armature is not None:
                args.append(f"--armature={csv(armature)}")
            out = run_ambidex(cmd, args)
            q_ref, v_ref = mj_side.simulate(q, v, gravity, armature, tau, SIM_DURATION, SIM_STEP)
            where = f"sample {i}" + (" (--armature)" if armature is not None else "")
            try:
                if out["joints"] != urdf.joint_names():
                    problems.append(f"{where}: joints != URDF movable joints in file order")
                    continue
                # The initial row and the final one, at the duration, step as asked.
                if len(out["t"]) != 2 or abs(out["t"][-1] - steps * SIM_STEP) > 1e-9 \
                        or out["step"] != SIM_STEP:
                    problems.append(f"{where}: t {out['t']}, step {out['step']}: expected "
                                    f"[0, {SIM_DURATION}] and {SIM_STEP}")
                stats["sim_q"].update(out["q"][-1], q_ref, where)
                stats["sim_v"].update(out["v"][-1], v_ref, where)
            except (KeyError, IndexError, TypeError, ValueError) as e:
                problems.append(f"{where}: {e!r}")
    except AmbidexError as e:
        problems.append(str(e))
    report.line(name, "mujoco.sim_contract", not problems,
                f"joints in URDF order, t and step ({count} samples, {steps} steps)"
                if not problems else f"{len(problems)} problems; first: {problems[0]}")
    for key, stat in stats.items():
        report.stat(name, f"mujoco.{key}", stat)


# ------------------------------------------------------------------------------------------------
# --selftest: the Pinocchio side alone, checked against itself in independent ways.


def reversed_copy(path: Path, directory: Path) -> Path:
    """The URDF with the <robot> children in reverse order: reverses the file (= ambidex) order."""
    tree = ET.parse(path)
    robot = tree.getroot()
    children = list(robot)
    for child in children:
        robot.remove(child)
    robot.extend(reversed(children))
    out = directory / f"reversed_{path.name}"
    tree.write(out)
    return out


def revolute_copy(path: Path, directory: Path) -> Path | None:
    """The URDF with each continuous joint made revolute with wide limits; None if it has none."""
    tree = ET.parse(path)
    changed = False
    for joint in tree.getroot().findall("joint"):
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            for limit in joint.findall("limit"):
                joint.remove(limit)
            ET.SubElement(joint, "limit", lower="-100", upper="100", effort="1", velocity="1")
            changed = True
    if not changed:
        return None
    out = directory / f"revolute_{path.name}"
    tree.write(out)
    return out


def so3_log(rotation: np.ndarray) -> np.ndarray:
    return np.asarray(pin.log3(rotation))


def selftest_one(urdf: Urdf, opts, tmp: Path) -> tuple[bool, float]:
    """Prints what Pinocchio computes for one URDF and checks the file-order mapping."""
    side = PinSide(urdf)
    n, name, m = len(urdf.joints), urdf.path.name, side.model
    kinds = {k: sum(j.kind == k for j in urdf.joints) for k in MOVABLE}
    print(f"{name}: Pinocchio nq={m.nq} nv={m.nv} njoints={m.njoints - 1} nframes={m.nframes}; "
          f"URDF {len(urdf.links)} links, {n} movable joints "
          f"({', '.join(f'{c} {k}' for k, c in kinds.items() if c)}), leaves {urdf.leaves}")
    file_order = urdf.joint_names()
    print(f"  URDF file order   : {' '.join(file_order)}")
    if side.pin_order == file_order:
        print("  Pinocchio order   : same as file order")
    else:
        print(f"  Pinocchio order   : {' '.join(side.pin_order)}")
        print(f"  file k -> pin v   : {side.iv.tolist()}")

    # The quantities the check computes, timed.
    t0 = time.perf_counter()
    computed, efforts = [], []
    for q, v, g, a, armature, tau in samples(urdf, opts.samples, opts.seed):
        computed.append((q, v, g, side.fk(q),
                         side.dynamics(q, v, g or DEFAULT_GRAVITY, a, armature, tau), a, armature))
        efforts.append(tau)
    elapsed = time.perf_counter() - t0
    _, _, _, fk0, dyn0, _, _ = computed[0]
    p, r, j = fk0[urdf.leaves[0]]
    print(f"  per sample        : fk {len(fk0)} frames (position {p.shape}, rotation {r.shape}, "
          f"jacobian {j.shape}); mass_matrix {dyn0['mass_matrix'].shape}, bias {dyn0['bias'].shape}, "
          f"gravity {dyn0['gravity'].shape}")
    print(f"  pinocchio side    : {opts.samples} samples x (fk of all {len(fk0)} frames + dynamics) "
          f"in {elapsed * 1e3:.1f} ms")

    checks = []  # (label, error, tolerance)

    # 1. Jacobian columns against central differences in file order (tests q/v mapping, continuous
    #    (cos, sin), column order, and the LOCAL_WORLD_ALIGNED convention).
    h, fd_err = 1e-6, 0.0
    for q, _v, _g, fk, _dyn, _a, _arm in computed[:2]:
        for k in range(n):
            step = np.zeros(n)
            step[k] = h
            plus, minus = side.placements(q + step), side.placements(q - step)
            for link, (_p, _r, jac) in fk.items():
                lin = (plus[link][0] - minus[link][0]) / (2 * h)
                ang = so3_log(plus[link][1] @ minus[link][1].T) / (2 * h)
                fd_err = max(fd_err, np.abs(lin - jac[:3, k]).max(), np.abs(ang - jac[3:, k]).max())
    checks.append(("jacobian vs central differences (file order)", fd_err, 1e-7))

    # 2. Gravity torque = dV/dq (potential energy) and bias at v = 0 equals gravity.
    grav_err, bias0_err, ke_err, spd = 0.0, 0.0, 0.0, True
    for q, v, g, _fk, dyn, _a, _arm in computed[:2]:
        side.set_gravity(g or DEFAULT_GRAVITY)
        fd = np.empty(n)
        for k in range(n):
            step = np.zeros(n)
            step[k] = h
            fd[k] = (pin.computePotentialEnergy(m, side.data, side.q_pin(q + step))
                     - pin.computePotentialEnergy(m, side.data, side.q_pin(q - step))) / (2 * h)
        grav_err = max(grav_err, np.abs(fd - dyn["gravity"]).max())
        at_rest = side.dynamics(q, np.zeros(n), g or DEFAULT_GRAVITY)
        bias0_err = max(bias0_err, np.abs(at_rest["bias"] - at_rest["gravity"]).max())
        # 3. Kinetic energy 1/2 v^T M v (file order) against Pinocchio's, and M positive definite.
        side.set_gravity(g or DEFAULT_GRAVITY)
        ke = pin.computeKineticEnergy(m, side.data, side.q_pin(q), side.v_pin(v))
        ke_err = max(ke_err, abs(0.5 * v @ dyn["mass_matrix"] @ v - ke))
        spd &= bool(np.all(np.linalg.eigvalsh(dyn["mass_matrix"]) > 0))
    checks.append(("gravity vs dV/dq of the potential energy", grav_err, 1e-6))
    checks.append(("bias at v=0 equals gravity", bias0_err, 1e-12))
    checks.append(("1/2 v^T M v equals the kinetic energy", ke_err, 1e-12))
    checks.append(("M symmetric positive definite", 0.0 if spd else 1.0, 0.0))

    # 3b. rnea(q, v, a) = M a + b, and armature adds diag(armature) to M and nothing to b: the
    #     convention `ambidex dynamics --armature` is compared against.
    id_err, arm_err = 0.0, 0.0
    for q, v, g, _fk, dyn, a, armature in computed:
        id_err = max(id_err, np.abs(dyn["tau"] - dyn["mass_matrix"] @ a - dyn["bias"]).max())
        if armature is not None:
            bare = side.dynamics(q, v, g or DEFAULT_GRAVITY)
            arm_err = max(arm_err,
                          np.abs(dyn["mass_matrix"] - bare["mass_matrix"] - np.diag(armature)).max(),
                          np.abs(dyn["bias"] - bare["bias"]).max())
    checks.append(("rnea(q, v, a) equals M a + b (with and without armature)", id_err, 1e-10))
    # 3c. aba(q, v, tau) solves M acceleration + b = tau: the forward dynamics compared.
    fd_err = max(np.abs(dyn["mass_matrix"] @ dyn["acceleration"] + dyn["bias"] - tau).max()
                 / max(1.0, np.abs(tau).max())
                 for (_q, _v, _g, _fk, dyn, _a, _arm), tau in zip(computed, efforts))
    checks.append(("aba(q, v, tau) solves M acceleration + b = tau", fd_err, 1e-9))
    # 3d. MuJoCo (its own URDF importer, its own algorithms) agrees with Pinocchio.
    if opts.mujoco:
        mj_side, mj_err = MjSide(urdf), 0.0
        for (q, v, g, _fk, dyn, _a, armature), tau in zip(computed, efforts):
            mj = mj_side.dynamics(q, v, g or DEFAULT_GRAVITY, armature, tau)
            for key in MUJOCO_KEYS:
                mj_err = max(mj_err, float((np.abs(mj[key] - dyn[key])
                                            / np.maximum(1.0, np.abs(dyn[key]))).max()))
        checks.append(("MuJoCo's M, bias, gravity, forward dynamics equal Pinocchio's", mj_err,
                       1e-9))
    checks.append(("armature adds diag(armature) to M only", arm_err, 1e-12))

    # 4. The same model with its file order reversed: joint k of the reversed file gets the value
    #    of the same-named joint, and all results must agree after the name permutation.
    rev = Urdf.read(reversed_copy(urdf.path, tmp))
    rev_side = PinSide(rev)
    perm = [file_order.index(nm) for nm in rev.joint_names()]  # rev k -> original k
    rev_err = 0.0
    for q, v, g, fk, dyn, a, armature in computed:
        rfk = rev_side.fk(q[perm])
        rdyn = rev_side.dynamics(q[perm], v[perm], g or DEFAULT_GRAVITY, a[perm],
                                 None if armature is None else armature[perm])
        for link, (p, r, j) in fk.items():
            rp, rr, rj = rfk[link]
            rev_err = max(rev_err, np.abs(rp - p).max(), np.abs(rr - r).max(),
                          np.abs(rj - j[:, perm]).max())
        rev_err = max(rev_err, np.abs(rdyn["mass_matrix"] - dyn["mass_matrix"][np.ix_(perm, perm)]).max(),
                      np.abs(rdyn["bias"] - dyn["bias"][perm]).max(),
                      np.abs(rdyn["gravity"] - dyn["gravity"][perm]).max(),
                      np.abs(rdyn["tau"] - dyn["tau"][perm]).max())
    nontrivial = rev_side.pin_order != rev.joint_names()
    checks.append(("reversed-file URDF agrees by joint name"
                   + ("" if nontrivial else " (orders coincide: trivial)"), rev_err, 1e-12))

    # 5. Continuous joints against the same joints declared revolute (one coordinate).
    revolute = revolute_copy(urdf.path, tmp)
    if revolute is not None:
        rv_side = PinSide(Urdf.read(revolute))
        rv_err = 0.0
        for (q, v, g, fk, dyn, a, armature), tau in zip(computed, efforts):
            rfk = rv_side.fk(q)
            rdyn = rv_side.dynamics(q, v, g or DEFAULT_GRAVITY, a, armature, tau)
            for link, (p, r, j) in fk.items():
                rv_err = max(rv_err, np.abs(rfk[link][0] - p).max(), np.abs(rfk[link][1] - r).max(),
                             np.abs(rfk[link][2] - j).max())
            for key in dyn:
                rv_err = max(rv_err, np.abs(rdyn[key] - dyn[key]).max())
        checks.append(("continuous (cos, sin) equals revolute", rv_err, 1e-12))

    ok = True
    for label, err, tol in checks:
        good = err <= tol
        ok &= good
        print(f"  check             : {label}: max err {err:.1e} (tol {tol:.0e}) {'ok' if good else 'FAIL'}")
    return ok, elapsed


def selftest(urdfs: list[Path], opts) -> int:
    print(f"selftest: pinocchio {pin.__version__}, numpy {np.__version__}, samples={opts.samples} "
          f"seed={opts.seed} (Pinocchio side only; no ambidex binary used)")
    passed = failed = 0
    total = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for path in urdfs:
            try:
                ok, elapsed = selftest_one(Urdf.read(path), opts, Path(tmp))
                total += elapsed
            except Exception as e:  # report every model, then fail
                print(f"{path.name}: ERROR {type(e).__name__}: {e}")
                ok = False
            passed += ok
            failed += not ok
    print(f"pinocchio side total: {total * 1e3:.1f} ms for {len(urdfs)} URDFs x {opts.samples} samples")
    print(f"verdict: {'PASS' if failed == 0 else 'FAIL'}")
    print(f"selftest: {passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


# ------------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("urdfs", nargs="*", type=Path,
                        help="URDF files (default: every *.urdf in --models)")
    parser.add_argument("--models", type=Path, default=DEFAULT_MODELS,
                        help=f"folder of URDFs used when none is given (default: {DEFAULT_MODELS})")
    parser.add_argument("--fixtures", action="store_true",
                        help=f"also check the URDFs in {FIXTURES} (continuous/prismatic joints, "
                             "file order != Pinocchio order)")
    parser.add_argument("--ambidex", help="ambidex binary or command (default: target/release/"
                                          "ambidex, then target/debug/ambidex)")
    parser.add_argument("--only", choices=("fk", "dynamics"), help="check one command only")
    parser.add_argument("--samples", type=int, default=8, help="configurations per URDF (default 8)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--tol", type=float, default=1e-9,
                        help="max of |ambidex - pinocchio| / max(1, |pinocchio|) (default 1e-9)")
    parser.add_argument("--selftest", action="store_true",
                        help="run the Pinocchio side only (always includes the fixtures)")
    parser.add_argument("--mujoco", action="store_true",
                        help="also compare the dynamics with MuJoCo (lines mujoco.*; the selftest "
                             "then checks MuJoCo against Pinocchio)")
    opts = parser.parse_args(argv)
    if opts.mujoco:
        global MjSide
        from mujoco_side import MjSide
    if opts.samples < 1:
        parser.error("--samples must be at least 1")

    urdfs = list(opts.urdfs) or sorted(opts.models.glob("*.urdf"))
    if not opts.urdfs and not urdfs:
        parser.error(f"no *.urdf in {opts.models}")
    if opts.fixtures or opts.selftest:
        urdfs += [p for p in sorted(FIXTURES.glob("*.urdf")) if p not in urdfs]
    urdfs = [p.resolve() for p in urdfs]
    for p in urdfs:
        if not p.is_file():
            parser.error(f"no such URDF: {p}")

    if opts.selftest:
        return selftest(urdfs, opts)

    cmd = find_ambidex(opts.ambidex)
    report = Report(opts.tol)
    engines = f"pinocchio {pin.__version__}"
    if opts.mujoco:
        import mujoco
        engines += f" and mujoco {mujoco.__version__}"
    print(f"crosscheck against {engines}: ambidex={' '.join(cmd)} "
          f"samples={opts.samples} seed={opts.seed} tol={opts.tol:g} on abs err / max(1, |ref|)")
    pin_time = [0.0]
    started = time.perf_counter()
    for path in urdfs:
        try:
            urdf = Urdf.read(path)
            side = PinSide(urdf)
        except (ValueError, ET.ParseError) as e:
            report.line(path.name, "load", False, f"{e}")
            continue
        mj_side = None
        if opts.mujoco:
            # A model MuJoCo cannot load fails its line; the Pinocchio checks still run.
            try:
                mj_side = MjSide(urdf)
            except Exception as e:  # MuJoCo raises ValueError, or its own errors
                report.line(path.name, "mujoco.load", False, f"{type(e).__name__}: {e}")
        if opts.only in (None, "fk"):
            check_fk(urdf, side, cmd, opts, report, pin_time)
        if opts.only in (None, "dynamics"):
            check_dynamics(urdf, side, cmd, opts, report, pin_time, mj_side)
            if mj_side is not None:
                check_simulate(urdf, mj_side, cmd, opts, report)
    print(f"time: {time.perf_counter() - started:.2f} s total, {pin_time[0] * 1e3:.1f} ms on the "
          "Pinocchio side")
    print(f"verdict: {'PASS' if report.failed == 0 else 'FAIL'} "
          f"({report.passed} quantities within tolerance, {report.failed} not)")
    print(f"crosscheck: {report.passed} passed, {report.failed} failed")
    return 0 if report.failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

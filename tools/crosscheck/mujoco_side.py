"""The MuJoCo side of the cross-check: a URDF loaded by MuJoCo's own URDF importer, with inputs
and outputs in URDF file order, for `pinocchio_check.py --mujoco`.

MuJoCo orders its degrees of freedom through its body tree; `self.qadr[k]` and `self.vadr[k]` are
the position and velocity addresses of file joint k. Contacts, joint limits (constraints),
springs and dampers are disabled, so mj_forward's qacc is M(q)^-1 (tau - C(q, v) v - g(q)), the
rigid-body dynamics alone, as `ambidex dynamics` computes it. MuJoCo's `dof_armature` is the
same reflected inertia as ambidex's and Pinocchio's armature.

A link without `<inertial>` would differ: MuJoCo's importer then infers an inertia from the
link's collision geometry (`inertiafromgeom="auto"`), where ambidex and Pinocchio take none.
Every reference model and fixture gives each moving link an `<inertial>`.
"""

from __future__ import annotations

import mujoco
import numpy as np

DISABLED = (mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            | mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_DAMPER)


class MjSide:
    """A MuJoCo model of a URDF (the checker's `Urdf`) whose arrays are in URDF file order."""

    def __init__(self, urdf):
        self.urdf = urdf
        self.model = mujoco.MjModel.from_xml_path(str(urdf.path))
        self.data = mujoco.MjData(self.model)
        m = self.model
        if m.nv != len(urdf.joints) or m.nq != len(urdf.joints):
            raise ValueError(f"{urdf.path.name}: MuJoCo nq={m.nq}, nv={m.nv}, expected "
                             f"{len(urdf.joints)} (one per movable URDF joint)")
        self.qadr, self.vadr = [], []
        for j in urdf.joints:
            joint = m.joint(j.name)
            self.qadr.append(int(joint.qposadr[0]))
            self.vadr.append(int(joint.dofadr[0]))
        m.opt.disableflags |= DISABLED

    def _forward(self, q, v, gravity, armature, tau) -> None:
        m, d = self.model, self.data
        m.opt.gravity[:] = gravity
        m.dof_armature[:] = 0.0
        if armature is not None:
            m.dof_armature[self.vadr] = armature
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.qpos[self.qadr] = q
        d.qvel[self.vadr] = v
        if tau is not None:
            d.qfrc_applied[self.vadr] = tau
        mujoco.mj_forward(m, d)

    def dynamics(self, q, v, gravity, armature=None, tau=None) -> dict:
        """{mass_matrix, bias, gravity} in file order, and acceleration (the forward dynamics)
        when efforts tau are given."""
        m, d, iv = self.model, self.data, self.vadr
        self._forward(q, v, gravity, armature, tau)
        mass = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, mass)
        out = {"mass_matrix": mass[np.ix_(iv, iv)], "bias": d.qfrc_bias[iv].copy()}
        if tau is not None:
            out["acceleration"] = d.qacc[iv].copy()
        self._forward(q, np.zeros(len(iv)), gravity, armature, None)
        out["gravity"] = d.qfrc_bias[iv].copy()
        return out

    def simulate(self, q, v, gravity, armature, tau, duration: float, step: float):
        """(q, v) in file order after `duration` s of MuJoCo's RK4 with step `step` from (q, v)
        under constant efforts tau (the rigid-body motion alone, as `ambidex simulate
        --no-end-stops` integrates it)."""
        m, d = self.model, self.data
        m.opt.timestep = step
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        mujoco.mj_resetData(m, d)
        self._forward(q, v, gravity, armature, tau)
        for _ in range(round(duration / step)):
            mujoco.mj_step(m, d)
        return d.qpos[self.qadr].copy(), d.qvel[self.vadr].copy()

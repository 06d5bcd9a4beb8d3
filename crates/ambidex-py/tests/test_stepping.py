"""Tests of the stepping API: Planner, Reference, Controller and Simulator composed in Python.

The closed loop of `Scenario.run` composes the same parts in the same order, so a Python loop
of them must give its recorded history bit for bit; a swapped part (here, zero torques) must
give another.
"""

import math
import unittest
from pathlib import Path

import ambidex

REPO = Path(__file__).resolve().parents[3]


def python_loop(scenario, duration, controller_step=None):
    """`ambidex run`'s loop, in Python: the planner at its period, the reference, the controller
    at the control period, `steps` RK4 steps per control period. Records every `every`-th
    control instant as the closed loop does: (t, q, tau, normal forces)."""
    planner, reference = scenario.planner(), scenario.reference()
    controller, sim = scenario.controller(), scenario.simulator()
    per_plan = round(planner.period / controller.period)
    steps = round(controller.period / sim.step_size)
    controls = round(duration / controller.period)
    every = 5  # the case study's simulation.record_every
    rows, events = [], []
    for c in range(controls + 1):
        t = sim.t
        if c % per_plan == 0:
            sample = planner.step()
            reference.push(sample["t"], sample["q"], sample["v"])
            for kind in ("removed", "inserted"):
                if sample[kind] is not None:
                    events.append((sample[kind], kind, sample["t"]))
        q_d, v_d = reference.sample(t)
        contacts = sim.contacts
        if controller_step is None:
            tau = controller.step(q_d, v_d, sim.q, sim.v, contacts)
        else:
            tau = controller_step(q_d, v_d, sim.q, sim.v, contacts)
        if c % every == 0 or c == controls:
            rows.append((t, sim.q, tau, [x["normal_force"] for x in contacts]))
        if c == controls:
            break
        sim.step(tau, steps)
    return rows, events, sim


class SteppedLoop(unittest.TestCase):
    DURATION = 0.1

    @classmethod
    def setUpClass(cls):
        cls.scenario = ambidex.Scenario.paper()
        cls.record = cls.scenario.run(duration=cls.DURATION)
        cls.rows, cls.events, cls.sim = python_loop(cls.scenario, cls.DURATION)

    def test_the_python_loop_is_the_closed_loop_bit_for_bit(self):
        run, rows = self.record, self.rows
        self.assertEqual(len(rows), len(run))
        nq, nf = len(self.scenario.joint_names), 4
        self.assertEqual(run["t"], [r[0] for r in rows])
        for j in range(nq):
            self.assertEqual(run[f"q_sim_{j + 1}"], [r[1][j] for r in rows], f"q_sim_{j + 1}")
            self.assertEqual(run[f"tau_{j + 1}"], [r[2][j] for r in rows], f"tau_{j + 1}")
        for i in range(nf):
            self.assertEqual(run[f"f_n_{i + 1}"], [r[3][i] for r in rows], f"f_n_{i + 1}")
        # The stack changes of the case study's first 0.1 s, at the same instants.
        ran = sorted((e["task"], e["kind"], e["t"]) for e in run.events)
        mine = sorted((task, "removal" if kind == "removed" else "insertion", t)
                      for task, kind, t in self.events)
        self.assertEqual(ran, mine)
        self.assertEqual(len(ran), 4)

    def test_the_simulator_reads_the_world(self):
        sim = self.sim
        self.assertAlmostEqual(sim.t, self.DURATION, places=12)
        fingers = [c["finger"] for c in sim.contacts]
        self.assertEqual(fingers, ["finger1", "finger2", "finger3", "finger4"])
        self.assertTrue(all(c["in_contact"] for c in sim.contacts))
        for c in sim.contacts:
            # f_n is the pad's spring and damper along the normal: k Δl + d Δl̇ ≈ k Δl here.
            self.assertAlmostEqual(c["normal_force"], 1000.0 * c["compression"], delta=0.05)
            self.assertAlmostEqual(math.dist(c["normal"], (0, 0, 0)), 1.0, places=12)
        # The box stays near its pose [0, 0.1] m, 0 rad (Fig. 7's small offset).
        x, y, z = sim.object_position
        self.assertLess(math.hypot(x, y - 0.1), 2e-3)
        r = sim.object_rotation
        self.assertLess(abs(math.atan2(r[1][0], r[0][0])), 0.05)
        lin, ang = sim.object_velocity
        self.assertEqual(len(lin), 3)
        self.assertEqual(len(ang), 3)
        # Contacts touch from the start: no event but the ones the loop met (none).
        self.assertEqual([e for e in sim.events if e["kind"] == "lost"], [])

    def test_a_swapped_controller_gives_another_history(self):
        # Zero torques: the grippers sag under gravity and the pads lose the box.
        nq = len(self.scenario.joint_names)
        rows, _, sim = python_loop(self.scenario, 0.05,
                                   controller_step=lambda *_: [0.0] * nq)
        self.assertNotEqual([r[1] for r in rows], [r[1] for r in self.rows[:len(rows)]])
        self.assertTrue(any(e["kind"] == "lost" for e in sim.events), sim.events)

    def test_stepping_is_deterministic(self):
        rows, events, _ = python_loop(self.scenario, 0.02)
        again, events_again, _ = python_loop(self.scenario, 0.02)
        self.assertEqual(rows, again)
        self.assertEqual(events, events_again)


class SteppingErrors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = ambidex.Scenario.paper()

    def test_wrong_lengths_and_non_finite_values_name_the_field(self):
        sim, ctrl = self.scenario.simulator(), self.scenario.controller()
        nq = len(self.scenario.joint_names)
        with self.assertRaisesRegex(ValueError, r"tau has 3 values, the scenario has 14 joints"):
            sim.step([0.0] * 3)
        with self.assertRaisesRegex(ValueError, r"tau\[2\] \(joint 'j3'\) = NaN is not finite"):
            sim.step([0.0, 0.0, math.nan] + [0.0] * (nq - 3))
        q, v, contacts = sim.q, sim.v, sim.contacts
        with self.assertRaisesRegex(ValueError, r"q_d has 13 values"):
            ctrl.step(q[:-1], v, q, v, contacts)
        with self.assertRaisesRegex(ValueError, r"contacts has 3 entries, the controller has 4"):
            ctrl.step(q, v, q, v, contacts[:3])
        bad = [dict(c) for c in contacts]
        del bad[1]["normal"]
        with self.assertRaisesRegex(ValueError, r"contacts\[1\] has no \"normal\""):
            ctrl.step(q, v, q, v, bad)
        bad = [dict(c) for c in contacts]
        bad[0]["force"] = [1.0, 2.0]
        with self.assertRaisesRegex(ValueError, r"contacts\[0\]\[\"force\"\].*3 finite values"):
            ctrl.step(q, v, q, v, bad)
        with self.assertRaisesRegex(ValueError, r"forces = .*expected 4 finite values"):
            ctrl.step(q, v, q, v, contacts, forces=[1.0])
        with self.assertRaisesRegex(ValueError, r"reference kind 'cubic'|reference kind \"cubic\""):
            self.scenario.reference("cubic")
        with self.assertRaisesRegex(ValueError, r"t = inf is not finite"):
            self.scenario.reference().sample(math.inf)

    def test_a_rejected_step_leaves_the_state(self):
        sim = self.scenario.simulator()
        before = (sim.t, sim.q, sim.v)
        with self.assertRaises(ValueError):
            sim.step([math.inf] * len(self.scenario.joint_names))
        self.assertEqual((sim.t, sim.q, sim.v), before)

    def test_the_controller_resets_its_force_integrals(self):
        sim, ctrl = self.scenario.simulator(), self.scenario.controller()
        q, v = sim.q, sim.v
        # Pads pressed half as hard as f_d: the integrals grow.
        contacts = [dict(c, normal_force=0.5 * c["normal_force"]) for c in sim.contacts]
        for _ in range(10):
            ctrl.step(q, v, q, v, contacts)
        self.assertTrue(all(abs(x) > 0 for x in ctrl.force_integrals), ctrl.force_integrals)
        ctrl.reset()
        self.assertEqual(ctrl.force_integrals, [0.0] * 4)
        self.assertEqual(ctrl.fingers, ["finger1", "finger2", "finger3", "finger4"])

    def test_an_indeterminate_grasp_is_refused_by_the_planner(self):
        # Every finger sliding: the grasp is indeterminate (test_bindings), and the planner
        # refuses it as Scenario.plan does.
        text = (REPO / "scenarios" / "paper.toml").read_text().replace(
            'free = ["theta2"]', 'free = ["u", "theta2"]')
        s = ambidex.Scenario.from_toml(text, name="sliding.toml")
        with self.assertRaisesRegex(ValueError, "sliding.toml.*indeterminate"):
            s.planner()

    def test_the_planner_starts_at_the_initial_grasp_and_advances_one_period(self):
        planner = self.scenario.planner()
        first = planner.step()
        self.assertEqual((first["t"], first["q"]), (0.0, self.scenario.initial_q))
        self.assertEqual(first["hazards"], [])
        self.assertAlmostEqual(planner.t, planner.period, places=15)
        second = planner.step()
        planner_q = second["q"]
        # q_d(κ+1) = q_d(κ) + T q̇_d(κ): the planner's Euler step.
        for q1, q0, v0 in zip(planner_q, first["q"], first["v"]):
            self.assertAlmostEqual(q1, q0 + planner.period * v0, places=14)


if __name__ == "__main__":
    unittest.main()

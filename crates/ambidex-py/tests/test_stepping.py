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
    at the control period, `steps_per_control` RK4 steps per control period. Records every
    `record_every`-th control instant as the closed loop does: (t, q, tau, normal forces)."""
    planner, reference = scenario.planner(), scenario.reference()
    controller, sim = scenario.controller(), scenario.simulator()
    timing = scenario.timing()
    controls = round(duration / timing["control_period"])
    every = timing["record_every"]
    rows, events = [], []
    for c in range(controls + 1):
        t = sim.t
        if c % timing["controls_per_plan"] == 0:
            sample = planner.step()
            reference.push(sample["t"], sample["q"], sample["v"])
            for kind in ("removed", "inserted"):
                if sample[kind] is not None:
                    events.append((sample[kind], kind, sample["t"]))
        q_d, v_d = reference.sample(t)
        contacts = sim.contacts
        if controller_step is None:
            tau = controller.step(q_d, v_d, sim.q, sim.v, contacts, t=t)
        else:
            tau = controller_step(q_d, v_d, sim.q, sim.v, contacts)
        if c % every == 0 or c == controls:
            rows.append((t, sim.q, tau, [x["normal_force"] for x in contacts]))
        if c == controls:
            break
        sim.step(tau, timing["steps_per_control"])
    return rows, events, sim


def assert_same_history(test, record, rows, nq, nf):
    """The recorded t, q_sim, tau and f_n of `record` are `rows`, bit for bit."""
    test.assertEqual(len(rows), len(record))
    test.assertEqual(record["t"], [r[0] for r in rows])
    for j in range(nq):
        test.assertEqual(record[f"q_sim_{j + 1}"], [r[1][j] for r in rows], f"q_sim_{j + 1}")
        test.assertEqual(record[f"tau_{j + 1}"], [r[2][j] for r in rows], f"tau_{j + 1}")
    for i in range(nf):
        test.assertEqual(record[f"f_n_{i + 1}"], [r[3][i] for r in rows], f"f_n_{i + 1}")


class SteppedLoop(unittest.TestCase):
    DURATION = 0.1

    @classmethod
    def setUpClass(cls):
        cls.scenario = ambidex.Scenario.paper()
        cls.record = cls.scenario.run(duration=cls.DURATION)
        cls.rows, cls.events, cls.sim = python_loop(cls.scenario, cls.DURATION)

    def test_the_python_loop_is_the_closed_loop_bit_for_bit(self):
        assert_same_history(self, self.record, self.rows, len(self.scenario.joint_names), 4)
        # The stack changes of the case study's first 0.1 s, at the same instants.
        ran = sorted((e["task"], e["kind"], e["t"]) for e in self.record.events)
        mine = sorted((task, "removal" if kind == "removed" else "insertion", t)
                      for task, kind, t in self.events)
        self.assertEqual(ran, mine)
        self.assertEqual(len(ran), 4)

    def test_the_passing_with_its_force_schedules_is_the_closed_loop_bit_for_bit(self):
        # handover.toml schedules |f_d(t)| (tips 3-4 load, tips 1-2 unload) and releases
        # tips 1 and 2: the controller reads the schedule at t, as the closed loop does.
        s = ambidex.Scenario.from_file(REPO / "scenarios" / "handover.toml")
        self.assertTrue(s.controller().scheduled_forces)
        self.assertFalse(self.scenario.controller().scheduled_forces)
        record = s.run()
        rows, _, sim = python_loop(s, s.planner().duration)
        assert_same_history(self, record, rows, len(s.joint_names), 4)
        lost = [(e["finger"], e["release"]) for e in sim.events if e["kind"] == "lost"]
        self.assertEqual(sorted(lost), [("finger1", True), ("finger2", True)])
        self.assertEqual(sorted(f for f, _ in record.releases), ["finger1", "finger2"])
        self.assertEqual(record.contact_breaks, [])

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
        # Zero torques: the grippers sag under gravity, their joints leave the plan by far more
        # than the controller lets them, and pads lose the box.
        nq = len(self.scenario.joint_names)
        rows, _, sim = python_loop(self.scenario, 0.05,
                                   controller_step=lambda *_: [0.0] * nq)
        controlled = self.rows[len(rows) - 1][1]
        drift = max(abs(a - b) for a, b in zip(rows[-1][1], controlled))
        self.assertGreater(drift, 0.05)
        self.assertTrue(any(e["kind"] == "lost" and not e["release"] for e in sim.events),
                        sim.events)


class SteppingParts(unittest.TestCase):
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
        with self.assertRaisesRegex(ValueError, r"forces = .*expected 4 finite values"):
            ctrl.step(q, v, q, v, contacts, forces=[1.0])
        with self.assertRaisesRegex(ValueError, r"forces = .*≥ 0"):
            ctrl.step(q, v, q, v, contacts, forces=[1.0, -2.0, 0.2, 0.2])
        with self.assertRaisesRegex(ValueError, r"reference kind \"cubic\""):
            self.scenario.reference("cubic")
        ref = self.scenario.reference()
        with self.assertRaisesRegex(ValueError, r"t = inf is not finite"):
            ref.sample(math.inf)
        with self.assertRaisesRegex(ValueError, r"v has 2 values"):
            ref.push(0.0, q, [0.0, 0.0])
        # The samples must come in time order: a repeated or earlier t would rebuild the
        # segment from the wrong neighbours.
        ref.push(0.001, q, v)
        for t in (0.001, 0.0):
            with self.assertRaisesRegex(ValueError, r"t = .* is not after the last push \(t = 0.001\)"):
                ref.push(t, q, v)
        ref.push(0.002, q, v)

    def test_bad_contact_readings_are_refused_by_name(self):
        sim, ctrl = self.scenario.simulator(), self.scenario.controller()
        q, v = sim.q, sim.v

        def refused(pattern, edit):
            contacts = [dict(c) for c in sim.contacts]
            edit(contacts)
            with self.assertRaisesRegex(ValueError, pattern):
                ctrl.step(q, v, q, v, contacts)

        refused(r"contacts\[1\] has no \"normal\"", lambda c: c[1].pop("normal"))
        refused(r"contacts\[0\]\[\"force\"\].*3 finite values",
                lambda c: c[0].update(force=[1.0, 2.0]))
        refused(r"contacts\[2\]\[\"normal\"\] has length 2.*unit",
                lambda c: c[2].update(normal=[0.0, 2.0, 0.0]))
        refused(r"contacts\[3\]\[\"normal_force\"\] = -0.1.*≥ 0",
                lambda c: c[3].update(normal_force=-0.1))
        refused(r"contacts\[0\] is finger \"finger4\", expected \"finger1\"",
                lambda c: c.reverse())
        # A misspelt key is refused, not ignored (the reading it meant would be missing).
        refused(r"contacts\[2\] has the key 'normal_forces': expected only finger, in_contact",
                lambda c: c[2].update(normal_forces=0.3))
        refused(r"contacts\[1\] has the key 7: expected only", lambda c: c[1].update({7: 0.3}))
        refused(r"contacts\[3\]\[\"normal_force\"\] = -1e-300:", lambda c: c[3].update(normal_force=-1e-300))
        # Without the `finger` key the order is the caller's word.
        contacts = [{k: x for k, x in c.items() if k != "finger"} for c in sim.contacts]
        self.assertEqual(ctrl.step(q, v, q, v, contacts),
                         self.scenario.controller().step(q, v, q, v, sim.contacts))

    def test_a_scheduled_force_needs_the_time(self):
        s = ambidex.Scenario.from_file(REPO / "scenarios" / "handover.toml")
        sim, ctrl = s.simulator(), s.controller()
        q, v = sim.q, sim.v
        with self.assertRaisesRegex(ValueError, r"schedules the desired forces.*time t"):
            ctrl.step(q, v, q, v, sim.contacts)
        # At t = 4.75 s tips 1 and 2 are half unloaded (2 N → 0 over 4.5-5 s): the force terms
        # of (40) differ from those at t = 0.
        at_start = s.controller().step(q, v, q, v, sim.contacts, t=0.0)
        later = s.controller().step(q, v, q, v, sim.contacts, t=4.75)
        explicit = s.controller().step(q, v, q, v, sim.contacts, forces=[1.0, 1.0, 2.0, 2.0])
        self.assertNotEqual(at_start, later)
        self.assertEqual(later, explicit)

    def test_a_diverging_step_raises_and_leaves_the_state(self):
        sim = self.scenario.simulator()
        before = (sim.t, sim.q, sim.v, sim.object_position)
        with self.assertRaisesRegex(ValueError, r"non-finite|not finite"):
            sim.step([1e300] * len(self.scenario.joint_names))
        self.assertEqual((sim.t, sim.q, sim.v, sim.object_position), before)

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
        self.assertEqual(ctrl.saturated, 0)
        self.assertEqual(ctrl.fingers, ["finger1", "finger2", "finger3", "finger4"])

    def test_the_timing_nests_as_the_closed_loop_requires(self):
        t = self.scenario.timing()
        self.assertEqual((t["controls_per_plan"], t["steps_per_control"], t["record_every"]),
                         (5, 1, 5))
        self.assertEqual((t["planner_period"], t["control_period"], t["step_size"]),
                         (0.001, 0.0002, 0.0002))
        # A planner period that is no multiple of the control period is refused on loading,
        # before timing() or run() could see it.
        with self.assertRaisesRegex(
                ValueError, r"planner.period = 0.00125 is invalid: expected a whole multiple"):
            ambidex.Scenario.paper(set={"planner.period": 0.00125})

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
        self.assertEqual((planner.duration, planner.done), (4.0, False))
        first = planner.step()
        self.assertEqual((first["t"], first["q"]), (0.0, self.scenario.initial_q))
        self.assertEqual(first["hazards"], [])
        self.assertAlmostEqual(planner.t, planner.period, places=15)
        second = planner.step()
        # q_d(κ+1) = q_d(κ) + T q̇_d(κ): the planner's Euler step.
        for q1, q0, v0 in zip(second["q"], first["q"], first["v"]):
            self.assertAlmostEqual(q1, q0 + planner.period * v0, places=14)
        # The "segment" reference is that Euler line; "hermite" passes through the samples
        # one period late.
        segment, hermite = self.scenario.reference("segment"), self.scenario.reference()
        for r in (segment, hermite):
            r.push(first["t"], first["q"], first["v"])
        q, v = segment.sample(0.0004)
        self.assertEqual(v, first["v"])
        for a, q0, v0 in zip(q, first["q"], first["v"]):
            self.assertAlmostEqual(a, q0 + 0.0004 * v0, places=15)
        hermite.push(second["t"], second["q"], second["v"])
        self.assertEqual(hermite.sample(second["t"])[0], first["q"])

    def test_planner_hazards_are_reported_and_a_stop_leaves_the_planner_where_it_was(self):
        # j10 reaches 1.626 rad in the plan: with its limit at 1.62 rad the planner meets a
        # planned joint-limit hazard, which the case study continues on.
        limit = {"robot.joints[9].limits.upper": 1.62}
        planner = ambidex.Scenario.paper(set=limit).planner()
        met = []
        while not planner.done and not met:
            met = planner.step()["hazards"]
        self.assertEqual(len(met), 1)
        self.assertRegex(met[0], r"j10.*1\.62")
        stop = ambidex.Scenario.paper(set=dict(limit, **{"hazards.joint_limit": '"stop"'}))
        planner = stop.planner()
        with self.assertRaisesRegex(ValueError, r"hazards.joint_limit = \"stop\""):
            while not planner.done:
                t, q = planner.t, planner.q
                planner.step()
        self.assertEqual((planner.t, planner.q), (t, q))


if __name__ == "__main__":
    unittest.main()

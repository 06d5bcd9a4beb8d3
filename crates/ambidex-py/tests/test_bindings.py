"""Tests of the Python bindings (run by crates/ambidex-py/test.sh, which builds and installs them).

AMBIDEX_BIN, when set, is the `ambidex` binary: the bindings' plan must then write the same
timeseries.csv as `ambidex run --planner-only`, byte for byte.
"""

import json
import math
import os
import subprocess
import tempfile
import threading
import unittest
from pathlib import Path

import ambidex

REPO = Path(__file__).resolve().parents[3]
FIXTURES = REPO / "tools" / "crosscheck" / "fixtures"
BAD_FIXTURES = REPO / "crates" / "ambidex" / "tests" / "fixtures"
PAPER_TOML = REPO / "scenarios" / "paper.toml"


class PlannerRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = ambidex.Scenario.paper()
        cls.plan = cls.scenario.plan()

    def test_the_case_study_plan_meets_the_planner_claims_it_meets_in_rust(self):
        claims = {c["figure"]: c for c in self.plan.claims}
        for figure in ("Fig. 5", "Fig. 6(a)", "Fig. 6(b)", "Fig. 6(d)", "Fig. 6(e)", "Fig. 6(f)",
                       "no violation"):
            self.assertTrue(claims[figure]["pass"], claims[figure])
        # The one the reconstruction does not give (README, "The reconstructed case study").
        self.assertFalse(claims["Fig. 6(c)"]["pass"])
        kinds = [(e["task"], e["kind"]) for e in self.plan.events]
        self.assertEqual(sorted(kinds), [(2, "insertion"), (2, "removal"),
                                         (4, "insertion"), (4, "removal")])

    def test_columns_are_the_readme_columns_one_value_per_sample(self):
        p = self.plan
        self.assertEqual(len(p), 4001)
        for name in ["t", "obj_err_pos_1", "stack_2", "rho_4", "cost_joint_limits",
                     "cost_collision", "eps_m", "sigma_s3", "w_4", "q_14", "min_finger_distance"]:
            self.assertIn(name, p.columns)
            self.assertIn(name, p)
            self.assertEqual(len(p[name]), len(p))
        self.assertAlmostEqual(p["t"][-1], 4.0, places=9)
        self.assertLess(max(p["obj_err_pos_1"][-1], p["obj_err_ori_4"][-1]), 1e-6)
        with self.assertRaisesRegex(KeyError, 'no column "q_99".*q_14'):
            p["q_99"]

    def test_the_plan_is_the_cli_plan_byte_for_byte(self):
        binary = os.environ.get("AMBIDEX_BIN")
        if not binary:
            self.skipTest("AMBIDEX_BIN is not set (test.sh sets it)")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "cli"
            subprocess.run([binary, "run", "--planner-only", "--quiet", "--out", str(out)],
                           check=True)
            mine = Path(tmp) / "py.csv"
            self.plan.write_csv(mine)
            self.assertEqual(mine.read_bytes(), (out / "timeseries.csv").read_bytes())

    def test_runs_in_threads_give_the_sequential_results(self):
        # The runs release the GIL; each is deterministic, whatever runs beside it.
        results = [None, None]

        def work(k):
            results[k] = self.scenario.plan(duration=0.3)

        threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        alone = self.scenario.plan(duration=0.3)
        for r in results:
            for name in ("q_9", "eta_finger3.u", "cost_collision"):
                self.assertEqual(r[name], alone[name])


class ClosedLoopRun(unittest.TestCase):
    def test_a_short_closed_loop_run_keeps_its_contacts_and_is_deterministic(self):
        s = ambidex.Scenario.paper()
        a, b = s.run(duration=0.2), s.run(duration=0.2)
        self.assertEqual(a.contact_breaks, [])
        self.assertAlmostEqual(a["t"][-1], 0.2, places=9)
        for name in ("f_n_1", "f_n_4", "tau_9", "q_sim_12", "obj_sim_err_pos"):
            self.assertEqual(a[name], b[name])
        self.assertGreater(min(a["f_n_1"][1:]), 1.0)  # tip 1 holds the box with ~2 N
        figures = [c["figure"] for c in a.claims]
        self.assertIn("Fig. 8", figures)
        self.assertIn("Fig. 5", figures)  # the online plan's claims come first

    def test_the_handover_releases_fingers_1_and_2_and_meets_the_passing_claims(self):
        s = ambidex.Scenario.from_file(str(REPO / "scenarios" / "handover.toml"))
        r = s.run()
        self.assertEqual(r.contact_breaks, [])
        self.assertEqual([f for f, _ in r.releases], ["finger1", "finger2"])
        self.assertTrue(all(4.5 <= t < 5.5 for _, t in r.releases))
        passing = [c for c in r.claims if c["figure"] == "Passing"]
        self.assertEqual(len(passing), 3)
        self.assertTrue(all(c["pass"] for c in passing), passing)
        self.assertEqual(r["f_n_1"][-1], 0.0)
        self.assertAlmostEqual(r["f_n_3"][-1], 2.0, delta=0.02)

    def test_the_3d_hand_carries_the_ball_and_feedback_brings_it_to_the_goal(self):
        s = ambidex.Scenario.from_file(str(REPO / "scenarios" / "ball_carry.toml"))
        plain, fed = s.run(), s.run(object_feedback=True)
        self.assertEqual(plain.contact_breaks, [])
        moved = math.dist(
            [plain[k][0] for k in ("obj_sim_x", "obj_sim_y", "obj_sim_z")],
            [plain[k][-1] for k in ("obj_sim_x", "obj_sim_y", "obj_sim_z")],
        )
        self.assertAlmostEqual(moved, 0.0938, delta=0.003)  # 80 mm up, 49 mm sideways
        self.assertLess(max(plain["obj_sim_err_pos"]), 5e-3)
        self.assertLess(fed["obj_sim_err_pos"][-1], 0.5e-3)
        violations = [c for c in plain.claims if c["figure"] == "no violation"]
        self.assertTrue(all(c["pass"] for c in violations), violations)

    def test_object_feedback_changes_the_plan(self):
        s = ambidex.Scenario.paper()
        plain, fed = s.run(duration=0.1), s.run(duration=0.1, object_feedback=True)
        self.assertNotEqual(plain["q_1"], fed["q_1"])


class GainCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.check = ambidex.Scenario.paper().check_gains(phi=1e-3)

    def test_the_check_is_the_cli_check(self):
        doc = dict(self.check)
        holds = doc.pop("holds")
        self.assertEqual(holds, doc["conditions_hold"] and doc["sampled"]["stable"])
        binary = os.environ.get("AMBIDEX_BIN")
        if not binary:
            self.skipTest("AMBIDEX_BIN is not set (test.sh sets it)")
        cli = subprocess.run([binary, "check-gains", "--json", "--phi", "1e-3"],
                             capture_output=True, text=True)
        self.assertEqual(cli.returncode, 0 if holds else 1, cli.stderr)
        self.assertEqual(json.loads(cli.stdout), doc)

    def test_the_case_study_gains_meet_theorem_1_for_finger_3_only(self):
        # README, "ambidex check-gains": with the reconstruction's gains (56) and (65) hold
        # for finger 3 only (a failure of these sufficient conditions proves nothing).
        fingers = {f["finger"]: f for f in self.check["fingers"]}
        self.assertEqual([name for name, f in fingers.items() if f["rho_interval"]],
                         ["finger3"])
        self.assertFalse(self.check["conditions_hold"])
        self.assertTrue(self.check["sampled"]["stable"])
        self.assertEqual(self.check["phi_source"], "given")
        # Raising K_D to the smallest value the check asks for makes finger 1's hold.
        kd = fingers["finger1"]["required_kd"]
        raised = ambidex.Scenario.paper(set={"controller.kd": 1.01 * kd}).check_gains(phi=1e-3)
        self.assertTrue(raised["fingers"][0]["rho_interval"], raised["fingers"][0])

    def test_bad_options_name_themselves(self):
        with self.assertRaisesRegex(ValueError,
                                    r"rho = -1 is invalid: expected a finite number > 0"):
            ambidex.Scenario.paper().check_gains(rho=-1.0)
        with self.assertRaisesRegex(ValueError, r"phi = nan is invalid|phi = NaN is invalid"):
            ambidex.Scenario.paper().check_gains(phi=math.nan)


class ScenarioErrors(unittest.TestCase):
    def test_a_missing_file_names_it(self):
        with self.assertRaisesRegex(ValueError, "no_such.toml.*cannot read the scenario"):
            ambidex.Scenario.from_file("no_such.toml")

    def test_a_misspelled_field_names_line_and_the_valid_name(self):
        text = PAPER_TOML.read_text().replace("stiffness = 1000.0", "stifness = 1000.0", 1)
        with self.assertRaisesRegex(ValueError, r"mine.toml:\d+:\d+.*stiffness"):
            ambidex.Scenario.from_toml(text, name="mine.toml")

    def test_an_indeterminate_grasp_is_refused_by_plan_and_run(self):
        text = PAPER_TOML.read_text().replace('free = ["theta2"]', 'free = ["u", "theta2"]')
        s = ambidex.Scenario.from_toml(text, name="sliding.toml")
        c = s.classify()
        self.assertTrue(c["indeterminate"])
        self.assertEqual(c["indeterminate_dim"], 1)
        self.assertEqual(len(c["indeterminate_motions"]), 1)
        paper = ambidex.Scenario.paper().classify()
        self.assertFalse(paper["indeterminate"])
        self.assertEqual([f["finger"] for f in paper["fingers"]],
                         ["finger1", "finger2", "finger3", "finger4"])
        self.assertTrue(all(f["redundant"] for f in paper["fingers"]))
        for call in (s.plan, s.run):
            with self.assertRaisesRegex(ValueError, "sliding.toml.*indeterminate"):
                call()

    def test_overrides_change_the_scenario_and_name_bad_fields(self):
        base = ambidex.Scenario.paper()
        same = ambidex.Scenario.paper(set={"planner.period": 0.001, "simulation.record_every": 5})
        self.assertEqual(same.plan(duration=0.1)["q_9"], base.plan(duration=0.1)["q_9"])
        soft = ambidex.Scenario.paper(set={"planner.tasks[1].gain": 20.0})
        self.assertNotEqual(soft.plan(duration=0.1)["q_9"], base.plan(duration=0.1)["q_9"])
        stop = ambidex.Scenario.paper(set={"hazards.singular_step": '"stop"'})
        self.assertEqual(stop.plan(duration=0.01)["q_1"], base.plan(duration=0.01)["q_1"])
        # The string override reaches the file: a value the field does not take is refused.
        with self.assertRaisesRegex(ValueError, "hazards.singular_step"):
            ambidex.Scenario.paper(set={"hazards.singular_step": '"bogus"'})
        with self.assertRaisesRegex(ValueError, r"^scenarios/paper.toml \(built in\) \(with "
                                                r"controller.kp = nan\): controller.kp = NaN is "
                                                r"invalid: expected a finite number > 0$"):
            ambidex.Scenario.paper(set={"controller.kp": math.nan}).run(duration=0.01)
        with self.assertRaisesRegex(ValueError, "with controller.kq = 1.*did you mean `kp`"):
            ambidex.Scenario.paper(set={"controller.kq": 1})
        with self.assertRaisesRegex(ValueError, r"contacts\[2\].pad.stiffness = -5 is invalid"):
            ambidex.Scenario.from_file(str(PAPER_TOML), set={"contacts[2].pad.stiffness": -5})
        # One field twice (here the table holding it): the later would replace the earlier.
        with self.assertRaisesRegex(ValueError, "`controller.kp = 20000.0` sets it"):
            ambidex.Scenario.paper(set={"controller.kp": 2e4, "controller": "{ kp = 3e4 }"})
        with self.assertRaisesRegex(ValueError, "expected a bool, an int, a float or TOML text"):
            ambidex.Scenario.paper(set={"controller.kp": [1, 2]})

    def test_bad_dynamics_inputs_are_value_errors_not_nans(self):
        m = ambidex.Scenario.paper().model()
        q, z = [0.0] * m.nq, [0.0] * m.nq
        with self.assertRaisesRegex(ValueError, "gravity = .* is not finite"):
            m.rnea(q, z, z, gravity=[math.nan, 0.0, 0.0])
        with self.assertRaisesRegex(ValueError, "gravity = .* is not finite"):
            m.gravity_torques(q, gravity=[math.inf, 0.0, 0.0])
        with self.assertRaisesRegex(ValueError, "the bias is not finite: the inputs overflow"):
            m.bias(q, [1e200] * m.nq)
        with self.assertRaisesRegex(ValueError, "forward dynamics acceleration is not finite"):
            m.forward_dynamics(q, z, [1e308] * m.nq)
        with self.assertRaisesRegex(ValueError, "every = 0 is invalid"):
            ambidex.Scenario.paper().check_gains(phi=0.001, every=0)

    def test_a_bad_duration_is_refused(self):
        s = ambidex.Scenario.paper()
        for d in (0.0, -1.0, math.nan, math.inf, 0.0015, 1e30):
            with self.assertRaisesRegex(ValueError, "duration"):
                s.plan(duration=d)
            with self.assertRaisesRegex(ValueError, "duration"):
                s.run(duration=d)


class ModelKinematicsAndDynamics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = ambidex.Model.from_urdf(str(FIXTURES / "mixed_joints.urdf"))

    def sample(self, k):
        n = self.model.nq
        return [0.3 * math.sin(1.7 * (i + 1) + k) for i in range(n)]

    def test_joint_order_is_the_urdf_file_order(self):
        self.assertEqual(self.model.joint_names,
                         ["z_slide", "m_spin", "b_tilt", "a_side", "y_roll", "c_lift"])

    def test_frame_jacobians_match_central_differences(self):
        q, h = self.sample(0), 1e-6
        frames = self.model.fk(q)
        for k in range(self.model.nq):
            plus, minus = list(q), list(q)
            plus[k] += h
            minus[k] -= h
            fp, fm = self.model.fk(plus), self.model.fk(minus)
            for name, f in frames.items():
                for row in range(3):
                    fd = (fp[name]["position"][row] - fm[name]["position"][row]) / (2 * h)
                    self.assertAlmostEqual(f["jacobian"][row][k], fd, delta=1e-7, msg=name)

    def test_rnea_is_mass_matrix_times_a_plus_bias_and_bias_at_rest_is_gravity(self):
        q, v, a = self.sample(1), self.sample(2), self.sample(3)
        g = (0.0, -9.81, 0.0)
        m, b = self.model.mass_matrix(q), self.model.bias(q, v, g)
        tau = self.model.rnea(q, v, a, g)
        for i in range(self.model.nq):
            self.assertAlmostEqual(tau[i], sum(m[i][j] * a[j] for j in range(len(a))) + b[i],
                                   delta=1e-12)
        rest = self.model.bias(q, [0.0] * self.model.nq, g)
        self.assertEqual(rest, self.model.gravity_torques(q, g))

    def test_forward_dynamics_inverts_the_inverse_dynamics(self):
        m = ambidex.Model.from_urdf(str(FIXTURES / "mixed_joints.urdf"))
        q, v = [0.05, 1.1, 0.2, 0.3, -0.7, 0.05], [0.4, -1.1, 0.3, 0.2, -0.6, 0.9]
        a = [1.5, -2.0, 0.7, -0.3, 2.2, 1.1]
        for model in (m, m.with_armature([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])):
            tau = model.rnea(q, v, a, gravity=(0.0, -9.81, 0.0))
            back = model.forward_dynamics(q, v, tau, gravity=(0.0, -9.81, 0.0))
            for x, y in zip(back, a):
                self.assertAlmostEqual(x, y, delta=1e-9)
        with self.assertRaises(ValueError):
            m.forward_dynamics(q, v, [1.0])

    def test_armature_adds_to_the_diagonal_only(self):
        q, v, a = self.sample(4), self.sample(5), self.sample(6)
        arm = [0.01 * (i + 1) for i in range(self.model.nq)]
        armed = self.model.with_armature(arm)
        m0, m1 = self.model.mass_matrix(q), armed.mass_matrix(q)
        for i in range(self.model.nq):
            for j in range(self.model.nq):
                self.assertAlmostEqual(m1[i][j] - m0[i][j], arm[i] if i == j else 0.0,
                                       delta=1e-15)
        tau0, tau1 = self.model.rnea(q, v, a), armed.rnea(q, v, a)
        for i in range(self.model.nq):
            self.assertAlmostEqual(tau1[i] - tau0[i], arm[i] * a[i], delta=1e-12)
        with self.assertRaisesRegex(ValueError, "armature = -1 is invalid"):
            self.model.with_armature([-1.0] + arm[1:])

    def test_bad_inputs_raise_named_errors(self):
        n = self.model.nq
        with self.assertRaisesRegex(ValueError, r"q has 2 values, the model has 6 joints \(z_slide"):
            self.model.mass_matrix([0.0, 0.0])
        with self.assertRaisesRegex(ValueError, r"v\[1\] \(joint 'm_spin'\) = NaN is not finite"):
            self.model.bias([0.0] * n, [0.0, math.nan] + [0.0] * (n - 2))
        with self.assertRaisesRegex(KeyError, "no_frame"):
            self.model.fk([0.0] * n, frames=["no_frame"])
        with self.assertRaisesRegex(ValueError, "cycle.urdf"):
            ambidex.Model.from_urdf(str(BAD_FIXTURES / "cycle.urdf"))

    def test_the_scenario_model_is_in_q_order(self):
        s = ambidex.Scenario.paper()
        m = s.model()
        self.assertEqual(m.joint_names, s.joint_names)
        tips = m.fk(s.initial_q, frames=["tip1", "tip3"])
        self.assertEqual(sorted(tips), ["tip1", "tip3"])
        # Tip 1 presses on the box's top face (y = 0.1 + 0.0143 m) through its 24.5 mm pad.
        self.assertAlmostEqual(tips["tip1"]["position"][0], -0.03, delta=1e-9)

    def test_the_exported_urdf_is_the_scenario_robot(self):
        s = ambidex.Scenario.paper()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "paper.urdf"
            s.export_urdf(path)
            exported = ambidex.Model.from_urdf(path)
        model = s.model()
        self.assertEqual(exported.joint_names, model.joint_names)
        q, v = s.initial_q, [0.1 * (k + 1) for k in range(model.nq)]
        for a, b in zip(exported.mass_matrix(q), model.mass_matrix(q)):
            for x, y in zip(a, b):
                self.assertAlmostEqual(x, y, delta=1e-12)
        gravity = [0.0, -9.81, 0.0]
        for x, y in zip(exported.bias(q, v, gravity), model.bias(q, v, gravity)):
            self.assertAlmostEqual(x, y, delta=1e-12)
        with self.assertRaisesRegex(ValueError, "cannot write"):
            s.export_urdf(Path("/nonexistent-dir/paper.urdf"))

    def test_the_resolved_toml_loads_back_and_shows_the_overrides(self):
        s = ambidex.Scenario.paper(set={"controller.kd": 30.0})
        text = s.resolved_toml()
        self.assertIn("kd = 30.0", text)
        again = ambidex.Scenario.from_toml(text, name="resolved.toml")
        self.assertEqual((again.joint_names, again.initial_q), (s.joint_names, s.initial_q))
        self.assertEqual(again.plan(duration=0.05)["q_1"], s.plan(duration=0.05)["q_1"])
        binary = os.environ.get("AMBIDEX_BIN")
        if not binary:
            self.skipTest("AMBIDEX_BIN is not set (test.sh sets it)")
        cli = subprocess.run([binary, "scenario", "show", "--set", "controller.kd=30.0"],
                             capture_output=True, text=True, check=True)
        self.assertEqual(cli.stdout, text)


if __name__ == "__main__":
    unittest.main()

//! The report's claims table for the closed loop (Figs. 7-9) says what the closed-loop tests
//! assert: every closed-loop claim holds on the built-in case study.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::claims::{closed_loop_claims, ClaimSettings};
use ambidex::scenario::Scenario;
use ambidex::sim::closed_loop::{self, ClosedLoopOptions};

#[test]
fn every_closed_loop_claim_holds_on_the_case_study() {
    let s = Scenario::paper().unwrap();
    let r = closed_loop::run(&s, &ClosedLoopOptions::default()).unwrap();
    let claims = closed_loop_claims(
        &r.series,
        r.contact_breaks.len(),
        r.saturated_steps,
        &ClaimSettings::paper(),
    );
    assert_eq!(claims.len(), 5, "{claims:#?}");
    for c in &claims {
        assert!(c.pass, "{c:?}");
    }
}

#[test]
fn a_clipped_torque_command_fails_fig_9_although_the_applied_torques_stay_within_the_limit() {
    // At 0.3 N m the limit clips the case study's commands (they reach 0.56 N m): the applied
    // torques never pass 1.5 N m, the claim's bound, but the controller did not get its way.
    let o = [ambidex::scenario::FieldOverride {
        path: "controller.torque_limit".into(),
        value: "0.3".into(),
    }];
    let s = Scenario::paper_with(&o).unwrap();
    let r = closed_loop::run(
        &s,
        &ClosedLoopOptions {
            duration: Some(0.5),
            ..ClosedLoopOptions::default()
        },
    )
    .unwrap();
    assert!(r.saturated_steps > 0);
    let claims = closed_loop_claims(
        &r.series,
        r.contact_breaks.len(),
        r.saturated_steps,
        &ClaimSettings::paper(),
    );
    let fig9 = claims.iter().find(|c| c.figure == "Fig. 9").unwrap();
    assert!(!fig9.pass && fig9.measured.contains("clipped"), "{fig9:?}");
}

#[test]
fn a_finger_without_a_desired_force_is_judged_against_the_largest() {
    // Fig. 8 on a history with f_d = 2 N and 0 N: the second finger's error (N) is measured
    // against 5 % of 2 N, and the statement says so.
    let judge = |zero_finger_error: f64| {
        let columns = ["t", "force_err_1", "force_err_2"]
            .map(String::from)
            .to_vec();
        let mut series = ambidex::record::TimeSeries::new(columns, 2);
        series.push_row(&[0.0, 0.5, 0.5]);
        series.push_row(&[1.0, 0.05, zero_finger_error]);
        let settings = ClaimSettings {
            desired_forces: vec![2.0, 0.0],
            ..ClaimSettings::paper()
        };
        closed_loop_claims(&series, 0, 0, &settings)
            .into_iter()
            .find(|c| c.figure == "Fig. 8" && c.statement.contains("normal-force"))
            .unwrap()
    };
    let within = judge(0.08);
    assert!(
        within.pass && within.statement.contains("f_d = 0"),
        "{within:?}"
    );
    assert!(within.measured.contains("0.080 N (f_d = 0)"), "{within:?}");
    assert!(!judge(0.12).pass);
}

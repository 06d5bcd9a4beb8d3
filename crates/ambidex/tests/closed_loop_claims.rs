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
    let claims = closed_loop_claims(&r.series, r.contact_breaks.len(), &ClaimSettings::paper());
    assert_eq!(claims.len(), 5, "{claims:#?}");
    for c in &claims {
        assert!(c.pass, "{c:?}");
    }
}

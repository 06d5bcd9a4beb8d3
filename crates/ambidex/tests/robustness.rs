//! Faults in closed loop: each fault changes the run (so it is really injected), the runs are
//! seeded (same seed, same outcome), and the case study survives the table's faults.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::scenario::Scenario;
use ambidex::sim::robustness::{run_fault, Fault};

#[test]
fn faults_are_injected_seeded_and_survived() {
    let s = Scenario::paper().unwrap();
    let nominal = run_fault(&s, Fault::Nominal, 1);
    assert!(nominal.failure.is_none() && nominal.contacts_held);
    for fault in [
        Fault::ForceNoise(0.05),
        Fault::MassScale(1.2),
        Fault::StiffnessScale(0.7),
        Fault::DroppedSamples(0.3),
    ] {
        let a = run_fault(&s, fault, 3);
        assert!(a.failure.is_none(), "{fault:?}: {:?}", a.failure);
        assert!(a.contacts_held, "{fault:?} broke a contact");
        assert!(
            a.final_force_errors.iter().all(|e| *e < 0.05),
            "{fault:?}: {:?}",
            a.final_force_errors
        );
        assert_ne!(
            a.final_object_error, nominal.final_object_error,
            "{fault:?} changed nothing"
        );
    }
    // The encoder and timing faults are injected too (the run changes), and seeded.
    for fault in [
        Fault::EncoderNoise(1e-4, 0.01),
        Fault::ControlDelay(1),
        Fault::DroppedSamples(0.05),
    ] {
        let a = run_fault(&s, fault, 3);
        assert_ne!(
            a.final_object_error, nominal.final_object_error,
            "{fault:?} changed nothing"
        );
        assert_eq!(a, run_fault(&s, fault, 3), "{fault:?} is not repeatable");
    }
    let e3 = run_fault(&s, Fault::EncoderNoise(1e-4, 0.01), 3);
    let e4 = run_fault(&s, Fault::EncoderNoise(1e-4, 0.01), 4);
    assert_ne!(e3.final_object_error, e4.final_object_error);
    // A fault size out of range is an error of the run, not a panic.
    let bad = run_fault(&s, Fault::DroppedSamples(1.5), 1);
    let message = bad.failure.expect("a probability of 1.5 was accepted");
    assert!(message.contains("drop_probability"), "{message}");
    let message = run_fault(&s, Fault::ControlDelay(usize::MAX), 1)
        .failure
        .expect("an endless delay was accepted");
    assert!(message.contains("timing_fault.delay"), "{message}");

    // The noise is seeded: the same seed gives the same run, another seed another.
    let a = run_fault(&s, Fault::ForceNoise(0.05), 3);
    let b = run_fault(&s, Fault::ForceNoise(0.05), 3);
    let c = run_fault(&s, Fault::ForceNoise(0.05), 4);
    assert_eq!(a, b);
    assert_ne!(a.final_force_errors, c.final_force_errors);
}

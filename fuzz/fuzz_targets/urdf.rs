//! libFuzzer target (`cargo fuzz run urdf`, nightly): the URDF loader, kinematics and dynamics.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = ambidex_fuzz::urdf(data);
});

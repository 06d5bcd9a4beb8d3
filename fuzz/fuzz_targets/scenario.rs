//! libFuzzer target (`cargo fuzz run scenario`, nightly): the scenario parser and builder.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/urdf");
    let _ = ambidex_fuzz::scenario(data, &base);
});

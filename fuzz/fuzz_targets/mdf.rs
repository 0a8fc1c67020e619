//! libFuzzer target: `frfkit::fuzz::mdf` (see src/fuzz.rs for what it checks).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    frfkit::fuzz::mdf(data);
});

//! libFuzzer target: `frfkit::fuzz::mat` (see src/fuzz.rs for what it checks).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    frfkit::fuzz::mat(data);
});

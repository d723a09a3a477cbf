//! Fuzz target: [`vvl::fuzzing::lift_table`] must not panic on any bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = vvl::fuzzing::lift_table(data);
});

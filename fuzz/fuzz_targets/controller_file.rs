//! Any text as a controller file: parsing and validation either refuse it
//! with a `FileError` or give a file that fits its own plant size, writes
//! back to text that reads back the same, and whose law builds (or is
//! refused with a `LawError`) and runs a few ticks, as controller-proc does.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use wire::ControllerFile;
use wire::law::{ControlLaw, DelayRounding};

fuzz_target!(|text: &str| {
    let Ok(file) = ControllerFile::from_toml_str("fuzz.toml", text) else { return };
    file.check_fits(Path::new("fuzz.toml"), file.dof, file.inputs).expect("a file fits its own size");
    let written = file.to_toml_string();
    let again = ControllerFile::from_toml_str("again.toml", &written).expect("a written file reads back");
    assert_eq!(again.to_toml_string(), written, "written twice, the same text");
    for rounding in [DelayRounding::Refuse, DelayRounding::Nearest] {
        for rate_hz in [1000.0, 1.0] {
            let Ok(mut law) = ControlLaw::new(&file, rate_hz, rounding) else { continue };
            let (q, mut u) = (vec![0.01; law.dof()], vec![0.0; law.inputs()]);
            for _ in 0..3 {
                law.command(&q, &q, &mut u);
            }
        }
    }
});

//! `cargo fuzz run loaders`: every document loader of sfc-tune on arbitrary bytes (as UTF-8
//! text): controller, scenario (plan included), tuning and checkpoint. A panic, an abort or
//! a timeout is a finding; rejections are expected and must name the file.

#![no_main]

use libfuzzer_sys::fuzz_target;

const SOURCE: &str = "fuzz-input.json";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = sfc_docs::ControllerDoc::parse(text, SOURCE) {
        assert!(e.to_string().contains(SOURCE), "{e}");
    }
    let _ = sfc_docs::ControllerDoc::parse_lenient(text, SOURCE);
    if let Err(e) = sfc_docs::LoadedScenario::parse(text, SOURCE) {
        assert!(e.to_string().contains(SOURCE), "{e}");
    }
    if let Err(e) = sfc_tuning::LoadedTuning::parse(text, SOURCE) {
        assert!(e.to_string().contains(SOURCE), "{e}");
    }
    if let Err(e) = ga::checkpoint::CheckpointFile::parse(text, SOURCE) {
        assert!(e.to_string().contains(SOURCE), "{e}");
    }
});

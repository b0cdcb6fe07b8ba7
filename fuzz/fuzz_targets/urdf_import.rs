//! Fuzzes the URDF importer (`model::urdf::import` with `UrdfSource::Text`).
//!
//! Input layout: the first line names the chain, `BASE TIP [JOINT=VALUE ...]` (base link, tip link,
//! locked joints); the rest is the URDF text. An imported model is also written as TOML and read
//! back with `model::parse_str`, as `robodyn import` and `Builder::model_urdf` do.
//!
//! Any panic, stack overflow or time-out is a bug: a bad URDF must give a `UrdfImportError`.
//! One exception, known and handled: RustyXML (under urdf-rs) panics on some namespace
//! declarations, and `import` catches that panic and returns an error (see the regression test
//! `xml_layer_panic_is_an_error`); libFuzzer's panic hook would still abort on it, so panics
//! raised inside RustyXML's own source are let through to `import`'s handler.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robodyn_codegen::model::{self, urdf};

static HOOK: std::sync::Once = std::sync::Once::new();

fuzz_target!(|data: &[u8]| {
    HOOK.call_once(|| {
        let abort_on_panic = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_rustyxml = info
                .location()
                .is_some_and(|l| l.file().contains("/RustyXML-"));
            if !in_rustyxml {
                abort_on_panic(info);
            }
        }));
    });
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (header, xml) = text.split_once('\n').unwrap_or((text, ""));
    let mut words = header.split_whitespace();
    let (Some(base), Some(tip)) = (words.next(), words.next()) else {
        return;
    };
    let locks: Vec<(String, f64)> = words
        .filter_map(|w| {
            let (j, v) = w.split_once('=')?;
            Some((j.to_string(), v.parse().ok()?))
        })
        .collect();
    let source = urdf::UrdfSource::Text {
        text: xml,
        name: "fuzz.urdf",
    };
    let Ok(file) = urdf::import(source, base, tip, &locks, &urdf::ImportOptions::default()) else {
        return;
    };
    let Ok(toml_text) = urdf::to_toml(&file, "fuzz.urdf", "fuzz") else {
        return;
    };
    let _ = model::parse_str(&toml_text, "fuzz.toml", "fuzz");
});

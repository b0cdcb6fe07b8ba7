//! Regression tests for inputs that crashed or hung the model parser, the resolver or the URDF
//! importer (found while fuzzing them; the inputs are in `tests/fuzz_inputs/`, each file says what
//! it broke). Every one must now give an error that names the problem, on the default 2 MB test
//! thread stack, with a bounded amount of work.

use robodyn_codegen::model::diagnostics::CONTEXT_CHARS;
use robodyn_codegen::model::urdf::{self, ImportOptions, UrdfImportError, UrdfSource};
use robodyn_codegen::model::{ModelError, parse_str};

fn input(name: &str) -> String {
    let path = format!("{}/tests/fuzz_inputs/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn problems(name: &str) -> ModelError {
    match parse_str(&input(name), name, "fuzz") {
        Ok(_) => panic!("{name} resolved; it must be rejected"),
        Err(e) => e,
    }
}

fn assert_message(e: &ModelError, needle: &str) {
    assert!(
        e.problems().iter().any(|p| p.message.contains(needle)),
        "no problem mentions `{needle}`:\n{e}"
    );
}

#[test]
fn deep_parentheses_are_an_error() {
    let e = problems("deep_parentheses.toml");
    assert_message(&e, "nested more than 64 levels deep");
    // the caret points into the expression, at the 65th parenthesis
    let p = &e.problems()[0];
    assert_eq!((p.line, p.column), (4, 6 + 64));
}

#[test]
fn deep_signs_are_an_error() {
    let e = problems("deep_signs.toml");
    assert_message(&e, "nested more than 64 levels deep");
}

#[test]
fn long_chains_of_derived_parameters_are_an_error() {
    let e = problems("derived_chain.toml");
    assert_message(&e, "more than 64 nested derived parameters");
}

#[test]
fn exponentially_growing_parameters_are_an_error() {
    let e = problems("exponential_parameters.toml");
    assert_message(&e, "more than 10000 nodes");
    // p13 = p12·p12 is the first with more than 10000 nodes (2^14 − 1 = 16383); the later ones
    // fail because p13 did, each reported once
    assert!(e.problems().len() <= 41, "{} problems", e.problems().len());
}

#[test]
fn deep_resolved_trees_are_an_error_reported_once() {
    let e = problems("failing_chain.toml");
    // p_k = p_{k-1} + 1 is k + 1 levels deep: p256 is the first past the limit of 256
    assert_message(&e, "257 levels deep once its parameters are substituted");
    let first = &e.problems()[0];
    assert_eq!(first.line, 5 + 256, "{first}");
    // a wrong definition is reported where it is defined, and nowhere else: the 1744 later
    // parameters built on p256, x and the joint's `a = "x"` fail silently (no cascade)
    assert_eq!(e.problems().len(), 1, "{e}");
}

#[test]
fn problems_on_one_long_line_show_a_window_of_it() {
    let e = problems("one_line_errors.toml");
    let ps = e.problems();
    assert_eq!(ps.len(), 4000, "two problems per joint");
    let mut last = 0;
    for p in ps {
        assert_eq!(p.line, 3);
        assert!(p.column >= last, "columns in source order");
        last = p.column;
        let shown = p.source_line.chars().count();
        assert!(shown <= 2 * CONTEXT_CHARS + 1, "{shown} characters shown");
        // the caret still points at the joint type `"bogus"` or the joint table in the window
        assert!(p.caret >= 1 && p.caret <= shown + 1);
    }
    // the window starts where the caret's column says: the text under the caret is in the file
    let text = input("one_line_errors.toml");
    let line = text.lines().nth(2).expect("line 3");
    let p = ps
        .iter()
        .find(|p| p.message.contains("unknown joint type"))
        .expect("a type error");
    let from_line: String = line.chars().skip(p.column - 1).take(7).collect();
    let from_window: String = p.source_line.chars().skip(p.caret - 1).take(7).collect();
    assert_eq!(from_line, from_window);
    assert_eq!(from_line, "\"bogus\"");
}

#[test]
fn deeply_nested_urdf_is_an_error() {
    let text = input("deep_xml.urdf");
    let source = UrdfSource::Text {
        text: &text,
        name: "deep_xml.urdf",
    };
    match urdf::import(source, "base", "tip", &[], &ImportOptions::default()) {
        Err(UrdfImportError::Malformed { message, .. }) => {
            assert!(message.contains("nested more than 256 levels"), "{message}")
        }
        other => panic!("expected a malformed-URDF error, got {other:?}"),
    }
}

#[test]
fn xml_layer_panic_is_an_error() {
    let text = input("xmlns_xmlns.urdf");
    let source = UrdfSource::Text {
        text: &text,
        name: "xmlns_xmlns.urdf",
    };
    match urdf::import(source, "base", "tip", &[], &ImportOptions::default()) {
        Err(UrdfImportError::Malformed { message, .. }) => {
            assert!(message.contains("No namespace prefix bound"), "{message}")
        }
        other => panic!("expected a malformed-URDF error, got {other:?}"),
    }
}

//! Turning URDF joint and robot names into Rust identifiers for coordinates and parameters.

use std::collections::HashSet;

/// Words that cannot be used as identifiers, plus `base` (reserved for the base frame).
const RESERVED: &[&str] = &[
    "as", "async", "await", "base", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
    "move", "mut", "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true",
    "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// A snake_case identifier from an arbitrary name: ASCII letters lower-cased, every other
/// character except digits and `_` replaced by `_`, a leading digit prefixed with `j`, reserved
/// words suffixed with `_joint`. `"Shoulder Pan-Joint"` → `"shoulder_pan_joint"`.
pub fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if id.is_empty() || id.chars().all(|c| c == '_') {
        id = format!("j{id}");
    }
    if id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, 'j');
    }
    if RESERVED.contains(&id.as_str()) {
        id.push_str("_joint");
    }
    id
}

/// Identifiers for all `names`, made distinct by appending `_2`, `_3`, ... to later duplicates.
pub fn distinct_identifiers<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut used = HashSet::new();
    let mut out = Vec::new();
    for name in names {
        let base = identifier(name);
        let mut id = base.clone();
        let mut n = 2;
        while !used.insert(id.clone()) {
            id = format!("{base}_{n}");
            n += 1;
        }
        out.push(id);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitizes_to_snake_case_identifiers() {
        assert_eq!(identifier("Shoulder Pan-Joint"), "shoulder_pan_joint");
        assert_eq!(identifier("panda_joint1"), "panda_joint1");
        assert_eq!(identifier("1st"), "j1st");
        assert_eq!(identifier("type"), "type_joint");
        assert_eq!(identifier("base"), "base_joint");
        assert_eq!(identifier(""), "j");
        assert_eq!(identifier("--"), "j__");
        assert_eq!(identifier("ë"), "j_");
    }

    #[test]
    fn duplicates_get_numbered() {
        assert_eq!(
            distinct_identifiers(["a-b", "a_b", "A.B"]),
            ["a_b", "a_b_2", "a_b_3"]
        );
    }
}

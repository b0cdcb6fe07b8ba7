//! `robodyn identify --consistent --write-urdf out.urdf`: the URDF a model was imported from,
//! with the consistent mass properties in place of its `<inertial>` elements.
//!
//! A model imported by `robodyn import --symbolic-inertia` names, in the doc of each link's
//! mass parameter, the URDF links it folds together (`(URDF a + b + c)`, the moving link
//! first; fixed children and locked subtrees after it). The moving link gets an `<inertial>`
//! with the estimated mass, centre of mass and inertia about it (in its own frame, which is the
//! model's link frame); the links folded into it lose theirs, since their mass is now part of
//! the moving link's: importing the written URDF again folds to the same numbers. Everything
//! else in the file is kept byte for byte (the elements are located with `roxmltree` and edited
//! in place).

use std::ops::Range;

/// Mass properties of one model link and the URDF links it stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInertial {
    /// URDF link names, the moving link first.
    pub links: Vec<String>,
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass in the moving link's frame [m].
    pub com: [f64; 3],
    /// Inertia about the centre of mass, `[xx, yy, zz, xy, xz, yz]` [kg m²].
    pub inertia: [f64; 6],
}

fn inertial_xml(l: &LinkInertial, indent: &str) -> String {
    let [xx, yy, zz, xy, xz, yz] = l.inertia;
    let [x, y, z] = l.com;
    format!(
        "<inertial>\n{indent}  <origin xyz=\"{x:?} {y:?} {z:?}\" rpy=\"0 0 0\"/>\n{indent}  <mass value=\"{m:?}\"/>\n{indent}  <inertia ixx=\"{xx:?}\" ixy=\"{xy:?}\" ixz=\"{xz:?}\" iyy=\"{yy:?}\" iyz=\"{yz:?}\" izz=\"{zz:?}\"/>\n{indent}</inertial>",
        m = l.mass
    )
}

/// The whitespace before byte `at` on its line.
fn indent_at(text: &str, at: usize) -> String {
    let line = text[..at].rfind('\n').map_or(0, |i| i + 1);
    text[line..at]
        .chars()
        .take_while(|c| c.is_whitespace())
        .collect()
}

/// The end (exclusive) of the start tag of the element starting at `start`, and whether it
/// closes itself (`<link .../>`).
fn start_tag_end(text: &str, start: usize) -> Option<(usize, bool)> {
    let mut quote: Option<char> = None;
    for (i, c) in text[start..].char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '>') => {
                let end = start + i + 1;
                return Some((end, text[..end - 1].ends_with('/')));
            }
            _ => {}
        }
    }
    None
}

/// The `<inertial>` child of a link element.
fn inertial_of<'a, 'i>(n: roxmltree::Node<'a, 'i>) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name("inertial"))
}

/// `text` (the URDF at `path`) with the `<inertial>` elements of `links` replaced.
pub fn rewrite(text: &str, path: &str, links: &[LinkInertial]) -> Result<String, String> {
    let doc = roxmltree::Document::parse(text).map_err(|e| format!("{path}: {e}"))?;
    let find = |name: &str| {
        doc.root_element()
            .children()
            .find(|n| n.has_tag_name("link") && n.attribute("name") == Some(name))
            .ok_or_else(|| format!("{path}: no link `{name}` (the model names it)"))
    };
    let mut edits: Vec<(Range<usize>, String)> = Vec::new();
    for l in links {
        let Some((own, folded)) = l.links.split_first() else {
            continue;
        };
        let node = find(own)?;
        let start = node.range().start;
        match inertial_of(node) {
            Some(old) => {
                let r = old.range();
                let indent = indent_at(text, r.start);
                edits.push((r, inertial_xml(l, &indent)));
            }
            None => {
                let (end, closed) = start_tag_end(text, start)
                    .ok_or_else(|| format!("{path}: link `{own}`: unterminated start tag"))?;
                let outer = indent_at(text, start);
                let inner = format!("{outer}  ");
                let block = inertial_xml(l, &inner);
                if closed {
                    edits.push((end - 2..end, format!(">\n{inner}{block}\n{outer}</link>")));
                } else {
                    edits.push((end..end, format!("\n{inner}{block}")));
                }
            }
        }
        for name in folded {
            if let Some(old) = inertial_of(find(name)?) {
                // the element and the whitespace before it on its line
                let r = old.range();
                let from = r.start - indent_at(text, r.start).len();
                let from = if text[..from].ends_with('\n') {
                    from - 1
                } else {
                    from
                };
                edits.push((from..r.end, String::new()));
            }
        }
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    roxmltree::Document::parse(&out)
        .map_err(|e| format!("the written URDF does not parse: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertials_are_replaced_inserted_and_removed_in_place() {
        let urdf = "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"a\">\n    <inertial>\n      <mass value=\"1\"/>\n    </inertial>\n    <visual/>\n  </link>\n  <link name=\"b\"/>\n  <link name=\"c\">\n    <inertial><mass value=\"3\"/></inertial>\n  </link>\n</robot>\n";
        let l = |links: &[&str], m: f64| LinkInertial {
            links: links.iter().map(|s| s.to_string()).collect(),
            mass: m,
            com: [0.1, 0.0, -0.2],
            inertia: [0.01, 0.02, 0.03, 0.0, 0.001, 0.0],
        };
        let out = rewrite(urdf, "r.urdf", &[l(&["a"], 2.5), l(&["b", "c"], 4.0)]).unwrap();
        let doc = roxmltree::Document::parse(&out).unwrap();
        let mass = |name: &str| {
            doc.descendants()
                .find(|n| n.has_tag_name("link") && n.attribute("name") == Some(name))
                .and_then(|n| n.descendants().find(|c| c.has_tag_name("mass")))
                .and_then(|m| m.attribute("value"))
                .map(str::to_string)
        };
        assert_eq!(mass("a").as_deref(), Some("2.5"));
        assert_eq!(mass("b").as_deref(), Some("4.0"));
        assert_eq!(mass("c"), None);
        assert_eq!(mass("base"), None);
        // the rest is untouched
        assert!(out.contains("    <visual/>\n  </link>"), "{out}");
        assert!(
            out.starts_with("<robot name=\"r\">\n  <link name=\"base\"/>\n"),
            "{out}"
        );
        assert!(
            rewrite(urdf, "r.urdf", &[l(&["zz"], 1.0)])
                .unwrap_err()
                .contains("`zz`")
        );
    }
}

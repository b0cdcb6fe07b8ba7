//! A linear pre-scan of URDF text for its element nesting depth, so that absurdly deep XML is
//! rejected with an error before the XML deserializer, whose recursion (and time) grows with the
//! depth, sees it. Real URDFs nest a few levels (`robot` › `link` › `inertial` › `mass`).

/// Deepest element nesting accepted.
pub const MAX_DEPTH: usize = 256;

/// The nesting depth of the elements of `text`, counting up to `MAX_DEPTH + 1` at most (the scan
/// stops there). Comments, CDATA sections, processing instructions and declarations (`<!...>`)
/// do not nest; quoted attribute values may hold `>`; `<x/>` opens and closes at once. Malformed
/// markup is counted as best it can: the XML parser reports it afterwards.
pub fn depth(text: &str) -> usize {
    let b = text.as_bytes();
    let (mut i, mut depth, mut max) = (0, 0usize, 0usize);
    let skip_past = |from: usize, end: &[u8]| -> usize {
        b[from..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |p| from + p + end.len())
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_past(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_past(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_past(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            i = skip_past(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_past(i + 2, b">");
        } else {
            // an opening tag: find its end outside quoted attribute values
            let mut j = i + 1;
            let mut quote: Option<u8> = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let self_closing = j > i + 1 && j <= b.len() && b[j - 1] == b'/';
            if !self_closing {
                depth += 1;
                max = max.max(depth);
                if max > MAX_DEPTH {
                    return max;
                }
            }
            i = j + 1;
        }
    }
    max
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_elements_not_markup() {
        assert_eq!(depth(""), 0);
        assert_eq!(depth("<robot/>"), 0);
        assert_eq!(depth("<robot><link name=\"a\"/></robot>"), 1);
        let urdf = "<?xml version=\"1.0\"?><!-- <a><b><c> --><robot name=\"r\">\
                    <link name=\"l\"><inertial><mass value=\"1\"/></inertial></link>\
                    <joint name=\"j\" type=\"fixed\"><parent link=\"x>y\"/></joint></robot>";
        assert_eq!(depth(urdf), 3);
        assert_eq!(
            depth(&format!("{}{}", "<x>".repeat(10), "</x>".repeat(10))),
            10
        );
        assert_eq!(depth(&"<x>".repeat(10_000)), MAX_DEPTH + 1);
    }
}

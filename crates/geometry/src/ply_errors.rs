//! A PLY payload error as a user reads it: `ply-rs-bw` reports "Line N" counted from the start
//! of the element being read (0 for the first entry), with its parser's debug dump; this gives
//! the line of the file instead (the header's lines, then one per entry of each earlier
//! element, for ASCII files), the entry, what the header declares for it, and for a file that
//! ends too soon, how many of the declared entries came.

use ply_rs_bw::ply::ElementDef;

/// Where an element's entries start: the file line of its first entry (ASCII files only).
#[derive(Clone, Copy)]
pub(crate) struct Start {
    /// The 1-based line of the element's first entry, or `None` for a binary file.
    pub line: Option<usize>,
}

/// The number after `key` in `text` (as "Line 3" or "got 2").
fn number_after(text: &str, key: &str) -> Option<usize> {
    let rest = &text[text.find(key)? + key.len()..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// The text between `String: '` and the next quote: the entry's line as read.
fn entry_text(text: &str) -> Option<&str> {
    let key = "String: '";
    let rest = &text[text.find(key)? + key.len()..];
    Some(rest[..rest.find('\'')?].trim())
}

/// What the header declares an entry of `element` to hold: its properties' names in order.
fn declared(element: &ElementDef) -> String {
    let names: Vec<&str> = element.properties.keys().map(String::as_str).collect();
    names.join(" ")
}

/// The message for `error`, raised while reading the entries of `element` starting at
/// `start`.
pub(crate) fn payload_error(error: &std::io::Error, element: &ElementDef, start: Start) -> String {
    let text = error.to_string();
    let ends = error.kind() == std::io::ErrorKind::UnexpectedEof || text.contains("UnexpectedEof");
    let name = &element.name;
    let count = element.count;
    let index = number_after(&text, "Line ");
    if ends {
        let at = match (start.line, index) {
            (Some(line), Some(i)) => format!("line {}: ", line + i),
            _ => String::new(),
        };
        let within = match number_after(&text, "got ") {
            Some(got) => format!("after {got} of"),
            None => "inside".to_string(),
        };
        return format!(
            "{at}the file ends {within} the {count} `{name}` entries its header declares \
             (truncated?)"
        );
    }
    match (start.line, index, entry_text(&text)) {
        (Some(line), Some(i), Some(entry)) => format!(
            "line {}: `{entry}` is not a `{name}` entry as the header declares it ({}), entry {} \
             of {count}",
            line + i,
            declared(element),
            i + 1,
        ),
        _ => {
            let detail = text.replace("\n\t", "; ").replace('\n', " ");
            format!(
                "element `{name}` ({count} entries of {}): {detail}",
                declared(element)
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ply_rs_bw::ply::{PropertyDef, PropertyType, ScalarType};

    fn vertex(count: usize) -> ElementDef {
        let mut e = ElementDef::new("vertex".to_string());
        e.count = count;
        for p in ["x", "y", "z"] {
            let def = PropertyDef::new(p.to_string(), PropertyType::Scalar(ScalarType::Float));
            e.properties.insert(p.to_string(), def);
        }
        e
    }

    #[test]
    fn messages_name_the_line_the_entry_and_what_came() {
        use std::io::ErrorKind::{InvalidInput, UnexpectedEof};
        // (the error's kind and text as ply-rs makes them, the element's first line, message)
        let cases = [
            // An ASCII entry named by its line in the file.
            (
                InvalidInput,
                "Line 2: Couldn't read element line.\n\tString: '0 zero 0\n'\n\tError: …",
                Some(11),
                "line 13: `0 zero 0` is not a `vertex` entry as the header declares it (x y z), \
                 entry 3 of 5",
            ),
            // A short file says how many entries came.
            (
                UnexpectedEof,
                "Line 2: Unexpected end of file while reading element 'vertex' (expected 5, got 2).",
                Some(11),
                "line 13: the file ends after 2 of the 5 `vertex` entries its header declares \
                 (truncated?)",
            ),
            // Binary: no line; an end inside a list is wrapped in another kind of error.
            (
                InvalidInput,
                "Couldn't find a list element at index 1.\n\tError: Error { kind: UnexpectedEof }",
                None,
                "the file ends inside the 5 `vertex` entries its header declares (truncated?)",
            ),
        ];
        for (kind, text, line, message) in cases {
            let e = std::io::Error::new(kind, text);
            assert_eq!(payload_error(&e, &vertex(5), Start { line }), message);
        }
    }
}

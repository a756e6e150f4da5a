//! A bound on the element nesting of XML text, checked before any parser sees it.
//!
//! The URDF reader underneath (`urdf-rs`: RustyXML, then `serde-xml-rs`) builds and
//! walks the element tree recursively, so a text nested a few thousand elements deep
//! (`<a><a><a>…`, about 60 KB) overflows the stack and kills the process (a SIGSEGV in
//! Python, "has overflowed its stack" in the CLI) instead of returning an error.
//! [`check_depth`] scans the text once, without recursion, and refuses a nesting deeper
//! than [`MAX_XML_DEPTH`] with a typed [`KinError::UrdfParse`], so the recursive parser
//! only ever sees shallow text. A real URDF nests 5–6 deep (`robot/link/visual/geometry/mesh`).
//!
//! The scan is conservative: it recognises comments (`<!-- … -->`), CDATA sections,
//! processing instructions (`<? … ?>`, taken to end at their first `>`) and declarations
//! (`<!DOCTYPE …>`) and skips them,
//! counts every other `<name` as one level deeper (unless its tag ends in `/>`), and every
//! `</` as one level up. A tag that never closes before the next `<` counts as open, so
//! malformed text can only look deeper than it is, never shallower; the parser then
//! reports what is wrong with it.

use crate::error::{KinError, Result};

/// The deepest element nesting a URDF may have: 256, some forty times what real URDFs
/// use (5–6), and shallow enough for the recursive parser on a 2 MiB thread stack (the
/// default of a spawned Rust thread and of rayon's workers).
pub const MAX_XML_DEPTH: usize = 256;

/// Checks that `text` nests its elements at most [`MAX_XML_DEPTH`] deep (module docs);
/// the error says where the limit was passed.
pub fn check_depth(text: &str) -> Result<()> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    // Index just past the first occurrence of `pat` at or after `from` (or the end).
    let skip_past = |from: usize, pat: &[u8]| -> usize {
        b[from.min(b.len())..].windows(pat.len()).position(|w| w == pat).map_or(b.len(), |p| from + p + pat.len())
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
            // Ends at the first `>`, not at `?>`: the parser underneath ends a malformed
            // instruction there (`<?xml …?<a><a>…` is a declaration, then elements), so
            // the scan must not hide what follows (the fuzzer found this).
            i = skip_past(i + 2, b">");
        } else if rest.starts_with(b"<!") {
            i = skip_past(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_past(i + 2, b">");
        } else {
            // A start tag: up to its `>` outside quotes; self-closing if `/` precedes it.
            let mut j = i + 1;
            let mut quote = None;
            let mut self_closing = false;
            while j < b.len() {
                let c = b[j];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) if c == b'<' => break,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'<' => break,
                    None if c == b'>' => {
                        self_closing = b[j - 1] == b'/';
                        j += 1;
                        break;
                    }
                    None => {}
                }
                j += 1;
            }
            if !self_closing {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    let line = 1 + b[..i].iter().filter(|&&c| c == b'\n').count();
                    return Err(KinError::UrdfParse(format!(
                        "elements nest more than {MAX_XML_DEPTH} deep (line {line}); a URDF nests 5-6 deep"
                    )));
                }
            }
            i = j;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(open: &str, close: &str, n: usize) -> String {
        format!("<robot name=\"r\"><link name=\"a\">{}{}</link></robot>", open.repeat(n), close.repeat(n))
    }

    #[test]
    fn real_nesting_passes_and_deep_nesting_fails() {
        check_depth(&nested("<foo>", "</foo>", MAX_XML_DEPTH - 2)).unwrap();
        let e = check_depth(&nested("<foo>", "</foo>", MAX_XML_DEPTH - 1)).unwrap_err();
        assert!(e.to_string().contains("nest more than 256"), "{e}");
        assert!(check_depth(&nested("<foo>", "</foo>", 12000)).is_err());
        // Siblings do not add up; self-closing tags do not nest.
        check_depth(&format!("<robot>{}</robot>", "<a><b/></a>".repeat(10000))).unwrap();
        check_depth(&format!("<robot>{}</robot>", "<a x='1'/>".repeat(10000))).unwrap();
    }

    /// The URDF reader refuses the 12000-deep text with a typed error, and at the limit
    /// itself it parses on a 2 MiB stack (a spawned thread's, rayon's), with room to spare:
    /// here on a quarter of that.
    #[test]
    fn the_urdf_reader_is_guarded_and_the_limit_fits_a_small_stack() {
        use crate::{Robot, UrdfOptions};
        let e = Robot::from_urdf_str(&nested("<foo>", "</foo>", 12000), &UrdfOptions::default()).unwrap_err();
        assert!(matches!(e, KinError::UrdfParse(ref m) if m.contains("nest more than")), "{e}");
        let at_limit = nested("<foo>", "</foo>", MAX_XML_DEPTH - 2);
        let parsed = std::thread::Builder::new()
            .stack_size(512 << 10)
            .spawn(move || Robot::from_urdf_str(&at_limit, &UrdfOptions::default()).map(|_| ()))
            .unwrap()
            .join()
            .expect("no stack overflow at the depth limit");
        // A single link without joints is no chain: a typed error, after a full parse.
        assert!(parsed.is_err());
    }

    #[test]
    fn markup_that_is_not_an_element_is_skipped() {
        use crate::{Robot, UrdfOptions};
        // Comments, CDATA, processing instructions and a doctype add no depth; comments
        // and CDATA hide what they hold.
        let deep = "<a>".repeat(1000);
        for wrap in [format!("<!--{deep}-->"), format!("<![CDATA[{deep}]]>"), "<?pi x='1' ?>".to_string()] {
            check_depth(&format!("<?xml version=\"1.0\"?><!DOCTYPE robot><robot>{wrap}</robot>")).unwrap();
        }
        // An instruction ends at its first `>` (as the parser ends a malformed one): the
        // fuzzer's `<?xml …?<a><a>…` must not hide its elements (a stack overflow before).
        let pi = format!("<?xml version='1.0'?{}{}><robot name='r'/>", "<a>".repeat(20000), "</a>".repeat(20000));
        assert!(check_depth(&pi).is_err());
        let e = Robot::from_urdf_str(&pi, &UrdfOptions::default()).unwrap_err();
        assert!(matches!(e, KinError::UrdfParse(ref m) if m.contains("nest more than")), "{e}");
        // A `>` or `/>` inside a quoted attribute value does not end (or close) the tag.
        let quoted = "<a v=\"x/>\" w='>'>".repeat(MAX_XML_DEPTH + 1);
        assert!(check_depth(&quoted).is_err());
        // A tag left open before the next `<` counts as open: malformed text never looks
        // shallower than the parser may see it.
        assert!(check_depth(&"<a <b>".repeat(MAX_XML_DEPTH)).is_err());
        // An unterminated comment or tag at the end is not a panic.
        for t in ["<!--", "<![CDATA[", "<?", "<!", "</", "<a", "<a '", "<"] {
            check_depth(t).unwrap();
        }
    }
}

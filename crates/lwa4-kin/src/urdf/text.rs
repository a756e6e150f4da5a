//! Checks and repairs of the URDF text before it is parsed.
//!
//! - **Xacro.** lwa4 does not expand xacro. A file with a `<xacro:…>` element or a
//!   `${…}` / `$(…)` substitution outside comments is refused with an error that says so
//!   and how to expand it (`xacro file.xacro > file.urdf`). Comments do not count (many
//!   expanded files keep commented-out xacro).
//! - **Empty `<texture/>`.** URDF's `<texture filename>` is optional in urdfdom (ROS,
//!   Pinocchio), but `urdf-rs` requires the filename; materials do not matter to lwa4, so
//!   an empty `<texture/>` (iCub, Romeo) is removed before parsing.

use std::borrow::Cow;

use crate::error::{KinError, Result};

/// The byte ranges of `xml` outside `<!-- … -->` comments.
fn outside_comments(xml: &str) -> Vec<(usize, &str)> {
    let mut out = vec![];
    let mut pos = 0;
    while let Some(start) = xml[pos..].find("<!--") {
        out.push((pos, &xml[pos..pos + start]));
        let body = pos + start + 4;
        match xml[body..].find("-->") {
            Some(end) => pos = body + end + 3,
            None => return out,
        }
    }
    out.push((pos, &xml[pos..]));
    out
}

/// Fails with [`KinError::UrdfParse`] naming the first xacro construct (and its line) when
/// `xml` is unexpanded xacro.
pub(super) fn check_not_xacro(xml: &str) -> Result<()> {
    for (offset, part) in outside_comments(xml) {
        let hit = ["<xacro:", "${", "$("].iter().filter_map(|m| part.find(m).map(|i| (i, *m))).min();
        if let Some((i, marker)) = hit {
            let at = offset + i;
            let line = xml[..at].matches('\n').count() + 1;
            let what = match marker {
                "<xacro:" => {
                    let tag: String = xml[at + 1..].chars().take_while(|c| !c.is_whitespace() && *c != '>').collect();
                    format!("a <{tag}> element")
                }
                _ => {
                    let expr: String = xml[at..].chars().take_while(|c| *c != '}' && *c != ')' && *c != '"').collect();
                    format!("the substitution '{expr}…'")
                }
            };
            return Err(KinError::UrdfParse(format!(
                "line {line} has {what}: this is a xacro file, which lwa4 does not expand; expand it first \
                 (`xacro file.xacro > file.urdf`) and load the URDF"
            )));
        }
    }
    Ok(())
}

/// `xml` without empty `<texture/>` elements (see the module docs).
pub(super) fn without_empty_textures(xml: &str) -> Cow<'_, str> {
    if !xml.contains("<texture") {
        return Cow::Borrowed(xml);
    }
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(i) = rest.find("<texture") {
        out.push_str(&rest[..i]);
        let after = &rest[i + "<texture".len()..];
        let trimmed = after.trim_start();
        let skipped = after.len() - trimmed.len();
        if let Some(tail) = trimmed.strip_prefix("/>") {
            rest = tail;
        } else if let Some(tail) = trimmed.strip_prefix('>').and_then(|t| t.trim_start().strip_prefix("</texture>")) {
            rest = tail;
        } else {
            out.push_str("<texture");
            out.push_str(&after[..skipped]);
            rest = trimmed;
        }
    }
    out.push_str(rest);
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xacro_is_named_and_comments_do_not_count() {
        let e = check_not_xacro("<robot>\n<link name=\"${prefix}base\"/></robot>").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("line 2") && m.contains("${prefix") && m.contains("xacro file.xacro > file.urdf"), "{m}");
        let e =
            check_not_xacro("<robot xmlns:xacro=\"x\">\n\n<xacro:include filename=\"a.xacro\"/></robot>").unwrap_err();
        assert!(e.to_string().contains("line 3 has a <xacro:include> element"), "{e}");
        assert!(check_not_xacro("<robot><!-- <xacro:macro> ${x} --><link name=\"a\"/></robot>").is_ok());
        assert!(check_not_xacro("<robot xmlns:xacro=\"http://wiki.ros.org/xacro\"><link name=\"a\"/></robot>").is_ok());
        let e = check_not_xacro("<robot><!-- c --><joint name=\"$(arg j)\"/></robot>").unwrap_err();
        assert!(e.to_string().contains("$(arg j"), "{e}");
    }

    #[test]
    fn empty_textures_are_removed_others_kept() {
        let x = "<material name=\"m\"><texture /><texture/><texture></texture></material>";
        assert_eq!(without_empty_textures(x), "<material name=\"m\"></material>");
        let y = "<material name=\"m\"><texture filename=\"a.png\"/></material>";
        assert_eq!(without_empty_textures(y), y);
        assert!(matches!(without_empty_textures("<robot/>"), Cow::Borrowed(_)));
    }
}

//! The font of every plot: DejaVu Sans from the `dejavu` crate, embedded in the binary and
//! registered with plotters' `ab_glyph` text renderer as the `sans-serif` family, so plots
//! draw the same on a machine without any system font.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::error::{Result, SimError};

/// Registers the embedded fonts once per process (later calls return the first outcome).
pub(crate) fn ensure_fonts() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        let regular = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let bold = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let oblique = plotters::style::register_font("sans-serif", FontStyle::Oblique, dejavu::sans::oblique());
        regular.is_ok() && bold.is_ok() && oblique.is_ok()
    });
    if ok { Ok(()) } else { Err(SimError::Font) }
}

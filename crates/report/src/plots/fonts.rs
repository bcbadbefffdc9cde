//! The embedded DejaVu Sans: registered once with plotters, and the font of every text.

use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The embedded font (DejaVu Sans, Bitstream Vera licence, see `fonts/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");
/// Family name under which the embedded font is registered, and which the SVGs reference.
pub const FONT_FAMILY: &str = "sans-serif";

pub(super) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
}

pub(super) fn font(size: f64, scale: u32) -> FontDesc<'static> {
    (FONT_FAMILY, size * f64::from(scale)).into_font()
}

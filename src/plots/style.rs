//! Fonts, colours and the error conversion shared by every figure.
//!
//! Text is drawn with DejaVu Sans compiled into the binary (the `dejavu` crate; Bitstream Vera
//! / DejaVu font licence, which allows embedding and redistribution), registered with plotters'
//! `ab_glyph` renderer, so PNGs get their text without system fonts or fontconfig.

use std::sync::OnceLock;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// The family name every text style uses; SVG viewers substitute their own sans-serif.
const FAMILY: &str = "sans-serif";

/// Registers the embedded font once per process. Must run before anything draws text.
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded DejaVu Sans font could not be loaded"))
    }
}

pub fn title_font() -> TextStyle<'static> {
    (FAMILY, 30).into_font().style(FontStyle::Bold).into()
}

pub fn axis_font() -> TextStyle<'static> {
    (FAMILY, 21).into_font().into()
}

pub fn tick_font() -> TextStyle<'static> {
    (FAMILY, 17).into_font().into()
}

pub fn legend_font() -> TextStyle<'static> {
    (FAMILY, 17).into_font().into()
}

pub fn small_font() -> TextStyle<'static> {
    (FAMILY, 14).into_font().into()
}

/// Distinct colours, readable on white and by most colour-blind readers (Okabe-Ito order).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(90, 90, 90),
];

/// The k-th colour of the palette, cycling.
pub fn color(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// A tick value without trailing zeros: `20`, `2.5`, `0.25`.
pub fn tick_label(v: &f64) -> String {
    let v = *v;
    if v.abs() < 1e-9 {
        return "0".into();
    }
    let text = format!("{v:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// plotters' drawing errors are generic over the backend; the caller only needs the text.
pub fn plot_error<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_drop_trailing_zeros() {
        assert_eq!(tick_label(&20.0), "20");
        assert_eq!(tick_label(&-150.0), "-150");
        assert_eq!(tick_label(&2.5), "2.5");
        assert_eq!(tick_label(&0.30000000000000004), "0.3");
        assert_eq!(tick_label(&-1e-12), "0");
    }

    #[test]
    fn the_embedded_font_draws_text_into_a_bitmap() {
        ensure_font().unwrap();
        let (w, h) = (200u32, 60u32);
        let mut pixels = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
            root.draw_text("Time [s]", &axis_font(), (10, 15)).unwrap();
            root.present().unwrap();
        }
        let dark = pixels
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 128))
            .count();
        // Eight glyphs at 21 px cover a few hundred pixels; an unknown font draws none.
        assert!(dark > 150, "only {dark} dark pixels: text was not rendered");
    }
}

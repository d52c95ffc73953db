//! Pictures of the results: an overlay of the holes on each view ([`overlay`], a
//! PNG per view for `detect --png`) and the irregularity plot of the paper's
//! figure 8 ([`plot`], SVG for `calibrate --plot`).
//!
//! Both take plain data ([`crate::outcome::ViewOutcome`], plot points) and return
//! bytes or text; writing them is the caller's business.
//!
//! # Colours
//!
//! The Okabe-Ito palette, which stays distinct under the common forms of colour
//! blindness:
//!
//! | what | colour | sRGB |
//! | --- | --- | --- |
//! | artifact | vermillion | `#D55E00` |
//! | opening | blue | `#0072B2` |
//! | unclassified | yellow | `#F0E442` |
//! | border | black, white halo | `#000000` |
//! | small region (noise, not a hole) | reddish purple, thin, pale fill | `#CC79A7`, `#EBC9DC` |
//!
//! Hole contours have a black halo so that they read on any shade of the surface;
//! the surface itself is grey, so no class colour can be mistaken for data.

pub mod canvas;
pub mod font;
pub mod overlay;
pub mod plot;

use crate::outcome::Class;

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// Artifact contours and marks (Okabe-Ito vermillion).
pub const ARTIFACT: Rgb = [213, 94, 0];
/// Opening contours and marks (Okabe-Ito blue).
pub const OPENING: Rgb = [0, 114, 178];
/// Unclassified contours and marks (Okabe-Ito yellow).
pub const UNCLASSIFIED: Rgb = [240, 228, 66];
/// Border loops (with a [`WHITE`] halo).
pub const BORDER: Rgb = [0, 0, 0];
/// Thin outline of a region left out as small (Okabe-Ito reddish purple).
pub const SMALL: Rgb = [204, 121, 167];
/// Fill of the no-data pixels inside a small region: [`SMALL`] at 40 % on white.
pub const SMALL_FILL: Rgb = [235, 201, 220];
/// Halo around hole contours, text.
pub const BLACK: Rgb = [0, 0, 0];
/// Background without data, halo around borders.
pub const WHITE: Rgb = [255, 255, 255];

/// The colour of a class.
pub fn class_colour(class: Class) -> Rgb {
    match class {
        Class::Artifact => ARTIFACT,
        Class::Opening => OPENING,
        Class::Unclassified => UNCLASSIFIED,
    }
}

/// `#RRGGBB` for SVG.
pub fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2])
}

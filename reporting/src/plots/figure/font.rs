//! The bundled DejaVu Sans (`assets/`): registered once with plotters for drawing, and
//! written beside or embedded into SVGs so that their text looks like the PNG's.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::plots::error::PlotError;

/// The family name the bundled font is registered under.
pub(super) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

pub(super) fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::output(
            "the bundled font assets/DejaVuSans.ttf cannot be read".to_string(),
        ))
    }
}

/// The family name the bundled font has inside an SVG.
const SVG_FONT_FAMILY: &str = "SimbenchDejaVuSans";

/// The file name of the font copy that SVGs may reference instead of embedding it.
pub const FONT_FILE: &str = "DejaVuSans.ttf";

/// Writes the bundled font into `dir` (once, for SVGs that reference it); returns its path.
pub fn write_font_file(dir: &Path) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join(FONT_FILE);
    std::fs::write(&path, FONT_BYTES)?;
    Ok(path)
}

/// `to` relative to the folder `from` (both made absolute first), with `/` separators.
pub fn relative_url(from: &Path, to: &Path) -> String {
    let absolute = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            std::env::current_dir()
                .map(|d| d.join(p))
                .unwrap_or_else(|_| p.to_path_buf())
        })
    };
    let (from, to) = (absolute(from), absolute(to));
    let a: Vec<_> = from.components().collect();
    let b: Vec<_> = to.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); a.len() - common];
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// An SVG viewer draws text with its own fonts; with the bundled font (`@font-face`) the
/// SVG's text looks like the PNG's on any machine. The font is embedded (base64, 1.1 MB)
/// unless `font_url` names a copy to reference (a report's one copy for all its SVGs).
pub(super) fn embed_font(path: &Path, font_url: Option<&str>) -> Result<(), PlotError> {
    static FACE: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    let referenced;
    let face = match font_url {
        Some(url) => {
            referenced = format!(
                "<defs><style>@font-face{{font-family:\"{SVG_FONT_FAMILY}\";src:url(\"{url}\")}}</style></defs>"
            );
            &referenced
        }
        None => FACE.get_or_init(|| {
            format!(
                "<defs><style>@font-face{{font-family:\"{SVG_FONT_FAMILY}\";src:url(data:font/ttf;base64,{})}}</style></defs>",
                crate::encoding::base64(FONT_BYTES)
            )
        }),
    };
    let fail = |e: &dyn std::fmt::Display| {
        PlotError::output(format!("{}: cannot embed the font: {e}", path.display()))
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(&e))?;
    let start = text.find("<svg").ok_or_else(|| fail(&"no <svg> element"))?;
    let end = start
        + text[start..]
            .find('>')
            .ok_or_else(|| fail(&"an unterminated <svg> tag"))?
        + 1;
    let body = text[end..].replace(
        &format!("font-family=\"{FONT}\""),
        &format!("font-family=\"{SVG_FONT_FAMILY}, {FONT}\""),
    );
    std::fs::write(path, format!("{}{face}{body}", &text[..end])).map_err(|e| fail(&e))
}

//! The self-contained HTML report (inline SVG plots, no scripts, no network).

use super::plot::{to_svg, Plot};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes a self-contained HTML report: a title, a table of (name, value) rows, and
/// the plots inline.
pub fn write_html(
    path: &Path,
    title: &str,
    table: &[(String, String)],
    plots: &[Plot],
) -> Result<()> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{t}</title><style>body{{font-family:sans-serif;max-width:760px;margin:2em auto}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 10px}}\
         figure{{margin:1em 0}}</style></head><body>\n<h1>{t}</h1>\n<table>\n",
        t = esc(title)
    );
    for (k, v) in table {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
    }
    h.push_str("</table>\n");
    for p in plots {
        let _ = write!(
            h,
            "<figure id=\"{}\"><figcaption>{}</figcaption>\n{}\n</figure>\n",
            esc(&p.stem),
            esc(&p.title),
            to_svg(p)?
        );
    }
    h.push_str("</body></html>\n");
    std::fs::write(path, h).with_context(|| format!("cannot write {}", path.display()))
}

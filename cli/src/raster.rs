//! PNG export of the report's plots: plotters' bitmap backend, scaled 2×, with text
//! rasterised here by `ab_glyph` from a TrueType font found at run time.
//!
//! plotters' own bitmap text needs a font feature (`ttf`: system libraries;
//! `ab_glyph`: a registered font for *every* backend, which would make the SVG reports
//! — and, through feature unification, the other crates' SVG plots — fail on a machine
//! without the font). This wrapper keeps the SVG path font-free.
//!
//! What it cannot do: pick a font by name or style (the first font found is used for
//! all text), shape complex scripts, or draw text rotated by other than 90° steps.

use ab_glyph::{Font, FontVec, PxScale, ScaleFont};
use anyhow::{bail, Context, Result};
use plotters::prelude::*;
use plotters_backend::{
    text_anchor::{HPos, VPos},
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontTransform,
};
use std::path::{Path, PathBuf};

/// Font files tried in order (after `$RFR_FONT`): the usual places of DejaVu Sans,
/// Liberation Sans and Noto Sans on Linux, then macOS and Windows system fonts.
pub const FONT_CANDIDATES: [&str; 9] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/Library/Fonts/Arial Unicode.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Loads the font for plot text: `$RFR_FONT` if set, else the first of
/// [`FONT_CANDIDATES`] that exists.
///
/// # Errors
/// No font found, or the file is not a TrueType/OpenType font.
pub fn load_font() -> Result<FontVec> {
    let path: PathBuf = match std::env::var_os("RFR_FONT") {
        Some(p) => p.into(),
        None => match FONT_CANDIDATES.iter().map(Path::new).find(|p| p.is_file()) {
            Some(p) => p.to_path_buf(),
            None => bail!(
                "--png needs a TrueType font for plot text and found none (install DejaVu \
                 or Liberation fonts, or set RFR_FONT=/path/to/font.ttf)"
            ),
        },
    };
    let bytes =
        std::fs::read(&path).with_context(|| format!("cannot read font {}", path.display()))?;
    FontVec::try_from_vec(bytes)
        .map_err(|_| anyhow::anyhow!("{} is not a usable TrueType font", path.display()))
}

/// Scale of the PNG over the SVG's pixel size.
pub const SCALE: i32 = 2;

/// A drawing backend with the logical size of the SVG plot, drawing into an RGB buffer
/// of [`SCALE`]× the size.
pub struct Scaled<'a> {
    inner: BitMapBackend<'a>,
    font: &'a FontVec,
    size: (u32, u32),
}

impl std::fmt::Debug for Scaled<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scaled").field("size", &self.size).finish()
    }
}

struct Wide<'s, S: BackendStyle>(&'s S);
impl<S: BackendStyle> BackendStyle for Wide<'_, S> {
    fn color(&self) -> BackendColor {
        self.0.color()
    }
    fn stroke_width(&self) -> u32 {
        self.0.stroke_width() * SCALE as u32
    }
}

struct Thin<'s, S: BackendStyle>(&'s S);
impl<S: BackendStyle> BackendStyle for Thin<'_, S> {
    fn color(&self) -> BackendColor {
        self.0.color()
    }
    fn stroke_width(&self) -> u32 {
        1
    }
}

fn up((x, y): BackendCoord) -> BackendCoord {
    (x * SCALE, y * SCALE)
}

type DErr = DrawingErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

impl<'a> Scaled<'a> {
    /// A backend of logical `size` drawing into `buf` (RGB, `SCALE² · w · h · 3` bytes).
    pub fn new(buf: &'a mut [u8], size: (u32, u32), font: &'a FontVec) -> Self {
        let s = SCALE as u32;
        Self {
            inner: BitMapBackend::with_buffer(buf, (size.0 * s, size.1 * s)),
            font,
            size,
        }
    }

    /// Advance width [px] and height of `text` at `px` pixels (unscaled).
    fn measure(&self, text: &str, px: f32) -> (f32, f32) {
        let f = self.font.as_scaled(PxScale::from(px));
        let mut w = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let g = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, g);
            }
            w += f.h_advance(g);
            prev = Some(g);
        }
        (w, f.ascent() - f.descent())
    }
}

impl DrawingBackend for Scaled<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }
    fn ensure_prepared(&mut self) -> Result<(), DErr> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DErr> {
        self.inner.present()
    }
    fn draw_pixel(&mut self, p: BackendCoord, c: BackendColor) -> Result<(), DErr> {
        let (x, y) = up(p);
        self.inner
            .draw_rect((x, y), (x + SCALE - 1, y + SCALE - 1), &c, true)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DErr> {
        self.inner.draw_line(up(a), up(b), &Wide(s))
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DErr> {
        self.inner.draw_rect(up(a), up(b), &Wide(s), fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> Result<(), DErr> {
        // plotters' wide polylines leave spikes at sharp joints; a wide line is drawn
        // instead as the 1-px line shifted over a w × w square of offsets.
        let w = (s.stroke_width() as i32 * SCALE).max(1);
        let pts: Vec<BackendCoord> = path.into_iter().map(up).collect();
        let thin = Thin(s);
        for dx in 0..w {
            for dy in 0..w {
                let (ox, oy) = (dx - w / 2, dy - w / 2);
                self.inner
                    .draw_path(pts.iter().map(|&(x, y)| (x + ox, y + oy)), &thin)?;
            }
        }
        Ok(())
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DErr> {
        self.inner
            .draw_circle(up(c), r * SCALE as u32, &Wide(s), fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        s: &S,
    ) -> Result<(), DErr> {
        self.inner.fill_polygon(vert.into_iter().map(up), &Wide(s))
    }
    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DErr> {
        let (w, h) = self.measure(text, style.size() as f32);
        Ok((w.ceil() as u32, h.ceil() as u32))
    }
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DErr> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let px = style.size() as f32 * SCALE as f32;
        let (w, h) = self.measure(text, px);
        let f = self.font.as_scaled(PxScale::from(px));
        // Text box origin relative to the anchor, in the text's own (unrotated) frame.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Right => -w,
            HPos::Center => -w / 2.0,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -h / 2.0,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let (ox, oy) = up(pos);
        let (bw, bh) = self.inner.get_size();
        let mut x = dx;
        let mut prev = None;
        let mut plots = Vec::new();
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                x += f.kern(p, id);
            }
            let g = id.with_scale_and_position(px, ab_glyph::point(x, dy + f.ascent()));
            x += f.h_advance(id);
            prev = Some(id);
            if let Some(o) = self.font.outline_glyph(g) {
                let b = o.px_bounds();
                o.draw(|gx, gy, cov| {
                    if cov > 0.05 {
                        let (tx, ty) = (b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                        let (rx, ry) = match &trans {
                            FontTransform::None => (tx, ty),
                            t => t.transform(tx, ty),
                        };
                        plots.push((ox + rx, oy + ry, cov));
                    }
                });
            }
        }
        for (x, y, cov) in plots {
            if x >= 0 && y >= 0 && (x as u32) < bw && (y as u32) < bh {
                self.inner.draw_pixel(
                    (x, y),
                    BackendColor {
                        alpha: color.alpha * f64::from(cov.min(1.0)),
                        rgb: color.rgb,
                    },
                )?;
            }
        }
        Ok(())
    }
}

/// Encodes an RGB buffer as PNG.
///
/// # Errors
/// I/O or encoder errors.
pub fn write_png(path: &Path, rgb: &[u8], (w, h): (u32, u32)) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc
        .write_header()
        .with_context(|| format!("cannot write {}", path.display()))?;
    wr.write_image_data(rgb)
        .with_context(|| format!("cannot write {}", path.display()))?;
    wr.finish()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

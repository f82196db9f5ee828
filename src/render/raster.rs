//! SVG → PNG (resvg) and SVG pages → PDF (svg2pdf, one page per SVG), with the embedded
//! DejaVu Sans as the only font (`assets/fonts/`, licence beside it): no system fonts are
//! read, so the pictures are the same on every machine and in the `FROM scratch` image.

use std::sync::{Arc, OnceLock};

use resvg::tiny_skia;
use resvg::usvg;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
pub static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Largest raster, pixels (width × height).
pub const MAX_PIXELS: u64 = 16_000_000;

/// Why a conversion failed (a bug in our SVG, or a size over the limit).
#[derive(Debug, Clone, PartialEq)]
pub struct RasterError(pub String);

impl std::fmt::Display for RasterError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The parsing options: the embedded font, `DejaVu Sans` for every family.
pub fn options() -> &'static usvg::Options<'static> {
    static OPT: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPT.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(DEJAVU_SANS.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        db.set_serif_family("DejaVu Sans");
        db.set_monospace_family("DejaVu Sans");
        usvg::Options {
            font_family: "DejaVu Sans".into(),
            fontdb: Arc::new(db),
            ..usvg::Options::default()
        }
    })
}

/// Parses an SVG of ours.
pub fn tree(svg: &str) -> Result<usvg::Tree, RasterError> {
    usvg::Tree::from_str(svg, options()).map_err(|e| RasterError(format!("SVG: {e}")))
}

/// A pixmap of the SVG at `scale` × its size, on white.
pub fn pixmap(svg: &str, scale: f32) -> Result<tiny_skia::Pixmap, RasterError> {
    let t = tree(svg)?;
    let size = t.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    if w as u64 * h as u64 > MAX_PIXELS {
        return Err(RasterError(format!("{w} × {h} pixels is over the limit")));
    }
    let mut pm = tiny_skia::Pixmap::new(w.max(1), h.max(1))
        .ok_or_else(|| RasterError("empty picture".into()))?;
    pm.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &t,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pm.as_mut(),
    );
    Ok(pm)
}

/// The SVG as PNG at `scale` × its size.
pub fn png(svg: &str, scale: f32) -> Result<Vec<u8>, RasterError> {
    pixmap(svg, scale)?
        .encode_png()
        .map_err(|e| RasterError(format!("PNG: {e}")))
}

/// RGB pixels (row-major, top row first) as PNG.
pub fn png_of_rgb(w: u32, h: u32, rgb: &[u8]) -> Result<Vec<u8>, RasterError> {
    let mut pm = tiny_skia::Pixmap::new(w, h).ok_or_else(|| RasterError("empty picture".into()))?;
    for (px, c) in pm.pixels_mut().iter_mut().zip(rgb.chunks_exact(3)) {
        *px = tiny_skia::PremultipliedColorU8::from_rgba(c[0], c[1], c[2], 255)
            .unwrap_or(tiny_skia::PremultipliedColorU8::TRANSPARENT);
    }
    pm.encode_png()
        .map_err(|e| RasterError(format!("PNG: {e}")))
}

/// A PDF with one page per SVG, each page the SVG's size (user unit = 1 px = 0.75 pt).
pub fn pdf(pages: &[String]) -> Result<Vec<u8>, RasterError> {
    use pdf_writer::{Pdf, Rect, Ref};
    let mut pdf = Pdf::new();
    let mut next = 1i32;
    let mut alloc = || {
        let r = Ref::new(next);
        next += 1;
        r
    };
    let catalog = alloc();
    let tree_id = alloc();
    let mut page_ids = Vec::new();
    let mut bodies = Vec::new();
    for svg in pages {
        let t = tree(svg)?;
        let (chunk, xref) = svg2pdf::to_chunk(&t, svg2pdf::ConversionOptions::default())
            .map_err(|e| RasterError(format!("PDF: {e}")))?;
        let mut map = std::collections::HashMap::new();
        let chunk = chunk.renumber(|old| *map.entry(old).or_insert_with(&mut alloc));
        let xref = map.get(&xref).copied().unwrap_or(xref);
        let (w, h) = (t.size().width() * 0.75, t.size().height() * 0.75);
        let page = alloc();
        let content = alloc();
        page_ids.push(page);
        bodies.push((chunk, xref, page, content, w, h));
    }
    pdf.catalog(catalog).pages(tree_id);
    pdf.pages(tree_id)
        .count(page_ids.len() as i32)
        .kids(page_ids.iter().copied());
    for (chunk, xref, page, content, w, h) in bodies {
        let name = pdf_writer::Name(b"S");
        let mut p = pdf.page(page);
        p.media_box(Rect::new(0.0, 0.0, w, h));
        p.parent(tree_id);
        p.contents(content);
        p.resources().x_objects().pair(name, xref);
        drop(p);
        let mut c = pdf_writer::Content::new();
        c.transform([w, 0.0, 0.0, h, 0.0, 0.0]);
        c.x_object(name);
        pdf.stream(content, &c.finish());
        pdf.extend(&chunk);
    }
    Ok(pdf.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_with_the_embedded_font() {
        let svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"60\" height=\"20\">\
                   <text x=\"2\" y=\"15\" font-family=\"DejaVu Sans\" font-size=\"14\">Lav</text></svg>";
        let pm = pixmap(svg, 1.0).unwrap();
        let dark = pm.pixels().iter().filter(|p| p.red() < 128).count();
        assert!(dark > 20, "text drew {dark} dark pixels");
        let png = png(svg, 2.0).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn a_two_page_pdf() {
        let p = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"100\" height=\"50\">\
                 <text x=\"5\" y=\"30\">Uo</text></svg>"
            .to_string();
        let pdf = pdf(&[p.clone(), p]).unwrap();
        assert!(pdf.starts_with(b"%PDF"));
        let s = String::from_utf8_lossy(&pdf);
        assert!(s.contains("/Count 2"), "two pages");
    }
}

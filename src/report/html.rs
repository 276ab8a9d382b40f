//! A self-contained HTML page: images embedded as base64 PNG data URIs, no external files.

use crate::image_io::{self, Image};
use base64::Engine;

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// PNG bytes of a linear image, sRGB-encoded for display (alpha dropped: composited images).
pub fn png_bytes(img: &Image) -> Vec<u8> {
    let mut buf = image::RgbImage::new(img.width, img.height);
    for (d, s) in buf.pixels_mut().zip(&img.pixels) {
        let e = |v: f64| image_io::encode(v, crate::scene::Encoding::Srgb);
        d.0 = [e(s[0]), e(s[1]), e(s[2])];
    }
    let mut out = std::io::Cursor::new(Vec::new());
    // Encoding an in-memory RGB buffer cannot fail.
    let _ = buf.write_to(&mut out, image::ImageFormat::Png);
    out.into_inner()
}

/// An <img> with the PNG embedded; `pixelated` keeps small images crisp when scaled up.
pub fn img(image: &Image, caption: &str, scale: u32) -> String {
    let b64 = base64::engine::general_purpose::STANDARD.encode(png_bytes(image));
    img_data(&b64, caption, image.width * scale)
}

/// An <img> for PNG bytes already encoded (e.g. a heat map or a plot).
pub fn img_png(png: &[u8], caption: &str, width: u32) -> String {
    img_data(
        &base64::engine::general_purpose::STANDARD.encode(png),
        caption,
        width,
    )
}

fn img_data(b64: &str, caption: &str, width: u32) -> String {
    format!(
        "<figure><img src=\"data:image/png;base64,{b64}\" width=\"{width}\" style=\"image-rendering:pixelated\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
        c = escape(caption)
    )
}

/// A table from a header row and body rows (cells are HTML).
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table><tr>");
    for h in headers {
        s += &format!("<th>{}</th>", escape(h));
    }
    s += "</tr>\n";
    for r in rows {
        s += "<tr>";
        for c in r {
            s += &format!("<td>{c}</td>");
        }
        s += "</tr>\n";
    }
    s + "</table>"
}

/// The whole page.
pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title><style>\
         body{{font-family:system-ui,sans-serif;margin:24px;max-width:1500px}}\
         table{{border-collapse:collapse;margin:8px 0}} td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px}}\
         .pass{{color:#070}} .fail{{color:#b00;font-weight:bold}} tr.fail td{{background:#fee}}\
         figure{{display:inline-block;margin:4px 8px;text-align:center;vertical-align:top}} figcaption{{font-size:12px}}\
         .scene{{border-top:1px solid #ddd;margin-top:16px}}</style></head><body><h1>{t}</h1>\n{body}\n</body></html>\n",
        t = escape(title)
    )
}

//! Reading what an external renderer wrote: PNG (8 or 16 bits), EXR and PFM, recognised by their
//! first bytes whatever the file is called, and never trusted. The declared size is read from
//! the header and compared with the scene's before any pixel is decoded, and the file's length
//! is bounded, so a header that lies about its size costs nothing.

use super::judge::Storage;
use crate::image_io::{self, Image};
use crate::scene::{Encoding, MAX_IMAGE_PIXELS};
use std::io::Read;
use std::path::Path;

/// The largest output file read, bytes: an RGBA f32 image of the largest accepted pixel count is
/// 1 GiB; a renderer's output for a generated scene (at most 256 x 256) is far below 64 MiB.
pub const MAX_OUTPUT_BYTES: u64 = 64 << 20;

/// Why a renderer's output could not be judged as an image.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OutputProblem {
    /// No file at the output path.
    Missing,
    /// Not a PNG, EXR or PFM, or one that does not decode.
    Unreadable { message: String },
    /// A readable image of another size than the scene's camera.
    WrongSize { width: u64, height: u64 },
    /// A NaN or infinite sample (EXR or PFM).
    NonFinite {
        x: u32,
        y: u32,
        channel: usize,
        value: String,
    },
}

impl OutputProblem {
    pub fn describe(&self, want: (u32, u32)) -> String {
        match self {
            OutputProblem::Missing => "the renderer wrote no output file".into(),
            OutputProblem::Unreadable { message } => {
                format!("the output is not an image: {message}")
            }
            OutputProblem::WrongSize { width, height } => format!(
                "the output is {width} x {height} pixels; the scene's camera is {} x {}",
                want.0, want.1
            ),
            OutputProblem::NonFinite {
                x,
                y,
                channel,
                value,
            } => format!(
                "the output holds a non-finite value ({value}) at pixel ({x}, {y}), channel {}",
                ["R", "G", "B", "A"][*channel]
            ),
        }
    }
}

fn unreadable(m: impl Into<String>) -> OutputProblem {
    OutputProblem::Unreadable { message: m.into() }
}

/// Reads `path` as an image of `want` = (width, height) pixels, decoding PNG codes with
/// `encoding`.
pub fn read(
    path: &Path,
    want: (u32, u32),
    encoding: Encoding,
) -> Result<(Image, Storage), OutputProblem> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(_) => return Err(OutputProblem::Missing),
    };
    if !meta.is_file() {
        return Err(unreadable("the output path is not a regular file"));
    }
    if meta.len() > MAX_OUTPUT_BYTES {
        return Err(unreadable(format!(
            "{} bytes, more than the {MAX_OUTPUT_BYTES} read",
            meta.len()
        )));
    }
    let mut head = [0u8; 32];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .map_err(|e| unreadable(e.to_string()))?;
    let head = &head[..n];
    let check_size = |w: u64, h: u64| {
        if (w, h) != (want.0 as u64, want.1 as u64) {
            Err(OutputProblem::WrongSize {
                width: w,
                height: h,
            })
        } else {
            Ok(())
        }
    };
    if head.starts_with(b"\x89PNG\r\n\x1a\n") {
        // IHDR: length (4), "IHDR" (4), width (4, big-endian), height (4), bit depth (1).
        if head.len() < 25 || &head[12..16] != b"IHDR" {
            return Err(unreadable("a PNG signature without an IHDR chunk"));
        }
        let be =
            |i: usize| u32::from_be_bytes([head[i], head[i + 1], head[i + 2], head[i + 3]]) as u64;
        check_size(be(16), be(20))?;
        let storage = if head[24] == 16 {
            Storage::Png16
        } else {
            Storage::Png8
        };
        let img = image_io::read_png(path, encoding).map_err(|e| unreadable(e.to_string()))?;
        return Ok((img, storage));
    }
    if head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        let meta = exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| unreadable(e.to_string()))?;
        let Some(h) = meta.headers.first() else {
            return Err(unreadable("an EXR without a header"));
        };
        check_size(h.layer_size.width() as u64, h.layer_size.height() as u64)?;
        let (img, bad, half) =
            image_io::read_exr_samples(path).map_err(|e| unreadable(e.to_string()))?;
        if let Some((x, y, channel, v)) = bad {
            return Err(OutputProblem::NonFinite {
                x,
                y,
                channel,
                value: v.to_string(),
            });
        }
        return Ok((img, if half { Storage::Half } else { Storage::Float }));
    }
    if head.starts_with(b"PF") || head.starts_with(b"Pf") {
        let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
        let img = read_pfm(&bytes, want)?;
        return Ok((img, Storage::Float));
    }
    Err(unreadable(
        "not a PNG, EXR or PFM file (unknown first bytes)",
    ))
}

/// Parses a PFM: `PF` (RGB) or `Pf` (grey), width and height, a scale whose sign gives the byte
/// order (negative: little-endian), then rows of f32 from the bottom row up.
pub fn read_pfm(bytes: &[u8], want: (u32, u32)) -> Result<Image, OutputProblem> {
    // The three header tokens, each ended by one white-space character.
    let mut tokens = Vec::new();
    let mut i = 0;
    while tokens.len() < 4 && i < bytes.len().min(256) {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        tokens.push(String::from_utf8_lossy(&bytes[start..i]).into_owned());
        i += 1; // the single white-space character after the token
    }
    if tokens.len() < 4 {
        return Err(unreadable(
            "a PFM header needs a type, a width, a height and a scale",
        ));
    }
    let channels = match tokens[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        t => return Err(unreadable(format!("PFM type \"{t}\" (expected PF or Pf)"))),
    };
    let (w, h): (u64, u64) = match (tokens[1].parse(), tokens[2].parse()) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(unreadable("PFM width and height must be whole numbers")),
    };
    let scale: f64 = tokens[3]
        .parse()
        .ok()
        .filter(|s: &f64| s.is_finite() && *s != 0.0)
        .ok_or_else(|| unreadable("PFM scale must be a non-zero number"))?;
    if (w, h) != (want.0 as u64, want.1 as u64) {
        return Err(OutputProblem::WrongSize {
            width: w,
            height: h,
        });
    }
    if w * h > MAX_IMAGE_PIXELS {
        return Err(unreadable("PFM larger than the accepted pixel count"));
    }
    let need = (w * h * channels * 4) as usize;
    let data = &bytes[i.min(bytes.len())..];
    if data.len() < need {
        return Err(unreadable(format!(
            "PFM data is {} bytes, {need} expected for {w} x {h}",
            data.len()
        )));
    }
    let little = scale < 0.0;
    let mut img = Image::new(w as u32, h as u32, [0.0, 0.0, 0.0, 1.0]);
    for row in 0..h as usize {
        // PFM rows run bottom to top.
        let y = h as usize - 1 - row;
        for x in 0..w as usize {
            let mut p = [0.0; 4];
            p[3] = 1.0;
            for (c, slot) in p.iter_mut().take(channels as usize).enumerate() {
                let o = ((row * w as usize + x) * channels as usize + c) * 4;
                let b = [data[o], data[o + 1], data[o + 2], data[o + 3]];
                let v = if little {
                    f32::from_le_bytes(b)
                } else {
                    f32::from_be_bytes(b)
                } as f64;
                if !v.is_finite() {
                    return Err(OutputProblem::NonFinite {
                        x: x as u32,
                        y: y as u32,
                        channel: c,
                        value: v.to_string(),
                    });
                }
                *slot = v;
            }
            if channels == 1 {
                p[1] = p[0];
                p[2] = p[0];
            }
            img.pixels[y * w as usize + x] = p;
        }
    }
    Ok(img)
}

/// Writes `img` as a little-endian RGB PFM (the format's rows bottom to top).
pub fn pfm_bytes(img: &Image) -> Vec<u8> {
    let mut out = format!("PF\n{} {}\n-1.0\n", img.width, img.height).into_bytes();
    for y in (0..img.height).rev() {
        for x in 0..img.width {
            let p = img.get(x, y);
            for v in &p[..3] {
                out.extend_from_slice(&(*v as f32).to_le_bytes());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_round_trips_and_rows_run_bottom_up() {
        let mut img = Image::new(3, 2, [0.0, 0.0, 0.0, 1.0]);
        img.set(0, 0, [0.25, 0.5, 1.5, 1.0]);
        img.set(2, 1, [-1.0, 2.0, 0.125, 1.0]);
        let bytes = pfm_bytes(&img);
        // The first data row is the image's bottom row (y = 1): pixel (0, 1) then (1, 1), (2, 1).
        let first = 12; // "PF\n3 2\n-1.0\n"
        assert_eq!(&bytes[..first], b"PF\n3 2\n-1.0\n");
        let v = f32::from_le_bytes(bytes[first + 24..first + 28].try_into().unwrap());
        assert_eq!(v, -1.0);
        assert_eq!(read_pfm(&bytes, (3, 2)).unwrap(), img);
    }

    #[test]
    fn pfm_problems_are_named() {
        let img = Image::new(2, 2, [0.5, 0.5, 0.5, 1.0]);
        let bytes = pfm_bytes(&img);
        assert!(matches!(
            read_pfm(&bytes, (3, 2)),
            Err(OutputProblem::WrongSize {
                width: 2,
                height: 2
            })
        ));
        assert!(matches!(
            read_pfm(&bytes[..20], (2, 2)),
            Err(OutputProblem::Unreadable { .. })
        ));
        let mut nan = bytes.clone();
        let o = nan.len() - 4;
        nan[o..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            read_pfm(&nan, (2, 2)),
            Err(OutputProblem::NonFinite { channel: 2, .. })
        ));
        // A header that declares a huge image is refused before anything is allocated.
        let lie = b"PF\n200001 200001\n-1.0\n";
        assert!(matches!(
            read_pfm(lie, (200001, 200001)),
            Err(OutputProblem::Unreadable { .. })
        ));
    }
}

//! PNG and EXR reading and writing (SPEC section 7).
//!
//! In memory an image is linear RGB plus coverage alpha in f64, so that the oracle's results are
//! never narrowed before they are compared. EXR files hold f32 linear RGBA. PNG files hold 8-bit
//! codes: `linear` writes round(255 v), `srgb` applies the IEC 61966-2-1 curve first; reading undoes
//! the same encoding. 16-bit, grey and grey+alpha PNGs are accepted on input.
//!
//! Writing is atomic: the image goes to a temporary file beside the target, which is renamed over
//! it only when complete, so a failed write never leaves part of a file.

use crate::scene::{Encoding, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};
use std::path::{Path, PathBuf};

/// A linear RGBA image, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// Row-major, `width * height` pixels of [r, g, b, a].
    pub pixels: Vec<[f64; 4]>,
}

impl Image {
    /// An image filled with `fill`.
    pub fn new(width: u32, height: u32, fill: [f64; 4]) -> Self {
        Image {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    pub fn get(&self, x: u32, y: u32) -> [f64; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    pub fn set(&mut self, x: u32, y: u32, v: [f64; 4]) {
        let w = self.width as usize;
        self.pixels[y as usize * w + x as usize] = v;
    }

    /// The same image upside down (row 0 becomes the last row).
    pub fn flipped_y(&self) -> Image {
        let w = self.width as usize;
        let pixels = self.pixels.chunks(w).rev().flatten().copied().collect();
        Image {
            width: self.width,
            height: self.height,
            pixels,
        }
    }

    /// Every value rounded through the 8-bit PNG encoding and back: what a PNG of this image
    /// would read back as.
    pub fn quantized(&self, encoding: Encoding) -> Image {
        let q = |v: f64| decode(encode(v, encoding), encoding);
        let pixels = self
            .pixels
            .iter()
            .map(|p| [q(p[0]), q(p[1]), q(p[2]), q(p[3])])
            .collect();
        Image {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// A linear RGBA image in f32, row 0 at the top: what the fast f32 rasterizer computes, at half
/// the memory of an [`Image`] (`fast::render_into_f32`). [`ImageF32::to_image`] widens it
/// exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageF32 {
    pub width: u32,
    pub height: u32,
    /// Row-major, `width * height` pixels of [r, g, b, a].
    pub pixels: Vec<[f32; 4]>,
}

impl ImageF32 {
    /// An image filled with `fill`.
    pub fn new(width: u32, height: u32, fill: [f32; 4]) -> Self {
        ImageF32 {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The same values in an f64 [`Image`] (every f32 is exactly an f64).
    pub fn to_image(&self) -> Image {
        Image {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(|p| p.map(f64::from)).collect(),
        }
    }
}

/// A linear RGBA image in 8-bit codes, row 0 at the top: the pixels of a PNG written with the
/// `linear` encoding (SPEC section 7: round(255 v) of each channel clamped to [0, 1], alpha
/// likewise), which the fast rasterizer can render straight into (`fast::render_into_u8`): a
/// quarter of the bytes of an [`ImageF32`], like an 8-bit colour read-back from a GPU.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageU8 {
    pub width: u32,
    pub height: u32,
    /// Row-major, `width * height` pixels of [r, g, b, a].
    pub pixels: Vec<[u8; 4]>,
}

impl ImageU8 {
    /// An image filled with `fill`.
    pub fn new(width: u32, height: u32, fill: [u8; 4]) -> Self {
        ImageU8 {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The codes that a PNG of `img` written with the `linear` encoding holds ([`write`]).
    pub fn from_image(img: &Image) -> ImageU8 {
        ImageU8 {
            width: img.width,
            height: img.height,
            pixels: img
                .pixels
                .iter()
                .map(|&p| png_pixel(p, Encoding::Linear))
                .collect(),
        }
    }
}

/// One pixel as a PNG stores it: the colour channels encoded ([`encode`]), the alpha (coverage,
/// never encoded) as round(255 a) of a clamped to [0, 1].
pub fn png_pixel(p: [f64; 4], encoding: Encoding) -> [u8; 4] {
    [
        encode(p[0], encoding),
        encode(p[1], encoding),
        encode(p[2], encoding),
        encode(p[3], Encoding::Linear),
    ]
}

/// What can go wrong reading or writing an image; always names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    // The I/O error is part of the message, not a `source`, so `{:#}` does not print it twice.
    #[error("{path}: cannot read: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: not a valid {format} file: {message}")]
    Decode {
        path: PathBuf,
        format: &'static str,
        message: String,
    },
    #[error("{path}: {message}")]
    Content { path: PathBuf, message: String },
    #[error("{path}: unknown image extension (expected .png or .exr)")]
    Extension { path: PathBuf },
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
}

/// The image format a path names, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Exr,
}

impl Format {
    pub fn of(path: &Path) -> Result<Format, ImageError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(ImageError::Extension {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1), linear -> encoded, on [0, 1].
pub fn srgb_encode(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse sRGB transfer function, encoded -> linear, on [0, 1].
pub fn srgb_decode(v: f64) -> f64 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear value to its 8-bit code: clamp to [0, 1], encode, round(255 v).
pub fn encode(v: f64, encoding: Encoding) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let e = match encoding {
        Encoding::Linear => v,
        Encoding::Srgb => srgb_encode(v),
    };
    (255.0 * e).round() as u8
}

/// An 8-bit code (or a 16-bit one scaled to [0, 1]) back to linear.
pub fn decode_unit(e: f64, encoding: Encoding) -> f64 {
    match encoding {
        Encoding::Linear => e,
        Encoding::Srgb => srgb_decode(e),
    }
}

pub fn decode(code: u8, encoding: Encoding) -> f64 {
    decode_unit(code as f64 / 255.0, encoding)
}

/// Reads a PNG (decoded with `encoding`; alpha is never encoded) or an EXR (linear; `encoding`
/// ignored). Missing alpha reads as 1. NaN or infinite EXR samples are an error.
pub fn read(path: &Path, encoding: Encoding) -> Result<Image, ImageError> {
    match Format::of(path)? {
        Format::Png => read_png(path, encoding),
        Format::Exr => read_exr(path),
    }
}

/// Reads a PNG whatever its name (decoded with `encoding`; alpha is never encoded).
pub fn read_png(path: &Path, encoding: Encoding) -> Result<Image, ImageError> {
    let bytes = std::fs::read(path).map_err(|error| ImageError::Read {
        path: path.into(),
        error,
    })?;
    let img =
        image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|e| {
            ImageError::Decode {
                path: path.into(),
                format: "PNG",
                message: e.to_string(),
            }
        })?;
    let rgba = img.to_rgba16();
    let (width, height) = rgba.dimensions();
    let pixels = rgba
        .pixels()
        .map(|p| {
            let c = |k: usize| decode_unit(p.0[k] as f64 / 65535.0, encoding);
            [c(0), c(1), c(2), p.0[3] as f64 / 65535.0]
        })
        .collect();
    Ok(Image {
        width,
        height,
        pixels,
    })
}

fn read_exr(path: &Path) -> Result<Image, ImageError> {
    let (img, bad, _) = read_exr_samples(path)?;
    match bad {
        None => Ok(img),
        Some((x, y, k, v)) => Err(ImageError::Content {
            path: path.into(),
            message: format!(
                "non-finite sample {v} at pixel ({x}, {y}), channel {}",
                ["R", "G", "B", "A"][k]
            ),
        }),
    }
}

/// A non-finite sample: pixel x, y, channel (0-3: R, G, B, A) and its value.
pub type NonFinite = (u32, u32, usize, f64);

/// An EXR's pixels, the first non-finite sample (x, y, channel, value) if any (those samples read
/// as 0), and whether its colour channels are half floats. The header's data window is checked
/// against [`MAX_IMAGE_SIDE`] and [`MAX_IMAGE_PIXELS`] before any pixel is allocated, so a file
/// whose header declares a huge image is refused with an error, not an allocation failure.
pub fn read_exr_samples(path: &Path) -> Result<(Image, Option<NonFinite>, bool), ImageError> {
    use exr::prelude::read_first_flat_layer_from_file;
    if let Err(error) = std::fs::metadata(path) {
        return Err(ImageError::Read {
            path: path.into(),
            error,
        });
    }
    let decode = |e: exr::error::Error| ImageError::Decode {
        path: path.into(),
        format: "EXR",
        message: e.to_string(),
    };
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(decode)?;
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.width(), h.layer_size.height());
        if w > MAX_IMAGE_SIDE as usize
            || hh > MAX_IMAGE_SIDE as usize
            || (w as u64) * (hh as u64) > MAX_IMAGE_PIXELS
        {
            return Err(ImageError::Content {
                path: path.into(),
                message: format!(
                    "the header declares a {w} x {hh} image, larger than the {MAX_IMAGE_SIDE} px \
                     side and {MAX_IMAGE_PIXELS} pixels accepted"
                ),
            });
        }
    }
    let image = read_first_flat_layer_from_file(path).map_err(decode)?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let channels = &layer.channel_data.list;
    let find = |name: &str| channels.iter().position(|c| c.name.to_string() == name);
    let sample =
        |c: usize, i: usize| channels[c].sample_data.value_by_flat_index(i).to_f32() as f64;
    // RGB(A); else a single channel (Y, Z, depth...) replicated to grey.
    let rgb = match (find("R"), find("G"), find("B")) {
        (Some(r), Some(g), Some(b)) => [r, g, b],
        _ if !channels.is_empty() => {
            let c = find("Y").unwrap_or(0);
            [c, c, c]
        }
        _ => {
            return Err(ImageError::Content {
                path: path.into(),
                message: "EXR has no channels".into(),
            });
        }
    };
    let half = matches!(
        channels[rgb[0]].sample_data,
        exr::image::FlatSamples::F16(_)
    );
    let alpha = find("A");
    let mut bad = None;
    let mut pixels = Vec::with_capacity(w * h);
    for i in 0..w * h {
        let mut p = [
            sample(rgb[0], i),
            sample(rgb[1], i),
            sample(rgb[2], i),
            alpha.map_or(1.0, |a| sample(a, i)),
        ];
        for (k, v) in p.iter_mut().enumerate() {
            if !v.is_finite() {
                bad.get_or_insert(((i % w) as u32, (i / w) as u32, k, *v));
                *v = 0.0;
            }
        }
        pixels.push(p);
    }
    let img = Image {
        width: w as u32,
        height: h as u32,
        pixels,
    };
    Ok((img, bad, half))
}

/// Writes `img` atomically as PNG (8-bit RGBA with `encoding`) or EXR (f32 linear RGBA), by
/// extension. Non-finite values are an error, not a file.
pub fn write(path: &Path, img: &Image, encoding: Encoding) -> Result<(), ImageError> {
    write_pixels(path, Pixels::F64(img), encoding)
}

/// [`write`] of an f32 image ([`ImageF32`], as the fast renderer renders into): the same file as
/// [`write`] of [`ImageF32::to_image`], without the f64 copy. An EXR holds these f32 values.
pub fn write_f32(path: &Path, img: &ImageF32, encoding: Encoding) -> Result<(), ImageError> {
    write_pixels(path, Pixels::F32(img), encoding)
}

/// Writes an 8-bit image ([`ImageU8`]: the codes of a PNG with the `linear` encoding) atomically
/// as that PNG: the same file as [`write`] of the f64 image whose codes they are. Only a `.png`
/// path: an EXR written from 8-bit codes would hold less than the image it claims to be.
pub fn write_u8(path: &Path, img: &ImageU8) -> Result<(), ImageError> {
    write_pixels(path, Pixels::U8(img), Encoding::Linear)
}

/// The pixels [`write_pixels`] writes.
#[derive(Clone, Copy)]
enum Pixels<'a> {
    F64(&'a Image),
    F32(&'a ImageF32),
    /// Only ever written as a PNG with the `linear` encoding (what the codes are).
    U8(&'a ImageU8),
}

impl Pixels<'_> {
    fn size(self) -> (u32, u32) {
        match self {
            Pixels::F64(i) => (i.width, i.height),
            Pixels::F32(i) => (i.width, i.height),
            Pixels::U8(i) => (i.width, i.height),
        }
    }

    /// The index of the first pixel with a non-finite value, or for an EXR (which holds f32)
    /// with an f64 value that is not finite as the f32 nearest it: beyond f32's range (3.4e38)
    /// it would go into the file as an infinity, which no reader of ours accepts.
    fn first_non_finite(self, format: Format) -> Option<usize> {
        match self {
            Pixels::F64(i) if format == Format::Exr => i
                .pixels
                .iter()
                .position(|p| p.iter().any(|&v| !(v as f32).is_finite())),
            Pixels::F64(i) => i
                .pixels
                .iter()
                .position(|p| p.iter().any(|v| !v.is_finite())),
            Pixels::F32(i) => i
                .pixels
                .iter()
                .position(|p| p.iter().any(|v| !v.is_finite())),
            Pixels::U8(_) => None,
        }
    }
}

/// The one writer behind [`write`], [`write_f32`] and [`write_u8`]: each pixel's PNG codes are
/// [`png_pixel`] of its value (an f32 widened exactly to f64 first, 8-bit codes as they are), its
/// EXR values the f32 nearest it, so each form of one image gives the same file.
fn write_pixels(path: &Path, px: Pixels, encoding: Encoding) -> Result<(), ImageError> {
    let format = Format::of(path)?;
    if matches!(px, Pixels::U8(_)) && format != Format::Png {
        return Err(ImageError::Write {
            path: path.into(),
            message: "an 8-bit image is written as PNG only".into(),
        });
    }
    let (width, height) = px.size();
    if let Some(i) = px.first_non_finite(format) {
        let w = width as usize;
        let (x, y) = (i % w, i / w);
        let finite = match px {
            Pixels::F64(img) => img.pixels[i].iter().all(|v| v.is_finite()),
            _ => false,
        };
        let message = if finite {
            format!(
                "refusing to write a value beyond f32's range (3.4e38) at pixel ({x}, {y}): an \
                 EXR holds f32; write a PNG, or scale the scene's intensities down"
            )
        } else {
            format!("refusing to write a non-finite value at pixel ({x}, {y})")
        };
        return Err(ImageError::Write {
            path: path.into(),
            message,
        });
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let werr = |message: String| ImageError::Write {
        path: path.into(),
        message,
    };
    let suffix = match format {
        Format::Png => ".png",
        Format::Exr => ".exr",
    };
    let tmp = tempfile::Builder::new()
        .prefix(".phong-oracle-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(|e| werr(format!("cannot create a file in {}: {e}", dir.display())))?;
    match format {
        Format::Png => {
            let mut buf = image::RgbaImage::new(width, height);
            let dst = buf.pixels_mut();
            match px {
                Pixels::F64(i) => {
                    for (d, s) in dst.zip(&i.pixels) {
                        d.0 = png_pixel(*s, encoding);
                    }
                }
                Pixels::F32(i) => {
                    for (d, s) in dst.zip(&i.pixels) {
                        d.0 = png_pixel(s.map(f64::from), encoding);
                    }
                }
                Pixels::U8(i) => {
                    debug_assert_eq!(encoding, Encoding::Linear);
                    for (d, s) in dst.zip(&i.pixels) {
                        d.0 = *s;
                    }
                }
            }
            buf.save_with_format(tmp.path(), image::ImageFormat::Png)
                .map_err(|e| werr(e.to_string()))?;
        }
        Format::Exr => {
            use exr::prelude::*;
            let w = width as usize;
            let at = |i: usize| -> [f32; 4] {
                match px {
                    Pixels::F64(img) => img.pixels[i].map(|v| v as f32),
                    Pixels::F32(img) => img.pixels[i],
                    Pixels::U8(_) => unreachable!("refused above: 8-bit codes go to a PNG"),
                }
            };
            let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
                let p = at(y * w + x);
                (p[0], p[1], p[2], p[3])
            });
            // The crate's default encoding (RLE, 64 x 64 tiles) with the tiles written in
            // increasing order: by default they go out in whichever order the compressing
            // threads finish, so the same image gave different bytes from run to run (the
            // offset table and the tiles reordered), which defeats comparing outputs by hash.
            let encoding = Encoding {
                line_order: LineOrder::Increasing,
                ..Encoding::FAST_LOSSLESS
            };
            Image::from_encoded_channels((w, height as usize), encoding, channels)
                .write()
                .to_file(tmp.path())
                .map_err(|e| werr(e.to_string()))?;
        }
    }
    readable_by_all(tmp.path());
    tmp.persist(path).map_err(|e| werr(e.error.to_string()))?;
    Ok(())
}

/// Temporary files are created 0600; a finished output file gets the usual 0644.
pub fn readable_by_all(path: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o644));
    }
    #[cfg(not(unix))]
    let _ = path;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same image written twice gives the same bytes, with its tiles in increasing order
    /// (the order is read back from the file's header: the bytes alone differed only when the
    /// compressing threads happened to finish out of order).
    #[test]
    fn exr_output_is_the_same_bytes_every_time() {
        let (w, h) = (300u32, 200u32);
        let mut img = Image::new(w, h, [0.0; 4]);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            // Content that differs from tile to tile, so that the tiles compress unevenly.
            let (x, y) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
            *p = [(x * 0.37).sin(), (y * 0.11).cos(), x * y / 6e4, 1.0];
        }
        let dir = tempfile::tempdir().unwrap();
        let paths: Vec<_> = (0..4)
            .map(|k| dir.path().join(format!("{k}.exr")))
            .collect();
        for p in &paths {
            write(p, &img, Encoding::Linear).unwrap();
        }
        let first = std::fs::read(&paths[0]).unwrap();
        for p in &paths[1..] {
            assert!(
                std::fs::read(p).unwrap() == first,
                "{} differs",
                p.display()
            );
        }
        let meta = exr::meta::MetaData::read_from_file(&paths[0], false).unwrap();
        assert_eq!(
            meta.headers[0].line_order,
            exr::meta::attribute::LineOrder::Increasing
        );
        assert_eq!(
            read(&paths[0], Encoding::Linear).unwrap().pixels.len(),
            (w * h) as usize
        );
    }

    /// The f32 and 8-bit writers refuse what they cannot write as the f64 one does: an error
    /// naming the file, and no file (neither the target nor a temporary one left beside it).
    #[test]
    fn f32_and_u8_writers_refuse_without_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut f = ImageF32::new(3, 2, [0.5, 0.5, 0.5, 1.0]);
        f.pixels[4][1] = f32::NAN;
        let exr = dir.path().join("nan.exr");
        let e = write_f32(&exr, &f, Encoding::Linear)
            .unwrap_err()
            .to_string();
        assert!(e.contains("nan.exr") && e.contains("pixel (1, 1)"), "{e}");
        let u = ImageU8::new(3, 2, [1, 2, 3, 255]);
        let e = write_u8(&exr, &u).unwrap_err().to_string();
        assert!(e.contains("nan.exr") && e.contains("PNG only"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        // And what they can write reads back as the values they were given.
        let png = dir.path().join("u8.png");
        write_u8(&png, &u).unwrap();
        let back = read(&png, Encoding::Linear).unwrap();
        assert_eq!(ImageU8::from_image(&back), u);
        f.pixels[4][1] = 0.25;
        write_f32(&exr, &f, Encoding::Linear).unwrap();
        assert_eq!(read(&exr, Encoding::Linear).unwrap(), f.to_image());
    }

    /// An f64 value beyond f32's range is finite but has no EXR form (the file holds f32, and
    /// the value would go in as an infinity that `read` then refuses): writing it as an EXR is
    /// an error with no file, as a PNG it is a code like any large value. The largest f32 itself
    /// is written and read back.
    #[test]
    fn f64_values_beyond_f32_range_are_not_written_as_exr() {
        let dir = tempfile::tempdir().unwrap();
        let mut img = Image::new(3, 2, [0.5, 0.5, 0.5, 1.0]);
        img.pixels[5][2] = 1e300;
        let exr = dir.path().join("big.exr");
        let e = write(&exr, &img, Encoding::Linear).unwrap_err().to_string();
        assert!(
            e.contains("big.exr") && e.contains("pixel (2, 1)") && e.contains("f32's range"),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let png = dir.path().join("big.png");
        write(&png, &img, Encoding::Linear).unwrap();
        assert_eq!(read(&png, Encoding::Linear).unwrap().pixels[5][2], 1.0);
        img.pixels[5][2] = f32::MAX as f64;
        write(&exr, &img, Encoding::Linear).unwrap();
        assert_eq!(read(&exr, Encoding::Linear).unwrap(), img);
    }

    #[test]
    fn srgb_curve_round_trips_every_code() {
        for c in 0..=255u8 {
            let v = decode(c, Encoding::Srgb);
            assert_eq!(encode(v, Encoding::Srgb), c, "code {c} -> {v}");
            assert_eq!(encode(decode(c, Encoding::Linear), Encoding::Linear), c);
        }
    }

    #[test]
    fn srgb_curve_is_continuous_at_the_knee() {
        // The two pieces meet at 0.0031308 -> 0.04045 to within the standard's rounding (1e-7).
        let lo = 12.92 * 0.003_130_8;
        let hi = 1.055 * 0.003_130_8f64.powf(1.0 / 2.4) - 0.055;
        assert!((lo - hi).abs() < 1e-7, "{lo} vs {hi}");
    }
}

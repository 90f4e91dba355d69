//! Albedo textures (issue 27): a PNG or JPEG decoded once at load into sRGB-encoded RGBA8
//! texels with its whole mip chain (built here, on the CPU, so that the GPU and the CPU read
//! the same bytes), and the CPU's own bilinear fetch of it, which the ground truth samples.
//!
//! Conventions, the GPU's (Vulkan's) as well: texture coordinates (u, v) have their origin at
//! the image's top left, v running down the image (glTF's; an OBJ file's `vt` v runs up and is
//! flipped where the file is read); wrapping repeats; a texel's value is its sRGB code decoded
//! to linear before any filtering (the Vulkan `*_SRGB` formats decode before they filter).
//! Alpha is read but not used: the engine's surfaces are opaque.
use glam::{DVec2, DVec3};

use crate::error::{EngineError, Result};

/// The longest side a texture may have (texels): the GPU's limit is checked at upload too,
/// this bounds the memory a file can ask for before then (16384^2 RGBA8 is 1 GiB with mips).
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// The largest magnitude of a texture coordinate: beyond 2^20 an f32 coordinate cannot
/// address a texel of a 4096-texel texture (24 bits of mantissa: 2^20 * 4096 = 2^32 is past
/// f32's integers), so a UV there is refused as out of range rather than shaded as noise.
pub const MAX_TEXCOORD: f64 = (1u64 << 20) as f64;

/// One mip level: its size and its sRGB-encoded RGBA8 texels, row by row from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Level {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height` texels.
    pub texels: Vec<[u8; 4]>,
}

/// A decoded albedo texture with its mip chain (level 0 the image, each next level half the
/// size, at least 1, down to 1 x 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Where it came from (a file, or a glTF image), for messages and the stats.
    pub name: String,
    /// Its levels, level 0 first.
    pub levels: Vec<Level>,
}

/// The sRGB transfer function's inverse: an 8-bit code to linear [0, 1] (IEC 61966-2-1),
/// from a table of the 256 codes made once by the formula (the mip chain of a 16384^2 texture
/// decodes 1.1e9 codes: 20 s of `powf` on this machine).
pub(crate) fn srgb_to_linear(code: u8) -> f64 {
    static TABLE: std::sync::OnceLock<[f64; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_code_to_linear(i as u8)))[code as usize]
}

/// [`srgb_to_linear`]'s formula.
fn srgb_code_to_linear(code: u8) -> f64 {
    let c = code as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear [0, 1] to the nearest 8-bit sRGB code.
pub(crate) fn linear_to_srgb(x: f64) -> u8 {
    let x = x.clamp(0.0, 1.0);
    let c = if x <= 0.0031308 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round() as u8
}

impl Texture {
    /// Decode a PNG or JPEG image (`bytes`; the format from its contents) named `name` in
    /// messages.
    pub fn decode(bytes: &[u8], name: &str) -> Result<Texture> {
        // The image crate's decoders are the boundary: a panic in one is the file's sentence.
        super::input::guard(&format!("{name}: the image decoder"), || {
            Texture::decode_unguarded(bytes, name)
        })
    }

    fn decode_unguarded(bytes: &[u8], name: &str) -> Result<Texture> {
        let fail = |why: String| EngineError::Scene(format!("{name}: {why}"));
        // The decoder's allocation limit is the documented size's (its default is smaller, and
        // would refuse a documented size in its own words): what an image of
        // MAX_TEXTURE_SIDE per side needs at the largest texel the decoders give (RGBA, 16
        // bits a channel). The sides are checked below, from the header, in this module's
        // words; what the GPU's heap cannot hold is refused before any GPU work by the memory
        // check (render/checks.rs, texture_bytes).
        let mut limits = image::Limits::no_limits();
        limits.max_alloc = Some(MAX_TEXTURE_SIDE as u64 * MAX_TEXTURE_SIDE as u64 * 8);
        let new_reader = || {
            let mut r = image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| fail(format!("cannot read the texture: {e}")))?;
            r.limits(limits.clone());
            Ok::<_, EngineError>(r)
        };
        let reader = new_reader()?;
        match reader.format() {
            Some(image::ImageFormat::Png) | Some(image::ImageFormat::Jpeg) => {}
            Some(f) => {
                return Err(fail(format!(
                    "the texture is {f:?}; only PNG and JPEG textures are read"
                )))
            }
            None => {
                return Err(fail(
                    "the texture is not a PNG or JPEG image (its first bytes are neither)".into(),
                ))
            }
        }
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| fail(format!("the texture cannot be decoded: {e}")))?;
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
            return Err(fail(format!(
                "the texture is {w} x {h} texels; each side must be 1 to {MAX_TEXTURE_SIDE}"
            )));
        }
        let img = new_reader()?
            .decode()
            .map_err(|e| fail(format!("the texture cannot be decoded: {e}")))?
            .to_rgba8();
        let level = Level {
            width: img.width(),
            height: img.height(),
            texels: img.pixels().map(|p| p.0).collect(),
        };
        Ok(Texture::with_mips(name.to_string(), level))
    }

    /// A texture of `level` 0 and the mip chain built from it: each level's texel is the mean
    /// of the (up to) 2 x 2 texels of the level above it that it covers, averaged in linear
    /// light and encoded again (a box filter, the usual mip filter; averaging the sRGB codes
    /// would darken every level).
    pub(crate) fn with_mips(name: String, level: Level) -> Texture {
        let mut levels = vec![level];
        loop {
            let l = levels
                .last()
                .unwrap_or_else(|| unreachable!("level 0 is there"));
            if l.width == 1 && l.height == 1 {
                break;
            }
            let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
            let mut texels = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut sum = [0.0f64; 4];
                    let mut n = 0.0;
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (px, py) = (2 * x + sx, 2 * y + sy);
                        // A side of 1 above stays 1: its one texel counts once.
                        if px >= l.width || py >= l.height {
                            continue;
                        }
                        let t = l.texels[(py * l.width + px) as usize];
                        for c in 0..3 {
                            sum[c] += srgb_to_linear(t[c]);
                        }
                        sum[3] += t[3] as f64 / 255.0;
                        n += 1.0;
                    }
                    texels.push([
                        linear_to_srgb(sum[0] / n),
                        linear_to_srgb(sum[1] / n),
                        linear_to_srgb(sum[2] / n),
                        (sum[3] / n * 255.0).round() as u8,
                    ]);
                }
            }
            levels.push(Level {
                width: w,
                height: h,
                texels,
            });
        }
        Texture { name, levels }
    }

    /// Level 0's width.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// Level 0's height.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// This texture scaled to `width` x `height` (bilinear, in linear light), its mips built
    /// again: the scene's textures share one GPU array of one size (render/gpu_scene.rs).
    pub(crate) fn resized(&self, width: u32, height: u32) -> Texture {
        if (width, height) == (self.width(), self.height()) {
            return self.clone();
        }
        let mut texels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let uv = DVec2::new(
                    (x as f64 + 0.5) / width as f64,
                    (y as f64 + 0.5) / height as f64,
                );
                let c = self.bilinear(uv);
                texels.push([
                    linear_to_srgb(c.x),
                    linear_to_srgb(c.y),
                    linear_to_srgb(c.z),
                    255,
                ]);
            }
        }
        Texture::with_mips(
            self.name.clone(),
            Level {
                width,
                height,
                texels,
            },
        )
    }

    /// The linear colour at `uv` on level 0: bilinear between the four texels around it,
    /// wrapping (repeat) in both directions, as the GPU's sampler filters at magnification.
    /// The ground truth's fetch (its supersampling does the filtering, so it reads the full
    /// resolution).
    pub(crate) fn bilinear(&self, uv: DVec2) -> DVec3 {
        self.bilinear_at(0, uv)
    }

    /// The trilinear fetch at `uv` with screen-space gradients `gx`, `gy` of uv (Vulkan's
    /// level of detail, LINEAR filters and mipmap mode, repeat): lambda = log2 of the longer
    /// gradient in texels; at or below 0 the bilinear fetch of level 0 (magnification), above
    /// it the blend of the two levels around lambda (clamped to the last). The CPU twin's
    /// fetch (`--texture-filter trilinear`).
    pub(crate) fn trilinear(&self, uv: DVec2, gx: DVec2, gy: DVec2) -> DVec3 {
        let size = DVec2::new(self.width() as f64, self.height() as f64);
        let rho = (gx * size).length().max((gy * size).length());
        let lambda = rho.log2();
        // A NaN or zero gradient (rho 0: lambda -inf) is magnification too.
        if lambda.is_nan() || lambda <= 0.0 {
            return self.bilinear_at(0, uv);
        }
        let last = (self.levels.len() - 1) as f64;
        let d = lambda.min(last);
        let lo = d.floor();
        let hi = (lo + 1.0).min(last);
        let f = d - lo;
        self.bilinear_at(lo as usize, uv) * (1.0 - f) + self.bilinear_at(hi as usize, uv) * f
    }

    /// The bilinear fetch of mip level `level` at `uv` (repeat).
    fn bilinear_at(&self, level: usize, uv: DVec2) -> DVec3 {
        let l = &self.levels[level];
        let (w, h) = (l.width as f64, l.height as f64);
        // Texel centres at (i + 0.5) / w: the texel space position less a half.
        let (x, y) = (uv.x * w - 0.5, uv.y * h - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f64, n: u32| i.rem_euclid(n as f64) as u32;
        let texel = |i: f64, j: f64| {
            let t = l.texels[(wrap(j, l.height) * l.width + wrap(i, l.width)) as usize];
            DVec3::new(
                srgb_to_linear(t[0]),
                srgb_to_linear(t[1]),
                srgb_to_linear(t[2]),
            )
        };
        let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
        let bottom = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: u32) -> Texture {
        let texels = (0..n * n)
            .map(|i| {
                let v = if (i % n + i / n) % 2 == 0 { 255 } else { 0 };
                [v, v, v, 255]
            })
            .collect();
        Texture::with_mips(
            "checker".into(),
            Level {
                width: n,
                height: n,
                texels,
            },
        )
    }

    #[test]
    fn the_transfer_functions_invert_each_other() {
        for code in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(code)), code);
        }
        assert_eq!(srgb_to_linear(0), 0.0);
        assert_eq!(srgb_to_linear(255), 1.0);
    }

    #[test]
    fn the_mip_chain_halves_to_one_texel_and_keeps_the_mean_in_linear_light() {
        let t = checker(8);
        let sizes: Vec<(u32, u32)> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(8, 8), (4, 4), (2, 2), (1, 1)]);
        // Half white, half black: linear 0.5 (code 188), not the code 128 that averaging the
        // codes would give.
        assert_eq!(t.levels[3].texels[0][0], linear_to_srgb(0.5));
        assert_eq!(linear_to_srgb(0.5), 188);
        // A non-square, odd texture: 5 x 2 -> 2 x 1 -> 1 x 1.
        let odd = Texture::with_mips(
            "odd".into(),
            Level {
                width: 5,
                height: 2,
                texels: vec![[10, 20, 30, 255]; 10],
            },
        );
        let sizes: Vec<(u32, u32)> = odd.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 2), (2, 1), (1, 1)]);
        assert!(odd.levels.iter().all(|l| l.texels[0] == [10, 20, 30, 255]));
    }

    #[test]
    fn bilinear_hits_texel_centres_blends_between_them_and_wraps() {
        let t = checker(4);
        // The centre of texel (0, 0) (white) and of (1, 0) (black).
        assert_eq!(t.bilinear(DVec2::new(0.125, 0.125)), DVec3::ONE);
        assert_eq!(t.bilinear(DVec2::new(0.375, 0.125)), DVec3::ZERO);
        // Half way between them: the mean of their linear values.
        assert!((t.bilinear(DVec2::new(0.25, 0.125)).x - 0.5).abs() < 1e-12);
        // Repeat: u + 1 and u - 3 are u.
        for uv in [DVec2::new(0.3, 0.7), DVec2::new(0.01, 0.99)] {
            let a = t.bilinear(uv);
            assert!((t.bilinear(uv + DVec2::new(1.0, -2.0)) - a).length() < 1e-12);
            assert!((t.bilinear(uv - DVec2::new(3.0, 0.0)) - a).length() < 1e-12);
        }
        // At u = 0 the texel left of texel 0 is the last one (wrapped): a blend of white and
        // black there, not a clamp.
        assert!((t.bilinear(DVec2::new(0.0, 0.125)).x - 0.5).abs() < 1e-12);
    }

    #[test]
    fn trilinear_picks_the_level_of_the_gradients() {
        let t = checker(8);
        let uv = DVec2::new(0.3, 0.6);
        // Gradients below a texel: level 0, bilinear.
        let small = DVec2::new(0.5 / 8.0, 0.0);
        assert_eq!(t.trilinear(uv, small, small.perp()), t.bilinear(uv));
        // Two texels: level 1 exactly; eight: the 1 x 1 level, the mean in linear light.
        let two = DVec2::new(2.0 / 8.0, 0.0);
        assert!((t.trilinear(uv, two, DVec2::ZERO) - t.bilinear_at(1, uv)).length() < 1e-12);
        let all = DVec2::new(1.0, 0.0);
        let mean = srgb_to_linear(linear_to_srgb(0.5));
        assert!((t.trilinear(uv, all, all).x - mean).abs() < 1e-12);
        // Between levels: the blend, by the fraction of lambda.
        let g = DVec2::new(2f64.powf(1.25) / 8.0, 0.0);
        let want = t.bilinear_at(1, uv) * 0.75 + t.bilinear_at(2, uv) * 0.25;
        assert!((t.trilinear(uv, g, DVec2::ZERO) - want).length() < 1e-12);
        // The longer gradient decides; a NaN one is magnification.
        assert_eq!(
            t.trilinear(uv, DVec2::ZERO, two),
            t.trilinear(uv, two, DVec2::ZERO)
        );
        assert_eq!(t.trilinear(uv, DVec2::NAN, DVec2::NAN), t.bilinear(uv));
    }

    #[test]
    fn a_file_that_is_not_an_image_is_one_sentence_naming_it() {
        let e = Texture::decode(b"not an image at all", "wood.png").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("wood.png") && msg.contains("not a PNG or JPEG"),
            "{msg}"
        );
        // A PNG signature and a broken body.
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend_from_slice(&[0; 16]);
        let msg = Texture::decode(&png, "broken.png").unwrap_err().to_string();
        assert!(msg.contains("broken.png"), "{msg}");
    }

    /// `img` encoded as a `format` file.
    fn encoded(img: image::DynamicImage, format: image::ImageFormat) -> Vec<u8> {
        let mut bytes = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut bytes), format)
            .unwrap();
        bytes
    }

    #[test]
    fn a_jpeg_decodes_to_its_colours() {
        let img = image::RgbImage::from_pixel(16, 8, image::Rgb([200, 100, 50]));
        let bytes = encoded(img.into(), image::ImageFormat::Jpeg);
        let t = Texture::decode(&bytes, "t.jpg").unwrap();
        assert_eq!((t.width(), t.height()), (16, 8));
        // A flat colour survives JPEG's quantisation to within a few codes.
        for (got, want) in t.levels[0].texels[0].iter().zip([200u8, 100, 50, 255]) {
            assert!(
                (*got as i32 - want as i32).abs() <= 3,
                "{got} against {want}"
            );
        }
    }

    #[test]
    fn a_png_round_trips_and_resizing_keeps_a_constant_texture() {
        let img = image::RgbaImage::from_pixel(3, 5, image::Rgba([200, 100, 50, 255]));
        let bytes = encoded(img.into(), image::ImageFormat::Png);
        let t = Texture::decode(&bytes, "t.png").unwrap();
        assert_eq!((t.width(), t.height()), (3, 5));
        let r = t.resized(8, 8);
        assert_eq!((r.width(), r.height()), (8, 8));
        assert!(r
            .levels
            .iter()
            .all(|l| l.texels.iter().all(|&p| p == [200, 100, 50, 255])));
    }
}

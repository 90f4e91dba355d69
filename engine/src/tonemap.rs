//! The output transform from scene radiance to a display: an exposure (EV, a factor 2^EV)
//! and a tone curve, applied where an image leaves the engine as 8-bit sRGB (PNG). The radiance
//! itself (frames, EXR, the truth's comparisons) stays linear and untouched.
//!
//! The curves, each as its authors published it:
//! - `none`: the radiance as it is, clamped to [0, 1] (the default: what PNG output always was);
//! - `aces`: Stephen Hill's fit of the ACES reference rendering and sRGB output transforms
//!   (RRT + ODT; the "ACES fitted" of MJP's BakingLab, 2016): sRGB to ACEScg-like AP1 with the
//!   RRT's saturation, the fitted curve, back to linear sRGB;
//! - `agx`: Troy Sobotka's AgX base (no look) as the minimal implementation Blender's and
//!   three.js's follow: the inset matrix, log2 encoding over [-12.47393, 4.026069] EV, the
//!   sixth-order fit of the default contrast sigmoid, the outset matrix and a 2.2 power back to
//!   linear;
//! - `pbr-neutral`: the Khronos PBR Neutral tone mapper (Khronos 3D Commerce, 2024), as its
//!   specification's reference code: base colours under full white light come out unchanged
//!   below 0.76, the highlights above compressed towards white.
use crate::error::{EngineError, Result};

choice!(
    /// The tone curve of the output transform (`--tonemap`).
    Tonemap {
        /// The radiance clamped to [0, 1].
        None = "none",
        /// Hill's ACES fit (RRT + sRGB ODT).
        Aces = "aces",
        /// Sobotka's AgX base, minimal fit.
        Agx = "agx",
        /// Khronos PBR Neutral.
        PbrNeutral = "pbr-neutral",
    }
);

impl Tonemap {
    /// The curve's number in shaders/output_transform.comp's push constants.
    pub fn shader_code(self) -> u32 {
        match self {
            Tonemap::None => 0,
            Tonemap::Aces => 1,
            Tonemap::Agx => 2,
            Tonemap::PbrNeutral => 3,
        }
    }
}

/// The most exposure compensation accepted either way (EV): 2^64 stays far inside f32 and f64,
/// and no display needs more.
pub const MAX_EXPOSURE_EV: f64 = 64.0;

/// The largest radiance the curves take (after the exposure): far above any white point, and
/// its squares (ACES's fit) far inside f64.
const MAX_TONE_INPUT: f64 = 1e30;

/// An exposure and a tone curve: linear radiance in, linear display values in [0, 1] out (the
/// sRGB transfer function is the PNG writer's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputTransform {
    /// Exposure compensation in stops: the radiance is scaled by 2^EV before the curve.
    pub exposure_ev: f64,
    /// The tone curve.
    pub tonemap: Tonemap,
}

impl Default for OutputTransform {
    /// EV 0 and no curve: the radiance clamped, as PNG output has always been.
    fn default() -> OutputTransform {
        OutputTransform {
            exposure_ev: 0.0,
            tonemap: Tonemap::None,
        }
    }
}

impl OutputTransform {
    /// The transform, its exposure checked: `Err` is one sentence naming `--exposure`.
    pub fn new(exposure_ev: f64, tonemap: Tonemap) -> Result<OutputTransform> {
        if exposure_ev.is_nan() || exposure_ev.abs() > MAX_EXPOSURE_EV {
            return Err(EngineError::options(format!(
                "--exposure must be a number of stops within +-{MAX_EXPOSURE_EV}, got \
                 {exposure_ev}"
            )));
        }
        Ok(OutputTransform {
            exposure_ev,
            tonemap,
        })
    }

    /// Whether it changes nothing (EV 0, no curve): the PNG is the radiance clamped and
    /// encoded, and the presenter draws straight into the swapchain.
    pub fn is_identity(&self) -> bool {
        *self == OutputTransform::default()
    }

    /// The display value (linear, each channel in [0, 1]) of linear radiance `rgb`. A NaN or
    /// negative channel is taken as 0 (the curves' domain is non-negative radiance).
    pub fn apply(&self, rgb: [f32; 3]) -> [f32; 3] {
        let scale = 2f64.powf(self.exposure_ev);
        let x = rgb.map(|c| {
            let c = c as f64 * scale;
            // Guard (TONE_INPUT): NaN and negative values are 0 (NaN > 0 is false), and an
            // infinite one is MAX_TONE_INPUT, where every curve is at its white (ACES's fit
            // would divide inf by inf).
            if c > 0.0 {
                c.min(MAX_TONE_INPUT)
            } else {
                0.0
            }
        });
        let y = match self.tonemap {
            Tonemap::None => x,
            Tonemap::Aces => aces_fitted(x),
            Tonemap::Agx => agx(x),
            Tonemap::PbrNeutral => pbr_neutral(x),
        };
        y.map(|c| c.clamp(0.0, 1.0) as f32)
    }
}

fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    m.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
}

/// Hill's ACES fit; `x` non-negative linear sRGB.
fn aces_fitted(x: [f64; 3]) -> [f64; 3] {
    // sRGB -> XYZ -> D65 to D60 -> AP1 -> the RRT's saturation (rows).
    const INPUT: [[f64; 3]; 3] = [
        [0.59719, 0.35458, 0.04823],
        [0.07600, 0.90834, 0.01566],
        [0.02840, 0.13383, 0.83777],
    ];
    // The ODT's saturation -> XYZ -> D60 to D65 -> sRGB (rows).
    const OUTPUT: [[f64; 3]; 3] = [
        [1.60475, -0.53108, -0.07367],
        [-0.10208, 1.10813, -0.00605],
        [-0.00327, -0.07276, 1.07602],
    ];
    let v = mul(&INPUT, x).map(|v| {
        let a = v * (v + 0.0245786) - 0.000090537;
        // v >= 0 (INPUT's entries are positive), so the denominator is at least 0.238081.
        let b = v * (0.983729 * v + 0.4329510) + 0.238081;
        a / b
    });
    mul(&OUTPUT, v)
}

/// The smallest value AgX takes the log2 of: its encoding clamps at 2^-12.47393 anyway, so a
/// zero channel (log2 0 = -inf) is lifted to where the clamp takes it, no further.
const AGX_FLOOR: f64 = 1e-10;

/// Sobotka's AgX base, minimal fit; `x` non-negative linear sRGB (Rec. 709 primaries).
fn agx(x: [f64; 3]) -> [f64; 3] {
    // The inset matrix (rows; the GLSL original's column-major constructor transposed).
    const INSET: [[f64; 3]; 3] = [
        [0.842479062253094, 0.0784335999999992, 0.0792237451477643],
        [0.0423282422610123, 0.878468636469772, 0.0791661274605434],
        [0.0423756549057051, 0.0784336, 0.879142973793104],
    ];
    const OUTSET: [[f64; 3]; 3] = [
        [1.19687900512017, -0.0980208811401368, -0.0990297440797205],
        [-0.0528968517574562, 1.15190312990417, -0.0989611768448433],
        [-0.0529716355144438, -0.0980434501171241, 1.15107367264116],
    ];
    const MIN_EV: f64 = -12.47393;
    const MAX_EV: f64 = 4.026069;
    let v = mul(&INSET, x).map(|v| {
        // Guard (AGX_FLOOR): log2 of 0 is -inf; the clamp below would take it to MIN_EV, so
        // the floor changes no value and keeps the arithmetic finite.
        let e = v.max(AGX_FLOOR).log2().clamp(MIN_EV, MAX_EV);
        let t = (e - MIN_EV) / (MAX_EV - MIN_EV);
        let (t2, t4) = (t * t, t * t * t * t);
        15.5 * t4 * t2 - 40.14 * t4 * t + 31.96 * t4 - 6.868 * t2 * t + 0.4298 * t2 + 0.1191 * t
            - 0.00232
    });
    // Back to linear: the outset matrix, then the display's 2.2 power (of a value the clamp
    // keeps non-negative: the fit dips to -0.00232 at its foot).
    mul(&OUTSET, v).map(|c| c.max(0.0).powf(2.2))
}

/// Khronos PBR Neutral; `x` non-negative linear sRGB.
fn pbr_neutral(x: [f64; 3]) -> [f64; 3] {
    const START_COMPRESSION: f64 = 0.8 - 0.04;
    const DESATURATION: f64 = 0.15;
    let low = x[0].min(x[1]).min(x[2]);
    let offset = if low < 0.08 {
        low - 6.25 * low * low
    } else {
        0.04
    };
    let c = x.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    // peak >= START_COMPRESSION here, so peak + d - START_COMPRESSION >= d = 0.24 and the
    // division by peak (>= 0.76) is safe.
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.map(|v| {
        let v = v * new_peak / peak;
        v + (new_peak - v) * g
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(t: &OutputTransform, x: f32) -> f32 {
        t.apply([x; 3])[0]
    }

    #[test]
    fn every_curve_is_monotone_bounded_and_black_at_zero() {
        for &tonemap in Tonemap::ALL {
            let t = OutputTransform::new(0.0, tonemap).unwrap();
            let mut last = -1.0;
            for i in 0..=400 {
                let x = (i as f32 / 20.0).powi(2); // 0 to 400
                let y = grey(&t, x);
                assert!((0.0..=1.0).contains(&y), "{tonemap}: {x} -> {y}");
                assert!(
                    y >= last - 1e-6,
                    "{tonemap}: not monotone at {x}: {y} < {last}"
                );
                last = y;
            }
            assert!(
                grey(&t, 0.0) < 2e-3,
                "{tonemap}: black -> {}",
                grey(&t, 0.0)
            );
            assert!(t
                .apply([f32::NAN, -1.0, f32::INFINITY])
                .iter()
                .all(|c| c.is_finite()));
        }
    }

    #[test]
    fn the_curves_give_their_published_values_and_keep_their_promises() {
        let t = |m| OutputTransform::new(0.0, m).unwrap();
        // None and EV: the radiance times 2^EV, clamped.
        assert_eq!(
            grey(&OutputTransform::new(1.0, Tonemap::None).unwrap(), 0.25),
            0.5
        );
        assert_eq!(
            grey(&OutputTransform::new(-2.0, Tonemap::None).unwrap(), 2.0),
            0.5
        );
        assert_eq!(grey(&t(Tonemap::None), 3.0), 1.0);
        // PBR Neutral: a colour below 0.76 minus its offset passes (its specification's
        // promise for base colours under white light), and it compresses above.
        let n = t(Tonemap::PbrNeutral).apply([0.5, 0.3, 0.2]);
        for (got, want) in n.iter().zip([0.46, 0.26, 0.16]) {
            assert!((got - want).abs() < 1e-6, "{n:?}");
        }
        let bright = grey(&t(Tonemap::PbrNeutral), 10.0);
        assert!(bright > 0.97 && bright < 1.0, "{bright}");
        // ACES fit and AgX: mid-grey and white, the values of the published constants and
        // formulas worked in f64 apart from this code (a mistyped constant moves them).
        // AgX's mid-grey lands at its sigmoid's middle (0.4968 before the 2.2 power).
        for (m, x, want) in [
            (Tonemap::Aces, 0.18, 0.105591),
            (Tonemap::Aces, 1.0, 0.619115),
            (Tonemap::Agx, 0.18, 0.214467),
            (Tonemap::Agx, 1.0, 0.589977),
        ] {
            let y = t(m).apply([x; 3])[0];
            assert!((y - want).abs() < 2e-6, "{m}: {x} -> {y}, not {want}");
        }
        assert!(grey(&t(Tonemap::Aces), 1e4) > 0.99);
    }

    #[test]
    fn an_exposure_beyond_the_bound_or_not_a_number_is_refused_in_one_sentence() {
        for ev in [65.0, -65.0, f64::NAN, f64::INFINITY] {
            let e = OutputTransform::new(ev, Tonemap::Aces)
                .unwrap_err()
                .to_string();
            assert!(e.contains("--exposure") && e.lines().count() == 1, "{e}");
        }
        assert!(OutputTransform::new(64.0, Tonemap::Aces).is_ok());
    }
}

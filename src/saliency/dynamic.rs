//! Dynamic expected motion information (seed 2.4, equations 2.22-2.25): an observer with an
//! active camera keeps, for every location `x` of the world (here: every pixel of a background
//! image), a Gaussian belief about the local displacement `Θ_x` with precision `Λ_x` (2×2).
//!
//! Per frame:
//! 1. every location's uncertainty grows by the uncontrolled motion `dB^θ` of (2.24):
//!    `Λ_x ← (Λ_x⁻¹ + q I)⁻¹`;
//! 2. the locations the camera sees (its window at `S_t`, (2.23)) are observed through the
//!    camera image `U_t` of (2.25), whose pooled `J'J` at the matching camera pixel gives the
//!    Kalman information update `Λ_x ← Λ_x + η_w J'J`, and the information gained is (2.19)
//!    with the dynamic prior of (2.20)-(2.21):
//!    `M_t = Σ_{x seen} ½ log |Λ_x + η_w J'J| − ½ log |Λ_x|`.
//!
//! A camera that does not move keeps seeing locations it already knows; one that moves sees
//! locations whose uncertainty has grown, but a blurring camera (large τ in (2.25)) smears
//! `U_t` along the motion and loses the information across it.
//!
//! Two measures of a camera policy: the information gained per frame, `M_t` above, and the
//! information the observer holds about the whole motion field,
//! [`DynamicEmi::knowledge`] `= Σ_x ½ log |Λ_x| − ½ log |Λ⁰_t|`, against the belief `Λ⁰_t` of an
//! observer that saw nothing. `M_t` counts again what a camera re-learns after forgetting it
//! (a fixed camera keeps re-measuring the motion of one window); the knowledge counts what is
//! known about the entire local motion vector `dΘ_t`, the quantity the seed says good policies
//! gather (2.4).

use super::emi::{EmiSettings, StaticEmi};
use super::image::{Plane, RgbImage};
use super::SaliencyError;

/// Settings of the dynamic model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicSettings {
    /// The observation model (derivatives, pooling, `η_w`); `eta_theta` is the precision of
    /// the belief about a location never seen.
    pub emi: EmiSettings,
    /// Variance `q` (px² per frame) the uncontrolled motion adds to every location's belief.
    /// The default, 0.01 (σ 0.1 px a frame, 0.8 px over a 60-frame movie), suits still
    /// scenes such as the movies' backgrounds, whose only motion is the camera's.
    pub diffusion: f32,
}

impl Default for DynamicSettings {
    fn default() -> Self {
        Self {
            emi: EmiSettings::default(),
            diffusion: 0.01,
        }
    }
}

impl DynamicSettings {
    /// Checks the diffusion and the observation model; the error names the setting.
    pub fn validate(&self) -> Result<(), SaliencyError> {
        if !(self.diffusion.is_finite() && self.diffusion >= 0.0) {
            return Err(SaliencyError::Settings(format!(
                "dynamic EMI: diffusion must be non-negative px²/frame, got {}",
                self.diffusion
            )));
        }
        self.emi.validate()
    }
}

/// The per-location beliefs over a world of `width × height` pixels.
#[derive(Debug, Clone)]
pub struct DynamicEmi {
    width: usize,
    height: usize,
    /// Precision `[xx, xy, yy]` per world pixel.
    precision: Vec<[f32; 3]>,
    emi: StaticEmi,
    diffusion: f32,
    prior: f32,
    frames: usize,
}

impl DynamicEmi {
    /// A world of `width × height` locations, each with the prior precision `eta_theta · I`.
    pub fn new(
        width: usize,
        height: usize,
        settings: DynamicSettings,
    ) -> Result<Self, SaliencyError> {
        settings.validate()?;
        if width == 0 || height == 0 {
            return Err(SaliencyError::Mismatch(
                "dynamic EMI: an empty world".into(),
            ));
        }
        let eta = settings.emi.eta_theta;
        let emi = StaticEmi::new(settings.emi)?;
        Ok(Self {
            width,
            height,
            precision: vec![[eta, 0.0, eta]; width * height],
            emi,
            diffusion: settings.diffusion,
            prior: eta,
            frames: 0,
        })
    }

    /// One frame: diffusion everywhere, then the observation `frame` whose top-left pixel
    /// sees world location `(x0, y0)` (parts outside the world are ignored). Returns `M_t` in
    /// nats.
    pub fn step(&mut self, frame: &RgbImage, x0: i64, y0: i64) -> f64 {
        let q = self.diffusion;
        self.frames += 1;
        if q > 0.0 {
            for p in self.precision.iter_mut() {
                *p = diffuse(*p, q);
            }
        }
        let tensor = self.emi.structure_tensor(frame);
        let eta_w = self.emi.settings().eta_w;
        let mut gained = 0.0f64;
        for py in 0..frame.height {
            let wy = y0 + py as i64;
            if wy < 0 || wy >= self.height as i64 {
                continue;
            }
            for px in 0..frame.width {
                let wx = x0 + px as i64;
                if wx < 0 || wx >= self.width as i64 {
                    continue;
                }
                let i = py * frame.width + px;
                let g = [
                    eta_w * tensor.xx.data[i],
                    eta_w * tensor.xy.data[i],
                    eta_w * tensor.yy.data[i],
                ];
                let p = &mut self.precision[wy as usize * self.width + wx as usize];
                let before = det(*p);
                let after_p = [p[0] + g[0], p[1] + g[1], p[2] + g[2]];
                let after = det(after_p);
                gained += 0.5 * ((after as f64).ln() - (before as f64).ln());
                *p = after_p;
            }
        }
        gained
    }

    /// The information held about the whole motion field (nats): `Σ_x ½ log |Λ_x|` less the
    /// same for an observer that saw nothing for as many frames.
    pub fn knowledge(&self) -> f64 {
        let blind = 1.0 / (1.0 / self.prior as f64 + self.diffusion as f64 * self.frames as f64);
        let blind_log_det = 2.0 * blind.ln();
        self.precision
            .iter()
            .map(|p| 0.5 * ((det(*p) as f64).ln() - blind_log_det))
            .sum()
    }

    /// The current uncertainty `½ log |Λ_x⁻¹|` per world location (nats; higher = less known).
    pub fn uncertainty(&self) -> Plane {
        Plane {
            width: self.width,
            height: self.height,
            data: self.precision.iter().map(|p| -0.5 * det(*p).ln()).collect(),
        }
    }
}

#[inline]
fn det(p: [f32; 3]) -> f32 {
    (p[0] * p[2] - p[1] * p[1]).max(f32::MIN_POSITIVE)
}

/// `(Λ⁻¹ + q I)⁻¹` for a symmetric 2×2 `Λ = [[a, b], [b, c]]`.
#[inline]
fn diffuse(p: [f32; 3], q: f32) -> [f32; 3] {
    let [a, b, c] = p;
    let d = det(p);
    // Σ + qI = [[c/d + q, −b/d], [−b/d, a/d + q]]
    let (s11, s12, s22) = (c / d + q, -b / d, a / d + q);
    let ds = (s11 * s22 - s12 * s12).max(f32::MIN_POSITIVE);
    [s22 / ds, -s12 / ds, s11 / ds]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diffusion_adds_variance() {
        // Λ = diag(2, 4) → Σ = diag(½, ¼) → + 0.1 → Λ = diag(1/0.6, 1/0.35)
        let p = diffuse([2.0, 0.0, 4.0], 0.1);
        assert!((p[0] - 1.0 / 0.6).abs() < 1e-5 && (p[2] - 1.0 / 0.35).abs() < 1e-5);
        // a correlated precision stays symmetric positive definite
        let p = diffuse([3.0, 1.0, 2.0], 0.2);
        assert!(p[0] > 0.0 && p[2] > 0.0 && p[0] * p[2] > p[1] * p[1]);
    }

    fn texture(w: usize, h: usize) -> RgbImage {
        let data = (0..3 * w * h)
            .map(|i| {
                let (x, y) = (i / 3 % w / 3, i / 3 / w / 3);
                ((x * 7919 + y * 104_729 + i % 3 * 31) % 200 + 30) as u8
            })
            .collect();
        RgbImage::new(w, h, data).unwrap()
    }

    #[test]
    fn looking_again_at_the_same_place_gains_less_than_looking_somewhere_new() {
        let world = texture(120, 40);
        let mut model = DynamicEmi::new(120, 40, DynamicSettings::default()).unwrap();
        let first = model.step(&world.crop(0, 0, 40, 40), 0, 0);
        let again = model.step(&world.crop(0, 0, 40, 40), 0, 0);
        let new = model.step(&world.crop(60, 0, 40, 40), 60, 0);
        assert!(first > 0.0 && again < 0.5 * first, "{first} {again}");
        assert!(new > 2.0 * again, "{new} {again}");
        // what was seen is now less uncertain than what was not
        let u = model.uncertainty();
        assert!(u.at(10, 10) < u.at(110, 10));
        // two windows seen: more is known than after seeing one twice
        let mut one = DynamicEmi::new(120, 40, DynamicSettings::default()).unwrap();
        for _ in 0..3 {
            one.step(&world.crop(0, 0, 40, 40), 0, 0);
        }
        assert!(
            model.knowledge() > one.knowledge(),
            "{} {}",
            model.knowledge(),
            one.knowledge()
        );
        // an observer that saw nothing knows nothing
        let mut blind = DynamicEmi::new(120, 40, DynamicSettings::default()).unwrap();
        let grey = RgbImage::new(40, 40, vec![128; 3 * 1600]).unwrap();
        blind.step(&grey, 0, 0);
        assert!(blind.knowledge().abs() < 1e-3, "{}", blind.knowledge());
    }

    #[test]
    fn bad_settings_are_named() {
        let e = DynamicEmi::new(
            4,
            4,
            DynamicSettings {
                diffusion: -1.0,
                ..DynamicSettings::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("diffusion"));
    }
}

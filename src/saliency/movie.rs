//! Movies seen by a moving, blurring camera (seed 2.5-2.6, Figures 2.3 and 2.4, equation
//! 2.26): a field of view slides over a background image along a path; the camera's image
//! `U` follows the scene `Y` with time constant τ, `dU_t = (Y_{αt} − U_t) dt / τ`, so a slow
//! shutter smears the image along the motion. Speeds are in background pixels per frame, τ
//! in frames; the camera is integrated exactly (exponential decay) over sub-frame steps of
//! at most half a pixel of motion.
//!
//! Camera policies (Figure 2.4): **Fixed** stays at the centre; **Moving** (the caption's
//! "Random") walks a closed path through seeded random waypoints without pausing, changing
//! direction at each (or, as an option, circles an ellipse); **Saccade-like** flies to the left, fixates, flies to the right and
//! fixates, at the same speed as Moving during flight.

use super::dynamic::{DynamicEmi, DynamicSettings};
use super::emi::StaticEmi;
use super::image::RgbImage;
use super::itti::Itti;
use super::sun::SunModel;
use super::SaliencyError;

/// A camera policy of Figure 2.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    /// F: the camera stays put.
    Fixed,
    /// M: continuous motion around the image, no pauses.
    Moving,
    /// S: fly left, fixate, fly right, fixate.
    Saccade,
}

impl Policy {
    /// The three, in the figure's order.
    pub const ALL: [Policy; 3] = [Policy::Fixed, Policy::Moving, Policy::Saccade];

    /// One-letter name of the figure.
    pub fn letter(self) -> &'static str {
        match self {
            Policy::Fixed => "F",
            Policy::Moving => "M",
            Policy::Saccade => "S",
        }
    }
}

/// A movie's geometry and camera.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MovieSettings {
    /// Field-of-view width in background pixels.
    pub fov_width: usize,
    /// Field-of-view height.
    pub fov_height: usize,
    /// Frames per movie.
    pub frames: usize,
    /// Standard speed (α = 1) along the standard path, px per frame.
    pub standard_speed: f64,
    /// Speed of the Moving policy and of the Saccade policy's flights, px per frame.
    pub policy_speed: f64,
    /// The Moving policy's path.
    pub moving_path: MovingPath,
    /// Seed of the Moving policy's random waypoints.
    pub seed: u64,
}

/// Most frames a movie may have (a movie's frames are held in memory).
pub const MAX_FRAMES: usize = 10_000;

/// A movie settings file (`perceive saliency movie --settings`): `[movie]` is
/// [`MovieSettings`], `[dynamic]` [`DynamicSettings`]; what is left out keeps its default.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MovieConfig {
    /// The movies' geometry and camera policies.
    pub movie: MovieSettings,
    /// The dynamic EMI observer.
    pub dynamic: DynamicSettings,
}

impl MovieConfig {
    /// Reads and checks a settings file; errors name the file and the setting.
    pub fn load(path: &std::path::Path) -> Result<Self, SaliencyError> {
        let text = crate::io::read_text(path).map_err(|source| SaliencyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let format = |reason: String| SaliencyError::Format {
            path: path.to_path_buf(),
            reason,
        };
        let config: Self =
            toml::from_str(&text).map_err(|e| format(format!("movie settings: {e}")))?;
        config.validate().map_err(|e| format(e.to_string()))?;
        Ok(config)
    }

    /// Checks every setting's range before a movie is rendered.
    pub fn validate(&self) -> Result<(), SaliencyError> {
        let bad = |what: String| Err(SaliencyError::Settings(format!("movie: {what}")));
        let m = &self.movie;
        if !(2..=MAX_FRAMES).contains(&m.frames) {
            return bad(format!(
                "frames must be 2 to {MAX_FRAMES}, got {}",
                m.frames
            ));
        }
        for (name, size) in [("fov_width", m.fov_width), ("fov_height", m.fov_height)] {
            if !(8..=4096).contains(&size) {
                return bad(format!("{name} must be 8 to 4096 px, got {size}"));
            }
        }
        for (name, speed) in [
            ("standard_speed", m.standard_speed),
            ("policy_speed", m.policy_speed),
        ] {
            if !(speed.is_finite() && speed > 0.0 && speed <= 1000.0) {
                return bad(format!(
                    "{name} must be above 0 and at most 1000 px/frame, got {speed}"
                ));
            }
        }
        self.dynamic.validate()
    }
}

/// The path of the Moving policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MovingPath {
    /// A closed path through [`RANDOM_WAYPOINTS`] waypoints drawn uniformly over the image
    /// (from `seed`), each at least a third of the image's diagonal from the one before: the
    /// seed's "Random" policy, which "changes direction" but "does not pause".
    Random,
    /// An ellipse through most of the image.
    Ellipse,
}

/// Waypoints of [`MovingPath::Random`].
pub const RANDOM_WAYPOINTS: usize = 12;

impl Default for MovieSettings {
    fn default() -> Self {
        Self {
            fov_width: 96,
            fov_height: 72,
            frames: 60,
            standard_speed: 1.0,
            policy_speed: 24.0,
            moving_path: MovingPath::Random,
            seed: 7,
        }
    }
}

/// A polyline path, walked at constant speed (closed paths loop).
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    points: Vec<(f64, f64)>,
    closed: bool,
}

impl Path {
    /// A path through `points` (top-left corners of the field of view).
    pub fn new(points: Vec<(f64, f64)>, closed: bool) -> Self {
        Self { points, closed }
    }

    fn length(&self) -> f64 {
        self.segments().map(|(a, b)| dist(a, b)).sum()
    }

    fn segments(&self) -> impl Iterator<Item = ((f64, f64), (f64, f64))> + '_ {
        let n = self.points.len();
        let count = if self.closed { n } else { n.saturating_sub(1) };
        (0..count).map(move |i| (self.points[i], self.points[(i + 1) % n]))
    }

    /// The point at arc length `s` (looping when closed, stopping at the end otherwise).
    pub fn at(&self, s: f64) -> (f64, f64) {
        let total = self.length();
        if total <= 0.0 || self.points.len() < 2 {
            return self.points.first().copied().unwrap_or((0.0, 0.0));
        }
        let mut s = if self.closed {
            s.rem_euclid(total)
        } else {
            s.clamp(0.0, total)
        };
        for (a, b) in self.segments() {
            let l = dist(a, b);
            if s <= l && l > 0.0 {
                let f = s / l;
                return (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            }
            s -= l;
        }
        *self.points.last().expect("two points")
    }
}

/// [`RANDOM_WAYPOINTS`] points from `centre` on, uniform over `[0.05, 0.95]` of the
/// `mx × my` range of positions, each at least a third of the diagonal from the one before.
fn random_waypoints(centre: (f64, f64), mx: f64, my: f64, seed: u64) -> Vec<(f64, f64)> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let least = dist((0.0, 0.0), (mx, my)) / 3.0;
    let mut points = vec![centre];
    while points.len() < RANDOM_WAYPOINTS {
        let last = points[points.len() - 1];
        // bounded: a far enough point exists (a corner region), and a draw falls there
        // with probability above 1 in 20
        let mut next = last;
        for _ in 0..1000 {
            next = (
                mx * rng.random_range(0.05..=0.95),
                my * rng.random_range(0.05..=0.95),
            );
            if dist(last, next) >= least {
                break;
            }
        }
        points.push(next);
    }
    points
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// Where the field of view's top-left corner is, frame time → position.
pub type Trajectory = Box<dyn Fn(f64) -> (f64, f64) + Send + Sync>;

fn limits(bg: &RgbImage, s: &MovieSettings) -> (f64, f64) {
    (
        bg.width.saturating_sub(s.fov_width) as f64,
        bg.height.saturating_sub(s.fov_height) as f64,
    )
}

/// The standard path of Figure 2.3(a): a loop around a rectangle inset in the background,
/// walked at `α · standard_speed`.
pub fn standard_path(bg: &RgbImage, settings: &MovieSettings, alpha: f64) -> Trajectory {
    let (mx, my) = limits(bg, settings);
    let path = Path::new(
        vec![
            (0.15 * mx, 0.2 * my),
            (0.85 * mx, 0.2 * my),
            (0.85 * mx, 0.8 * my),
            (0.15 * mx, 0.8 * my),
        ],
        true,
    );
    let speed = alpha * settings.standard_speed;
    Box::new(move |t| path.at(speed * t))
}

/// A policy's trajectory over a movie of `settings.frames` frames.
pub fn policy_trajectory(policy: Policy, bg: &RgbImage, settings: &MovieSettings) -> Trajectory {
    let (mx, my) = limits(bg, settings);
    let centre = (0.5 * mx, 0.5 * my);
    let speed = settings.policy_speed;
    match policy {
        Policy::Fixed => Box::new(move |_| centre),
        Policy::Moving => {
            let points = match settings.moving_path {
                MovingPath::Ellipse => {
                    let (rx, ry) = (0.4 * mx, 0.4 * my);
                    (0..64)
                        .map(|k| {
                            let a = k as f64 / 64.0 * std::f64::consts::TAU;
                            (centre.0 + rx * a.cos(), centre.1 + ry * a.sin())
                        })
                        .collect()
                }
                MovingPath::Random => random_waypoints(centre, mx, my, settings.seed),
            };
            let path = Path::new(points, true);
            Box::new(move |t| path.at(speed * t))
        }
        Policy::Saccade => {
            let (left, right) = ((0.05 * mx, 0.5 * my), (0.95 * mx, 0.5 * my));
            let to_left = dist(centre, left) / speed;
            let across = dist(left, right) / speed;
            let flight_time = to_left + across;
            // the fixations share what the flights leave of the movie
            let pause = ((settings.frames as f64 - flight_time) / 2.0).max(0.0);
            Box::new(move |t| {
                let lerp = |a: (f64, f64), b: (f64, f64), f: f64| {
                    let f = f.clamp(0.0, 1.0);
                    (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
                };
                if t < to_left {
                    lerp(centre, left, t / to_left)
                } else if t < to_left + pause {
                    left
                } else if t < to_left + pause + across {
                    lerp(left, right, (t - to_left - pause) / across)
                } else {
                    right
                }
            })
        }
    }
}

/// One frame of a movie: the camera image and where its top-left pixel was.
#[derive(Debug, Clone)]
pub struct MovieFrame {
    /// The camera image `U_t`.
    pub image: RgbImage,
    /// Background column of its top-left pixel (rounded).
    pub x0: i64,
    /// Background row.
    pub y0: i64,
}

/// Renders the movie the camera of time constant `tau` (frames; 0 = no blur) sees along
/// `trajectory`, per (2.26).
pub fn render(
    background: &RgbImage,
    trajectory: &Trajectory,
    settings: &MovieSettings,
    tau: f64,
) -> Result<Vec<MovieFrame>, SaliencyError> {
    let (fw, fh) = (settings.fov_width, settings.fov_height);
    if fw < 8 || fh < 8 || fw > background.width || fh > background.height {
        return Err(SaliencyError::Settings(format!(
            "movie: a {fw}×{fh} field of view on a {}×{} background (want at least 8×8, inside the background)",
            background.width, background.height
        )));
    }
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(SaliencyError::Settings(format!(
            "movie: tau must be non-negative, got {tau}"
        )));
    }
    let mut camera = sample(background, trajectory(0.0), fw, fh);
    let mut frames = Vec::with_capacity(settings.frames);
    for k in 0..settings.frames {
        if k > 0 {
            // sub-steps of at most half a pixel of motion
            let (t0, t1) = ((k - 1) as f64, k as f64);
            let moved = dist(trajectory(t0), trajectory(t1));
            let steps = ((2.0 * moved).ceil() as usize).clamp(1, 400);
            // a camera without lag (τ = 0) keeps only the last sub-step's scene
            let (first, decay) = if tau > 0.0 {
                (1, (-(1.0 / steps as f64) / tau).exp() as f32)
            } else {
                (steps, 0.0)
            };
            for j in first..=steps {
                let t = t0 + (t1 - t0) * j as f64 / steps as f64;
                let scene = sample(background, trajectory(t), fw, fh);
                for (u, y) in camera.iter_mut().zip(&scene) {
                    *u = y + (*u - y) * decay;
                }
            }
        }
        let (x, y) = trajectory(k as f64);
        let data = camera
            .iter()
            .map(|v| v.round().clamp(0.0, 255.0) as u8)
            .collect();
        frames.push(MovieFrame {
            image: RgbImage::new(fw, fh, data)?,
            x0: x.round() as i64,
            y0: y.round() as i64,
        });
    }
    Ok(frames)
}

/// The `fw × fh` window at sub-pixel top-left `(x, y)`, bilinear, as floats 0-255.
fn sample(bg: &RgbImage, (x, y): (f64, f64), fw: usize, fh: usize) -> Vec<f32> {
    let (mx, my) = ((bg.width - 1) as f64, (bg.height - 1) as f64);
    let mut out = Vec::with_capacity(3 * fw * fh);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let (ix, iy) = (x.floor() as i64, y.floor() as i64);
    let at = |cx: i64, cy: i64, c: usize| {
        let cx = (cx as f64).clamp(0.0, mx) as usize;
        let cy = (cy as f64).clamp(0.0, my) as usize;
        bg.data[3 * (cy * bg.width + cx) + c] as f32
    };
    let (fx, fy) = (fx as f32, fy as f32);
    for r in 0..fh as i64 {
        for c in 0..fw as i64 {
            for ch in 0..3 {
                let a = at(ix + c, iy + r, ch);
                let b = at(ix + c + 1, iy + r, ch);
                let d = at(ix + c, iy + r + 1, ch);
                let e = at(ix + c + 1, iy + r + 1, ch);
                out.push((a * (1.0 - fx) + b * fx) * (1.0 - fy) + (d * (1.0 - fx) + e * fx) * fy);
            }
        }
    }
    out
}

/// How salient each model finds one movie: the mean over frames after the first.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MovieRating {
    /// Dynamic EMI: the information held about the whole motion field, averaged over frames,
    /// per field-of-view pixel (nats; [`DynamicEmi::knowledge`]).
    pub emi: f64,
    /// Dynamic EMI: the information gained per frame (2.19), per field-of-view pixel (nats).
    pub emi_gain: f64,
    /// Static EMI of each camera frame (mean of the map).
    pub emi_static: f64,
    /// Itti with flicker, amplitude-preserving normalisation (mean of the map).
    pub itti: f64,
    /// SUN with temporal features (mean self-information).
    pub sun: f64,
}

/// The models that rate movies.
#[derive(Clone)]
pub struct MovieRaters<'a> {
    /// Dynamic EMI settings.
    pub dynamic: DynamicSettings,
    /// Static EMI.
    pub emi: &'a StaticEmi,
    /// Itti (amplitude normalisation).
    pub itti: &'a Itti,
    /// SUN with temporal statistics.
    pub sun: &'a SunModel,
}

impl MovieRaters<'_> {
    /// Rates one movie over a background of `width × height`.
    pub fn rate(
        &self,
        frames: &[MovieFrame],
        width: usize,
        height: usize,
    ) -> Result<MovieRating, SaliencyError> {
        if frames.len() < 2 {
            return Err(SaliencyError::Settings("movie: at least two frames".into()));
        }
        let (emi, emi_gain) = self.rate_dynamic(frames, width, height, &self.dynamic)?;
        let mut sun_movie = self.sun.movie();
        sun_movie.step(&frames[0].image);
        let (mut emi_static, mut itti, mut sun) = (0.0, 0.0, 0.0);
        for pair in frames.windows(2) {
            let (prev, f) = (&pair[0], &pair[1]);
            emi_static += self.emi.map(&f.image).mean();
            itti += self.itti.map_motion(&prev.image, &f.image).mean();
            sun += sun_movie.step(&f.image).mean();
        }
        let n = (frames.len() - 1) as f64;
        Ok(MovieRating {
            emi,
            emi_gain,
            emi_static: emi_static / n,
            itti: itti / n,
            sun: sun / n,
        })
    }

    /// Dynamic EMI's two measures of one movie under `settings`, per field-of-view pixel and
    /// frame after the first: the information held about the whole motion field and the
    /// information gained per frame (the `emi` and `emi_gain` of [`MovieRating`]).
    pub fn rate_dynamic(
        &self,
        frames: &[MovieFrame],
        width: usize,
        height: usize,
        settings: &DynamicSettings,
    ) -> Result<(f64, f64), SaliencyError> {
        if frames.len() < 2 {
            return Err(SaliencyError::Settings("movie: at least two frames".into()));
        }
        let mut dynamic = DynamicEmi::new(width, height, settings.clone())?;
        dynamic.step(&frames[0].image, frames[0].x0, frames[0].y0);
        let (mut emi, mut emi_gain) = (0.0, 0.0);
        for f in &frames[1..] {
            let pixels = (f.image.width * f.image.height) as f64;
            emi_gain += dynamic.step(&f.image, f.x0, f.y0) / pixels;
            emi += dynamic.knowledge() / pixels;
        }
        let n = (frames.len() - 1) as f64;
        Ok((emi / n, emi_gain / n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(w: usize, h: usize) -> RgbImage {
        let data = (0..3 * w * h)
            .map(|i| {
                let (x, y) = (i / 3 % w, i / 3 / w);
                if (x / 6 + y / 6) % 2 == 0 {
                    40
                } else {
                    210
                }
            })
            .collect();
        RgbImage::new(w, h, data).unwrap()
    }

    #[test]
    fn paths_walk_at_constant_speed_and_policies_stay_inside() {
        let p = Path::new(vec![(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)], false);
        assert_eq!(p.at(5.0), (5.0, 0.0));
        assert_eq!(p.at(15.0), (10.0, 5.0));
        assert_eq!(p.at(99.0), (10.0, 10.0));
        let bg = checker(200, 150);
        let s = MovieSettings::default();
        for policy in Policy::ALL {
            let t = policy_trajectory(policy, &bg, &s);
            for k in 0..s.frames {
                let (x, y) = t(k as f64);
                assert!(
                    x >= 0.0 && y >= 0.0 && x <= 104.0 && y <= 78.0,
                    "{policy:?} {x} {y}"
                );
            }
        }
    }

    #[test]
    fn the_random_moving_path_is_seeded_and_turns_without_pausing() {
        let bg = checker(320, 240);
        let s = MovieSettings::default();
        let at = |settings: &MovieSettings| {
            let t = policy_trajectory(Policy::Moving, &bg, settings);
            (0..4 * s.frames)
                .map(|k| t(k as f64 / 4.0))
                .collect::<Vec<_>>()
        };
        let path = at(&s);
        assert_eq!(path, at(&s));
        assert_ne!(
            path,
            at(&MovieSettings {
                seed: 8,
                ..s.clone()
            })
        );
        // a quarter frame apart, a quarter of the speed (less only across a turn), never still
        let steps: Vec<f64> = path.windows(2).map(|w| dist(w[0], w[1])).collect();
        let quarter = s.policy_speed / 4.0;
        assert!(
            steps.iter().all(|&d| d > 0.0 && d <= quarter + 1e-9),
            "{steps:?}"
        );
        assert!(steps.iter().filter(|&&d| d > quarter - 1e-6).count() > steps.len() * 3 / 4);
        // it changes direction several times within the movie (the legs are 75-350 px)
        let turns = path
            .windows(3)
            .filter(|w| {
                let (a, b) = (
                    (w[1].0 - w[0].0, w[1].1 - w[0].1),
                    (w[2].0 - w[1].0, w[2].1 - w[1].1),
                );
                let cos = (a.0 * b.0 + a.1 * b.1) / (dist(w[0], w[1]) * dist(w[1], w[2]));
                cos < 0.9
            })
            .count();
        assert!(turns >= 3, "{turns} turns");
        // and each leg is at least a third of the diagonal of the positions
        let points = random_waypoints((112.0, 84.0), 224.0, 168.0, 7);
        assert_eq!(points.len(), RANDOM_WAYPOINTS);
        assert!(points.windows(2).all(|w| dist(w[0], w[1]) >= 280.0 / 3.0));
        assert!(points
            .iter()
            .all(|&(x, y)| (0.0..=224.0).contains(&x) && (0.0..=168.0).contains(&y)));
    }

    #[test]
    fn a_slow_shutter_blurs_along_the_motion_only() {
        // vertical stripes plus horizontal stripes: horizontal motion smears only the former
        let (w, h) = (240, 120);
        let data = (0..3 * w * h)
            .map(|i| {
                let (x, y) = (i / 3 % w, i / 3 / w);
                (40 + if x / 6 % 2 == 0 { 80 } else { 0 } + if y / 6 % 2 == 0 { 80 } else { 0 })
                    as u8
            })
            .collect();
        let bg = RgbImage::new(w, h, data).unwrap();
        let s = MovieSettings {
            frames: 6,
            ..MovieSettings::default()
        };
        let sweep: Trajectory = Box::new(|t| (8.0 * t, 20.0));
        let sharp = render(&bg, &sweep, &s, 0.0).unwrap();
        let blurred = render(&bg, &sweep, &s, 2.0).unwrap();
        let emi = StaticEmi::new(Default::default()).unwrap();
        let t_sharp = emi.structure_tensor(&sharp[5].image);
        let t_blur = emi.structure_tensor(&blurred[5].image);
        let (sx, sy) = (t_sharp.xx.mean(), t_sharp.yy.mean());
        let (bx, by) = (t_blur.xx.mean(), t_blur.yy.mean());
        // horizontal motion: the horizontal gradient collapses, the vertical one stays
        assert!(bx < 0.3 * sx, "{bx} vs {sx}");
        assert!(by > 0.7 * sy, "{by} vs {sy}");
        // no blur: the frame is the background window itself
        let direct = bg.crop(40, 20, 96, 72);
        assert_eq!(sharp[5].image, direct);
    }
}

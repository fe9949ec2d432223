//! The simulated RGBD camera: ray casting against a scene of primitive shapes (capped
//! cylinders, spheres, boxes, planes), a registered colour image with Lambert shading, and a
//! depth image with the Kinect v1's errors of [`DepthNoise`]: lateral jitter of where each
//! depth pixel samples, disparity noise that makes σ_Z grow with Z², disparity quantisation,
//! the projector's shadow (the IR projector sits one baseline to the side, and surfaces it
//! cannot see read no depth), dropout beside depth edges and the sensor's range.
//!
//! Every draw comes from a ChaCha stream per (seed, row), so a frame is the same bytes for the
//! same seed whatever the thread count.

use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::camera::{DepthNoise, Intrinsics};
use super::image::{ColorImage, DepthImage, RgbdFrame};
use crate::dynamics::Transform;

/// A primitive shape in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A solid cylinder with flat caps from `a` to `b`.
    Cylinder {
        /// Centre of one cap.
        a: Vector3<f64>,
        /// Centre of the other cap.
        b: Vector3<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        centre: Vector3<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// A box: `world_from_box` places its centre and axes, `half` is half of each side.
    Cuboid {
        /// Pose of the box.
        world_from_box: Transform,
        /// Half extents (m).
        half: Vector3<f64>,
    },
    /// An infinite plane through `point` with unit `normal`.
    Plane {
        /// A point on it.
        point: Vector3<f64>,
        /// Unit normal.
        normal: Vector3<f64>,
    },
}

/// A coloured shape.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// What it is, for debugging.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// Albedo (sRGB, 0-255).
    pub colour: [u8; 3],
}

/// What the camera looks at.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The objects.
    pub objects: Vec<SceneObject>,
}

/// A hit: distance along the unit ray, outward unit normal, object index.
#[derive(Debug, Clone, Copy)]
struct Hit {
    t: f64,
    normal: Vector3<f64>,
    object: usize,
}

impl Shape {
    /// The nearest intersection with t > `t_min` of the ray `origin + t·dir` (|dir| = 1).
    fn intersect(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        t_min: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        match self {
            Shape::Cylinder { a, b, radius } => {
                intersect_cylinder(origin, dir, a, b, *radius, t_min)
            }
            Shape::Sphere { centre, radius } => {
                let oc = origin - centre;
                let half_b = oc.dot(dir);
                let c = oc.norm_squared() - radius * radius;
                let disc = half_b * half_b - c;
                if disc < 0.0 {
                    return None;
                }
                let root = disc.sqrt();
                [-half_b - root, -half_b + root]
                    .into_iter()
                    .find(|&t| t > t_min)
                    .map(|t| (t, (origin + dir * t - centre) / *radius))
            }
            Shape::Cuboid {
                world_from_box,
                half,
            } => {
                let box_from_world = world_from_box.inverse();
                let o = box_from_world.transform_point(origin);
                let d = box_from_world.rotation * dir;
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                let (mut n0, mut n1) = (Vector3::zeros(), Vector3::zeros());
                for k in 0..3 {
                    if d[k].abs() < 1e-12 {
                        if o[k].abs() > half[k] {
                            return None;
                        }
                        continue;
                    }
                    let mut ta = (-half[k] - o[k]) / d[k];
                    let mut tb = (half[k] - o[k]) / d[k];
                    let mut na = Vector3::zeros();
                    na[k] = -1.0;
                    let mut nb = -na;
                    if ta > tb {
                        std::mem::swap(&mut ta, &mut tb);
                        std::mem::swap(&mut na, &mut nb);
                    }
                    if ta > t0 {
                        t0 = ta;
                        n0 = na;
                    }
                    if tb < t1 {
                        t1 = tb;
                        n1 = nb;
                    }
                    if t0 > t1 {
                        return None;
                    }
                }
                let (t, n) = if t0 > t_min {
                    (t0, n0)
                } else if t1 > t_min {
                    (t1, n1)
                } else {
                    return None;
                };
                Some((t, world_from_box.rotation * n))
            }
            Shape::Plane { point, normal } => {
                let denom = normal.dot(dir);
                if denom.abs() < 1e-12 {
                    return None;
                }
                let t = (point - origin).dot(normal) / denom;
                (t > t_min).then_some((t, *normal))
            }
        }
    }
}

/// Ray against a capped cylinder (the closed-form test of a finite cylinder: the infinite
/// cylinder's quadratic, clipped to the segment, then the two caps).
fn intersect_cylinder(
    origin: &Vector3<f64>,
    dir: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    radius: f64,
    t_min: f64,
) -> Option<(f64, Vector3<f64>)> {
    let ba = b - a;
    let oc = origin - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(dir);
    let baoc = ba.dot(&oc);
    let k2 = baba - bard * bard;
    let k1 = baba * oc.dot(dir) - baoc * bard;
    let k0 = baba * oc.dot(&oc) - baoc * baoc - radius * radius * baba;
    let mut best: Option<(f64, Vector3<f64>)> = None;
    let mut consider = |t: f64, n: Vector3<f64>| {
        if t > t_min && best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, n));
        }
    };
    if k2.abs() > 1e-14 {
        let h = k1 * k1 - k2 * k0;
        if h >= 0.0 {
            let h = h.sqrt();
            for t in [(-k1 - h) / k2, (-k1 + h) / k2] {
                let y = baoc + t * bard;
                if y > 0.0 && y < baba {
                    consider(t, (oc + dir * t - ba * (y / baba)) / radius);
                }
            }
        }
    }
    if bard.abs() > 1e-14 {
        let axis = ba / baba.sqrt();
        for (cap, sign) in [(0.0, -1.0), (baba, 1.0)] {
            let t = (cap - baoc) / bard;
            let p = oc + dir * t - ba * (cap / baba);
            if p.norm_squared() <= radius * radius {
                consider(t, axis * sign);
            }
        }
    }
    best
}

impl Scene {
    fn nearest(&self, origin: &Vector3<f64>, dir: &Vector3<f64>) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for (object, o) in self.objects.iter().enumerate() {
            if let Some((t, normal)) = o.shape.intersect(origin, dir, 1e-9) {
                if best.is_none_or(|b| t < b.t) {
                    best = Some(Hit { t, normal, object });
                }
            }
        }
        best
    }

    /// Whether anything lies on the open segment from `from` to `to`.
    fn occluded(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> bool {
        let span = to - from;
        let length = span.norm();
        if length <= 0.0 {
            return false;
        }
        let dir = span / length;
        let start = from + dir * 1e-5;
        self.objects.iter().any(|o| {
            o.shape
                .intersect(&start, &dir, 0.0)
                .is_some_and(|(t, _)| t < length - 2e-5)
        })
    }
}

fn sample_normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A simulated RGBD camera: intrinsics, pose and depth errors.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdCamera {
    /// Shared colour/depth intrinsics.
    pub intrinsics: Intrinsics,
    /// Pose of the optical frame (x right, y down, z forward) in the world.
    pub world_from_camera: Transform,
    /// The depth sensor's errors.
    pub noise: DepthNoise,
    /// σ of the colour noise per channel (0-255 units).
    pub color_noise: f64,
}

/// A point or direction in world coordinates (m).
pub type Point = Vector3<f64>;

/// The camera rotation whose optical axis points from `eye` to `target`, with image "down"
/// towards −`up` (world_from_camera).
pub fn look_at(eye: Vector3<f64>, target: Vector3<f64>, up: Vector3<f64>) -> Option<Transform> {
    let forward = (target - eye).try_normalize(1e-12)?;
    let right = forward.cross(&up).try_normalize(1e-9)?;
    let down = forward.cross(&right);
    Some(Transform {
        rotation: Matrix3::from_columns(&[right, down, forward]),
        translation: eye,
    })
}

impl RgbdCamera {
    /// A Kinect v1 at `world_from_camera`.
    pub fn kinect(world_from_camera: Transform) -> Self {
        Self {
            intrinsics: Intrinsics::kinect(),
            world_from_camera,
            noise: DepthNoise::default(),
            color_noise: 2.0,
        }
    }

    /// Renders one frame of `scene`; `seed` drives every noise draw.
    pub fn render(&self, scene: &Scene, seed: u64) -> RgbdFrame {
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        let eye = self.world_from_camera.translation;
        let rot = self.world_from_camera.rotation;
        let projector =
            self.world_from_camera
                .transform_point(&Vector3::new(self.noise.baseline_m, 0.0, 0.0));
        let forward = rot.column(2).into_owned();
        let rows: Vec<(Vec<u8>, Vec<f32>)> = (0..h)
            .into_par_iter()
            .map(|v| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(v as u64);
                let mut rgb = Vec::with_capacity(3 * w);
                let mut depth = Vec::with_capacity(w);
                for u in 0..w {
                    let ray = |du: f64, dv: f64| {
                        let r = self.intrinsics.ray(u as f64 + du, v as f64 + dv);
                        (rot * Vector3::new(r[0], r[1], r[2])).normalize()
                    };
                    let dir = ray(0.0, 0.0);
                    let hit = scene.nearest(&eye, &dir);
                    rgb.extend_from_slice(&self.shade(scene, hit, &dir, &mut rng));
                    let jitter = self.noise.lateral_sigma_px;
                    let (du, dv) = if jitter > 0.0 {
                        (
                            jitter * sample_normal(&mut rng),
                            jitter * sample_normal(&mut rng),
                        )
                    } else {
                        (0.0, 0.0)
                    };
                    let dir = ray(du, dv);
                    let z = scene.nearest(&eye, &dir).and_then(|hit| {
                        let point = eye + dir * hit.t;
                        if self.noise.projector_shadow && scene.occluded(&point, &projector) {
                            return None;
                        }
                        let n = sample_normal(&mut rng);
                        self.noise.measure(hit.t * dir.dot(&forward), n)
                    });
                    depth.push(z.unwrap_or(0.0) as f32);
                }
                (rgb, depth)
            })
            .collect();
        let mut color = ColorImage::new(w, h);
        let mut depth = DepthImage::new(w, h);
        for (v, (rgb, z)) in rows.into_iter().enumerate() {
            color.rgb[3 * w * v..3 * w * (v + 1)].copy_from_slice(&rgb);
            depth.metres[w * v..w * (v + 1)].copy_from_slice(&z);
        }
        self.drop_edges(&mut depth, seed);
        RgbdFrame { color, depth }
    }

    /// Lambert shading lit from the camera, plus colour noise; black where nothing is hit.
    fn shade(
        &self,
        scene: &Scene,
        hit: Option<Hit>,
        dir: &Vector3<f64>,
        rng: &mut ChaCha8Rng,
    ) -> [u8; 3] {
        let Some(hit) = hit else {
            return [0, 0, 0];
        };
        let albedo = scene.objects[hit.object].colour;
        let lambert = 0.35 + 0.65 * hit.normal.dot(dir).abs();
        let mut out = [0u8; 3];
        for (c, a) in out.iter_mut().zip(albedo) {
            let noise = if self.color_noise > 0.0 {
                self.color_noise * sample_normal(rng)
            } else {
                0.0
            };
            *c = (f64::from(a) * lambert + noise).round().clamp(0.0, 255.0) as u8;
        }
        out
    }

    /// Pixels beside a depth edge (a jump over `edge_jump_m`, or a neighbour with no depth)
    /// read no depth with probability `edge_dropout`.
    fn drop_edges(&self, depth: &mut DepthImage, seed: u64) {
        let p = self.noise.edge_dropout;
        if p <= 0.0 {
            return;
        }
        let (w, h) = (depth.width, depth.height);
        let jump = self.noise.edge_jump_m as f32;
        let source = depth.metres.clone();
        let at = |u: usize, v: usize| source[v * w + u];
        depth
            .metres
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(v, row)| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_ed9e);
                rng.set_stream(v as u64);
                for (u, z) in row.iter_mut().enumerate() {
                    let here = at(u, v);
                    let draw: f64 = rand::Rng::random(&mut rng);
                    if here <= 0.0 {
                        continue;
                    }
                    let mut edge = false;
                    for (du, dv) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                        let (x, y) = (u as i64 + du, v as i64 + dv);
                        if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                            continue;
                        }
                        let there = at(x as usize, y as usize);
                        if there <= 0.0 || (there - here).abs() > jump {
                            edge = true;
                        }
                    }
                    if edge && draw < p {
                        *z = 0.0;
                    }
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rod_scene() -> Scene {
        Scene {
            objects: vec![
                SceneObject {
                    name: "rod".into(),
                    shape: Shape::Cylinder {
                        a: Vector3::new(-0.1, 0.0, 1.0),
                        b: Vector3::new(0.1, 0.0, 1.0),
                        radius: 0.025,
                    },
                    colour: [200, 30, 25],
                },
                SceneObject {
                    name: "wall".into(),
                    shape: Shape::Plane {
                        point: Vector3::new(0.0, 0.0, 2.0),
                        normal: Vector3::new(0.0, 0.0, -1.0),
                    },
                    colour: [90, 110, 140],
                },
            ],
        }
    }

    fn exact_camera() -> RgbdCamera {
        let mut camera = RgbdCamera::kinect(Transform::identity());
        camera.noise = DepthNoise::exact();
        camera.color_noise = 0.0;
        camera
    }

    #[test]
    fn exact_depth_is_the_cylinder_surface() {
        let camera = exact_camera();
        let frame = camera.render(&rod_scene(), 0);
        let k = camera.intrinsics;
        // The pixel at the image centre sees the rod's nearest line, 1 m − r.
        let z = frame.depth.at(k.cx.round() as usize, k.cy.round() as usize);
        assert!((f64::from(z) - 0.975).abs() < 1e-3, "{z}");
        // Far to the side, the wall at 2 m.
        assert!((frame.depth.at(10, 10) - 2.0).abs() < 1e-6);
        let [r, g, _] = frame.color.pixel(320, 240);
        assert!(r > 150 && g < 60, "the rod is red: {r} {g}");
    }

    #[test]
    fn cylinder_caps_and_boxes_are_hit() {
        let dir = Vector3::new(1.0, 0.0, 0.0);
        let (t, n) = intersect_cylinder(
            &Vector3::new(-1.0, 0.0, 0.0),
            &dir,
            &Vector3::new(0.0, 0.0, 0.0),
            &Vector3::new(0.5, 0.0, 0.0),
            0.1,
            0.0,
        )
        .expect("the cap faces the ray");
        assert!((t - 1.0).abs() < 1e-12 && (n.x + 1.0).abs() < 1e-12);
        let cuboid = Shape::Cuboid {
            world_from_box: Transform::identity(),
            half: Vector3::new(0.5, 0.2, 0.2),
        };
        let (t, n) = cuboid
            .intersect(&Vector3::new(-2.0, 0.0, 0.0), &dir, 0.0)
            .expect("box");
        assert!((t - 1.5).abs() < 1e-12 && (n.x + 1.0).abs() < 1e-12);
    }

    #[test]
    fn projector_shadow_removes_depth_beside_the_rod_and_frames_repeat() {
        let mut camera = exact_camera();
        camera.noise.projector_shadow = true;
        let shadowed = camera.render(&rod_scene(), 3);
        let plain = exact_camera().render(&rod_scene(), 3);
        assert!(shadowed.depth.valid_pixels() < plain.depth.valid_pixels());
        let noisy = RgbdCamera::kinect(Transform::identity());
        assert_eq!(noisy.render(&rod_scene(), 9), noisy.render(&rod_scene(), 9));
        assert_ne!(
            noisy.render(&rod_scene(), 9),
            noisy.render(&rod_scene(), 10)
        );
    }

    #[test]
    fn look_at_points_the_optical_axis_at_the_target() {
        let pose = look_at(
            Vector3::new(1.0, 0.0, 0.5),
            Vector3::new(0.0, 0.0, 0.5),
            Vector3::z(),
        )
        .expect("valid");
        let forward = pose.rotation.column(2);
        assert!((forward[0] + 1.0).abs() < 1e-12);
        let down = pose.rotation.column(1);
        assert!((down[2] + 1.0).abs() < 1e-12);
        assert!(look_at(Vector3::zeros(), Vector3::z(), Vector3::z()).is_none());
    }
}

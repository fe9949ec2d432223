//! Small spatial-algebra toolkit in 3-vector form: rigid transforms, rigid-body inertia about a
//! frame origin, and articulated inertia as 3×3 blocks.
//!
//! Spatial vectors are kept as pairs of 3-vectors, angular part first (Featherstone 2008,
//! ch. 2): a motion `(ω, v)` holds the angular velocity and the velocity of the frame origin, a
//! force `(n, f)` the moment about the frame origin and the linear force. Writing the 6×6 products
//! out in 3×3 blocks avoids the zero blocks of the 6×6 form and is what makes the algorithms of
//! this module fast.

use nalgebra::{Matrix3, Vector3};

/// The cross-product matrix `[v]×` with `[v]× w = v × w` (seed notation `[·]×`).
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation matrix from URDF roll-pitch-yaw (fixed axes X, then Y, then Z: `R = Rz(y) Ry(p) Rx(r)`).
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The direction of a revolute joint axis, specialised where it is a coordinate axis so that the
/// joint rotation costs one `sin_cos` and no matrix arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointAxis {
    /// +x
    X,
    /// +y
    Y,
    /// +z
    Z,
    /// Any other unit vector.
    General(Vector3<f64>),
}

impl JointAxis {
    /// Classifies a unit vector (already normalised).
    pub fn from_unit(axis: Vector3<f64>) -> Self {
        let eps = 1e-12;
        if (axis - Vector3::x()).norm() < eps {
            JointAxis::X
        } else if (axis - Vector3::y()).norm() < eps {
            JointAxis::Y
        } else if (axis - Vector3::z()).norm() < eps {
            JointAxis::Z
        } else {
            JointAxis::General(axis)
        }
    }

    /// The unit vector.
    #[inline]
    pub fn vector(&self) -> Vector3<f64> {
        match self {
            JointAxis::X => Vector3::x(),
            JointAxis::Y => Vector3::y(),
            JointAxis::Z => Vector3::z(),
            JointAxis::General(a) => *a,
        }
    }

    /// `exp([u θ]×)`, the rotation by `angle` about the axis (seed A.1).
    #[inline]
    pub fn rotation(&self, angle: f64) -> Matrix3<f64> {
        let (s, c) = angle.sin_cos();
        self.rotation_from(s, c)
    }

    /// [`JointAxis::rotation`] from `(sin θ, cos θ)`.
    #[inline]
    pub fn rotation_from(&self, s: f64, c: f64) -> Matrix3<f64> {
        match self {
            JointAxis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            JointAxis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            JointAxis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            JointAxis::General(a) => {
                let t = 1.0 - c;
                Matrix3::new(
                    c + t * a.x * a.x,
                    t * a.x * a.y - s * a.z,
                    t * a.x * a.z + s * a.y,
                    t * a.x * a.y + s * a.z,
                    c + t * a.y * a.y,
                    t * a.y * a.z - s * a.x,
                    t * a.x * a.z - s * a.y,
                    t * a.y * a.z + s * a.x,
                    c + t * a.z * a.z,
                )
            }
        }
    }
}

impl JointAxis {
    /// `u · v`.
    #[inline]
    pub fn dot(&self, v: &Vector3<f64>) -> f64 {
        match self {
            JointAxis::X => v.x,
            JointAxis::Y => v.y,
            JointAxis::Z => v.z,
            JointAxis::General(a) => a.dot(v),
        }
    }

    /// `u s`.
    #[inline]
    pub fn scaled(&self, s: f64) -> Vector3<f64> {
        match self {
            JointAxis::X => Vector3::new(s, 0.0, 0.0),
            JointAxis::Y => Vector3::new(0.0, s, 0.0),
            JointAxis::Z => Vector3::new(0.0, 0.0, s),
            JointAxis::General(a) => a * s,
        }
    }

    /// `m u`.
    #[inline]
    pub fn mul_by(&self, m: &Matrix3<f64>) -> Vector3<f64> {
        match self {
            JointAxis::X => m.column(0).into_owned(),
            JointAxis::Y => m.column(1).into_owned(),
            JointAxis::Z => m.column(2).into_owned(),
            JointAxis::General(a) => m * a,
        }
    }

    /// `u × v`.
    #[inline]
    pub fn cross(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            JointAxis::X => Vector3::new(0.0, -v.z, v.y),
            JointAxis::Y => Vector3::new(v.z, 0.0, -v.x),
            JointAxis::Z => Vector3::new(-v.y, v.x, 0.0),
            JointAxis::General(a) => a.cross(v),
        }
    }

    /// `exp([u θ]×) v` from `(sin θ, cos θ)`: 4 multiplications for a coordinate axis.
    #[inline]
    pub fn rotate(&self, s: f64, c: f64, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            JointAxis::X => Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z),
            JointAxis::Y => Vector3::new(c * v.x + s * v.z, v.y, c * v.z - s * v.x),
            JointAxis::Z => Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
            JointAxis::General(_) => self.rotation(s.atan2(c)) * v,
        }
    }

    /// `R m Rᵀ` with `R = exp([u θ]×)`, column by column (24 multiplications for a coordinate
    /// axis instead of 54).
    #[inline]
    pub fn sandwich(&self, s: f64, c: f64, m: &Matrix3<f64>) -> Matrix3<f64> {
        let rm = Matrix3::from_columns(&[
            self.rotate(s, c, &m.column(0).into_owned()),
            self.rotate(s, c, &m.column(1).into_owned()),
            self.rotate(s, c, &m.column(2).into_owned()),
        ]);
        // (R m) Rᵀ = (R (R m)ᵀ)ᵀ
        let t = rm.transpose();
        Matrix3::from_columns(&[
            self.rotate(s, c, &t.column(0).into_owned()),
            self.rotate(s, c, &t.column(1).into_owned()),
            self.rotate(s, c, &t.column(2).into_owned()),
        ])
        .transpose()
    }

    /// `m · exp([u θ]×)`: a fixed rotation followed by the joint rotation, computed column-wise
    /// for coordinate axes (12 multiplications instead of 27).
    #[inline]
    pub fn post_rotate(&self, m: &Matrix3<f64>, angle: f64) -> Matrix3<f64> {
        let (s, c) = angle.sin_cos();
        let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
        match self {
            // Rx = [1 0 0; 0 c -s; 0 s c]: columns (e0, c e1 + s e2, -s e1 + c e2)
            JointAxis::X => {
                Matrix3::from_columns(&[c0.into_owned(), c1 * c + c2 * s, c2 * c - c1 * s])
            }
            // Ry = [c 0 s; 0 1 0; -s 0 c]: columns (c e0 - s e2, e1, s e0 + c e2)
            JointAxis::Y => {
                Matrix3::from_columns(&[c0 * c - c2 * s, c1.into_owned(), c0 * s + c2 * c])
            }
            // Rz = [c -s 0; s c 0; 0 0 1]: columns (c e0 + s e1, -s e0 + c e1, e2)
            JointAxis::Z => {
                Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2.into_owned()])
            }
            JointAxis::General(_) => m * self.rotation(angle),
        }
    }
}

/// A rigid transform `parent_from_child`: the child frame's axes (columns of `rotation`) and
/// origin (`translation`), both in parent coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Child axes in parent coordinates.
    pub rotation: Matrix3<f64>,
    /// Child origin in parent coordinates.
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// `self ∘ other`: `a_from_c = a_from_b * b_from_c`.
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// The inverse transform `child_from_parent`.
    pub fn inverse(&self) -> Transform {
        let rt = self.rotation.transpose();
        Transform {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// A point given in child coordinates, in parent coordinates.
    #[inline]
    pub fn transform_point(&self, point_in_child: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point_in_child + self.translation
    }

    /// Motion `(ω, v)` of the parent frame expressed in the child frame (`X` in Featherstone).
    #[inline]
    pub fn motion_to_child(
        &self,
        omega: &Vector3<f64>,
        vel: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let rt = self.rotation.transpose();
        (rt * omega, rt * (vel + omega.cross(&self.translation)))
    }

    /// Force `(n, f)` given in the child frame, expressed in the parent frame (`Xᵀ`).
    #[inline]
    pub fn force_to_parent(
        &self,
        moment: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let f = self.rotation * force;
        (self.rotation * moment + self.translation.cross(&f), f)
    }
}

/// Inertia of a rigid body about the origin of its frame, in the ten parameters that the
/// dynamics are linear in (seed A.51, C.10): mass `m`, first moment `h = m·c` and the rotational
/// inertia `I_o` about the frame origin (not about the centre of mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m·c` (kg·m), `c` the centre of mass in this frame.
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame origin (kg·m²).
    pub rotational: Matrix3<f64>,
}

impl Default for RigidInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl RigidInertia {
    /// A massless body.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// From mass, centre of mass and the rotational inertia about the centre of mass (the URDF
    /// `<inertial>` form), by the parallel-axis theorem (seed 4.7): `I_o = I_c − m [c]×²`.
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_about_com: Matrix3<f64>) -> Self {
        let s = skew(&com);
        Self {
            mass,
            first_moment: com * mass,
            rotational: inertia_about_com - s * s * mass,
        }
    }

    /// The centre of mass, or the origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.first_moment / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// The rotational inertia about the centre of mass, `I_c = I_o + m [c]×²`.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        if self.mass > 0.0 {
            let c = self.com();
            let s = skew(&c);
            self.rotational + s * s * self.mass
        } else {
            self.rotational
        }
    }

    /// This inertia, given in a child frame, expressed in the parent frame of `parent_from_child`.
    #[inline]
    pub fn to_parent(&self, parent_from_child: &Transform) -> RigidInertia {
        let r = &parent_from_child.rotation;
        let rh = r * self.first_moment;
        let rot = r * self.rotational * r.transpose();
        self.shifted(rot, rh, &parent_from_child.translation)
    }

    /// [`RigidInertia::to_parent`] for a pure joint rotation `exp([u θ]×)` followed by the
    /// translation `p` (joint placements without rotation), from `(sin θ, cos θ)`.
    #[inline]
    pub fn to_parent_about_axis(
        &self,
        axis: &JointAxis,
        s: f64,
        c: f64,
        p: &Vector3<f64>,
    ) -> RigidInertia {
        let rh = axis.rotate(s, c, &self.first_moment);
        let rot = axis.sandwich(s, c, &self.rotational);
        self.shifted(rot, rh, p)
    }

    /// The parallel-axis shift by `p` of an inertia already rotated into the parent's axes
    /// (`rot = R I Rᵀ`, `rh = R h`).
    #[inline]
    fn shifted(&self, mut rot: Matrix3<f64>, rh: Vector3<f64>, p: &Vector3<f64>) -> RigidInertia {
        let m = self.mass;
        // Σ m (|r|² E − r rᵀ) with r = p + R x, expanded (parallel axes, seed 4.7):
        let p_dot = p.dot(&rh);
        let pp = p.dot(p);
        rot += Matrix3::identity() * (m * pp + 2.0 * p_dot);
        rot -= p * p.transpose() * m + p * rh.transpose() + rh * p.transpose();
        RigidInertia {
            mass: m,
            first_moment: rh + p * m,
            rotational: rot,
        }
    }

    /// Sum of two inertias given in the same frame.
    pub fn add(&self, other: &RigidInertia) -> RigidInertia {
        RigidInertia {
            mass: self.mass + other.mass,
            first_moment: self.first_moment + other.first_moment,
            rotational: self.rotational + other.rotational,
        }
    }

    /// The force `I·(α, a) + (ω, v) ×* I·(ω, v)` (Newton-Euler in spatial form).
    #[inline]
    pub fn newton_euler(
        &self,
        omega: &Vector3<f64>,
        vel: &Vector3<f64>,
        alpha: &Vector3<f64>,
        acc: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let h = &self.first_moment;
        let m = self.mass;
        let ang_momentum = self.rotational * omega + h.cross(vel);
        let lin_momentum = vel * m + omega.cross(h);
        let moment = self.rotational * alpha
            + h.cross(acc)
            + omega.cross(&ang_momentum)
            + vel.cross(&lin_momentum);
        let force = acc * m + alpha.cross(h) + omega.cross(&lin_momentum);
        (moment, force)
    }

    /// The ten parameters in the seed's layout (A.51 per link, A.29 for `Vec6`):
    /// `[m, h_x, h_y, h_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz]`.
    pub fn to_parameters(&self) -> [f64; 10] {
        let h = &self.first_moment;
        let i = &self.rotational;
        [
            self.mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// The inverse of [`RigidInertia::to_parameters`].
    pub fn from_parameters(p: &[f64]) -> RigidInertia {
        RigidInertia {
            mass: p[0],
            first_moment: Vector3::new(p[1], p[2], p[3]),
            rotational: Matrix3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]),
        }
    }
}

/// An articulated-body inertia as three 3×3 blocks `[[A, B], [Bᵀ, C]]` (angular first), with
/// `A` and `C` symmetric (Featherstone 2008, §7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArticulatedInertia {
    /// Angular-angular block.
    pub aa: Matrix3<f64>,
    /// Angular-linear block.
    pub al: Matrix3<f64>,
    /// Linear-linear block.
    pub ll: Matrix3<f64>,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self {
            aa: Matrix3::zeros(),
            al: Matrix3::zeros(),
            ll: Matrix3::zeros(),
        }
    }
}

impl ArticulatedInertia {
    /// The 6×6 spatial inertia of a rigid body: `[[I_o, [h]×], [−[h]×, m E]]`.
    #[inline]
    pub fn from_rigid(inertia: &RigidInertia) -> Self {
        Self {
            aa: inertia.rotational,
            al: skew(&inertia.first_moment),
            ll: Matrix3::identity() * inertia.mass,
        }
    }

    /// `I · (ω, v)`.
    #[inline]
    pub fn mul_motion(
        &self,
        omega: &Vector3<f64>,
        vel: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.aa * omega + self.al * vel,
            self.al.tr_mul(omega) + self.ll * vel,
        )
    }

    /// `Xᵀ I X`: this inertia, given in a child frame, in the parent frame.
    #[inline]
    pub fn to_parent(&self, parent_from_child: &Transform) -> ArticulatedInertia {
        let r = &parent_from_child.rotation;
        let rt = r.transpose();
        let a1 = r * self.aa * rt;
        let b1 = r * self.al * rt;
        let c1 = r * self.ll * rt;
        let p = skew(&parent_from_child.translation);
        let pc = p * c1;
        let pb = p * b1.transpose();
        ArticulatedInertia {
            aa: a1 + pb + pb.transpose() - pc * p,
            al: b1 + pc,
            ll: c1,
        }
    }

    /// In-place sum.
    #[inline]
    pub fn add_assign(&mut self, other: &ArticulatedInertia) {
        self.aa += other.aa;
        self.al += other.al;
        self.ll += other.ll;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rpy_matches_axis_rotations() {
        let r = rotation_from_rpy(0.3, -0.2, 1.1);
        let expected =
            JointAxis::Z.rotation(1.1) * JointAxis::Y.rotation(-0.2) * JointAxis::X.rotation(0.3);
        assert_relative_eq!(r, expected, epsilon = 1e-14);
    }

    #[test]
    fn general_axis_rotation_equals_specialised_one() {
        for (axis, general) in [
            (JointAxis::X, Vector3::x()),
            (JointAxis::Y, Vector3::y()),
            (JointAxis::Z, Vector3::z()),
        ] {
            let g = JointAxis::General(general);
            assert_relative_eq!(axis.rotation(0.7), g.rotation(0.7), epsilon = 1e-14);
        }
    }

    #[test]
    fn specialised_axis_products_equal_the_general_ones() {
        let m = rotation_from_rpy(0.3, -0.7, 1.9) * 2.0;
        let v = Vector3::new(0.3, -1.2, 0.7);
        for axis in [JointAxis::X, JointAxis::Y, JointAxis::Z] {
            let a = axis.vector();
            assert_eq!(axis.dot(&v), a.dot(&v));
            assert_eq!(axis.scaled(1.5), a * 1.5);
            assert_eq!(axis.mul_by(&m), m * a);
            assert_eq!(axis.cross(&v), a.cross(&v));
        }
    }

    #[test]
    fn axis_rotations_and_sandwiches_equal_the_products() {
        let m = rotation_from_rpy(0.3, -0.7, 1.9)
            * Matrix3::new(1.0, 2.0, 3.0, 0.5, -1.0, 2.0, 0.1, 0.2, 0.3);
        let v = Vector3::new(0.3, -1.2, 0.7);
        let (s, c) = 0.45f64.sin_cos();
        for axis in [JointAxis::X, JointAxis::Y, JointAxis::Z] {
            let r = axis.rotation(0.45);
            assert_relative_eq!(axis.rotate(s, c, &v), r * v, epsilon = 1e-14);
            assert_relative_eq!(
                axis.sandwich(s, c, &m),
                r * m * r.transpose(),
                epsilon = 1e-13
            );
        }
        let body = RigidInertia::from_com(
            1.3,
            Vector3::new(0.1, -0.2, 0.05),
            Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.01),
        );
        let p = Vector3::new(0.1, 0.0, -0.3);
        let x = Transform {
            rotation: JointAxis::Y.rotation(0.45),
            translation: p,
        };
        let a = body.to_parent(&x);
        let b = body.to_parent_about_axis(&JointAxis::Y, s, c, &p);
        assert_relative_eq!(a.rotational, b.rotational, epsilon = 1e-14);
        assert_relative_eq!(a.first_moment, b.first_moment, epsilon = 1e-14);
    }

    #[test]
    fn post_rotate_equals_the_product() {
        let m = rotation_from_rpy(0.3, -0.7, 1.9);
        for axis in [
            JointAxis::X,
            JointAxis::Y,
            JointAxis::Z,
            JointAxis::General(Vector3::new(0.6, 0.0, 0.8)),
        ] {
            assert_relative_eq!(
                axis.post_rotate(&m, 0.45),
                m * axis.rotation(0.45),
                epsilon = 1e-14
            );
        }
    }

    #[test]
    fn inertia_transform_matches_articulated_transform() {
        let body = RigidInertia::from_com(
            1.3,
            Vector3::new(0.1, -0.2, 0.05),
            Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.01),
        );
        let x = Transform {
            rotation: rotation_from_rpy(0.4, 0.1, -0.9),
            translation: Vector3::new(0.3, 0.2, -0.1),
        };
        let rigid = ArticulatedInertia::from_rigid(&body.to_parent(&x));
        let artic = ArticulatedInertia::from_rigid(&body).to_parent(&x);
        assert_relative_eq!(rigid.aa, artic.aa, epsilon = 1e-13);
        assert_relative_eq!(rigid.al, artic.al, epsilon = 1e-13);
        assert_relative_eq!(rigid.ll, artic.ll, epsilon = 1e-13);
    }
}

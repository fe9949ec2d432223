//! The parametric physics model of the pneumatic arm, the seed's baseline to the learned
//! experts (5.2.2: r = 0.91 physics vs 0.97 network): rigid-body inverse dynamics, linear in the
//! inertial parameters through the regressor of (A.49)-(A.51), plus per-joint viscous and
//! Coulomb friction and an offset, mapped to pressure differences through each cylinder's
//! area and moment arm J(θ):
//!
//! `ΔP_i = (Y_i(θ, θ', θ'') π + f_v,i θ'_i + f_c,i tanh(θ'_i / v_c) + c_i) / k_i(θ_i)`,
//! `k_i(θ) = Ā_i J_i(θ) / ν`,
//!
//! with Ā the mean of the piston and annulus areas and ν the pressure sensor's volts per pascal.
//! Everything but `π, f_v, f_c, c` is known from the arm configuration (nominal calibration), so
//! the model is fitted by linear least squares on the same windows as the network. Joint angles
//! come from the potentiometer windows through the nominal calibration, velocities and
//! accelerations from a Savitzky-Golay quadratic fit over the window (central differences for
//! a window of 3).

use nalgebra::{DMatrix, DVector};

use crate::dataset::Windows;
use crate::dynamics::{joint_torque_regressor, load_urdf_file, Data, Model, PARAMETERS_PER_LINK};
use crate::pneumatics::linkage::LinkageConfig;
use crate::pneumatics::ArmDescription;

/// Velocity scale of the smoothed Coulomb term (rad/s).
pub const COULOMB_VELOCITY: f64 = 0.05;

/// Errors of fitting and using the physics model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PhysicsModelError {
    /// The arm configuration does not fit the data.
    #[error("physics model: {what}")]
    Mismatch {
        /// What differs.
        what: String,
    },
    /// Loading the arm's URDF or evaluating the regressor failed.
    #[error("physics model: {0}")]
    Robot(String),
}

/// Per-joint constants from the configuration.
#[derive(Debug, Clone)]
struct JointMap {
    pot_gain: f64,
    pot_offset: f64,
    area_per_volt: f64,
    linkage: LinkageConfig,
}

/// The fitted physics model.
#[derive(Debug, Clone)]
pub struct PhysicsInverseModel {
    model: Model,
    data: Data,
    joints: Vec<JointMap>,
    before: usize,
    after: usize,
    dt: f64,
    /// `[π (11 n), f_v (n), f_c (n), c (n)]`.
    pub coefficients: DVector<f64>,
}

impl PhysicsInverseModel {
    /// Fits the model on the windows `rows` of `windows` (potentiometer form), sampled every
    /// `dt` seconds, for the arm `arm` (`sim::ArmConfig::description`) whose joint names
    /// must equal `joint_names`.
    pub fn fit(
        arm: &ArmDescription,
        joint_names: &[String],
        windows: &Windows,
        rows: &[usize],
        dt: f64,
    ) -> Result<Self, PhysicsModelError> {
        let model =
            load_urdf_file(&arm.urdf).map_err(|e| PhysicsModelError::Robot(e.to_string()))?;
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        if names != joint_names {
            return Err(PhysicsModelError::Mismatch {
                what: format!("the arm's joints {names:?} differ from the data's {joint_names:?}"),
            });
        }
        if windows.width() != windows.before + windows.after + 1 || windows.width() < 3 {
            return Err(PhysicsModelError::Mismatch {
                what: format!(
                    "needs potentiometer windows of at least 3 samples, got width {}",
                    windows.width()
                ),
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PhysicsModelError::Mismatch {
                what: format!("sample period {dt} s is not positive"),
            });
        }
        let joints = names
            .iter()
            .map(|name| {
                let jc = arm.joints.iter().find(|c| &c.name == name).ok_or_else(|| {
                    PhysicsModelError::Mismatch {
                        what: format!("the arm configuration has no [[joint]] {name:?}"),
                    }
                })?;
                Ok(JointMap {
                    pot_gain: jc.pot_gain,
                    pot_offset: jc.pot_offset,
                    area_per_volt: jc.area_per_volt,
                    linkage: jc.linkage,
                })
            })
            .collect::<Result<Vec<_>, PhysicsModelError>>()?;
        let n = model.dof();
        let mut this = Self {
            data: model.data(),
            model,
            joints,
            before: windows.before,
            after: windows.after,
            dt,
            coefficients: DVector::zeros(n * PARAMETERS_PER_LINK + 3 * n),
        };
        let cols = this.coefficients.len();
        let mut normal = DMatrix::<f64>::zeros(cols, cols);
        let mut rhs = DVector::<f64>::zeros(cols);
        let mut design = DMatrix::<f64>::zeros(n, cols);
        let width = windows.input_len();
        for &r in rows {
            let window = &windows.inputs[r * width..(r + 1) * width];
            this.design_rows(window, &mut design)?;
            let target = &windows.targets[r * n..(r + 1) * n];
            normal.gemm_tr(1.0, &design, &design, 1.0);
            rhs.gemv_tr(1.0, &design, &DVector::from_column_slice(target), 1.0);
        }
        // Rank-deficient in the unidentifiable parameter combinations: a minimum-norm solution.
        let scale = (0..cols).map(|i| normal[(i, i)]).fold(0.0, f64::max);
        let svd = normal.svd(true, true);
        this.coefficients = svd
            .solve(&rhs, 1e-10 * scale.max(f64::MIN_POSITIVE))
            .map_err(|e| PhysicsModelError::Robot(e.to_string()))?;
        Ok(this)
    }

    /// θ, θ', θ'' at the window's centre.
    fn state(&self, window: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let w = self.before + self.after + 1;
        let n = self.joints.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let half = self.before.min(self.after) as isize;
        let (sk, sk2, sk4) = (-half..=half).fold((0.0, 0.0, 0.0), |(a, b, c), k| {
            let k = k as f64;
            (a + 1.0, b + k * k, c + k * k * k * k)
        });
        for (i, jm) in self.joints.iter().enumerate() {
            let theta = |s: isize| {
                let v = window[i * w + (self.before as isize + s) as usize];
                (v - jm.pot_offset) / jm.pot_gain
            };
            // Savitzky-Golay quadratic over k = −h…h: slope Σkθ/Σk², curvature from the
            // centred second moment.
            let (mut s1, mut s2, mut s0) = (0.0, 0.0, 0.0);
            for k in -half..=half {
                let kf = k as f64;
                let th = theta(k);
                s0 += th;
                s1 += kf * th;
                s2 += kf * kf * th;
            }
            let curvature = 2.0 * (s2 * sk - s0 * sk2) / (sk4 * sk - sk2 * sk2);
            q[i] = theta(0);
            qd[i] = s1 / sk2 / self.dt;
            qdd[i] = curvature / (self.dt * self.dt);
        }
        (q, qd, qdd)
    }

    /// The n × cols design rows of one window.
    fn design_rows(
        &mut self,
        window: &[f64],
        design: &mut DMatrix<f64>,
    ) -> Result<(), PhysicsModelError> {
        let (q, qd, qdd) = self.state(window);
        let n = self.joints.len();
        let y = joint_torque_regressor(&self.model, &mut self.data, &q, &qd, &qdd)
            .map_err(|e| PhysicsModelError::Robot(e.to_string()))?;
        let p = n * PARAMETERS_PER_LINK;
        design.fill(0.0);
        for (i, jm) in self.joints.iter().enumerate() {
            let k = jm.area_per_volt * jm.linkage.moment_arm(q[i]);
            let inv = if k.abs() > 1e-12 { 1.0 / k } else { 0.0 };
            for c in 0..p {
                design[(i, c)] = y[(i, c)] * inv;
            }
            design[(i, p + i)] = qd[i] * inv;
            design[(i, p + n + i)] = (qd[i] / COULOMB_VELOCITY).tanh() * inv;
            design[(i, p + 2 * n + i)] = inv;
        }
        Ok(())
    }

    /// Predicted pressure differences (V) for one potentiometer window (joint-major).
    pub fn predict(&mut self, window: &[f64], out: &mut [f64]) -> Result<(), PhysicsModelError> {
        let mut design = DMatrix::<f64>::zeros(self.joints.len(), self.coefficients.len());
        self.predict_with(window, &mut design, out)
    }

    /// [`Self::predict`] with a caller's n × cols scratch design matrix.
    fn predict_with(
        &mut self,
        window: &[f64],
        design: &mut DMatrix<f64>,
        out: &mut [f64],
    ) -> Result<(), PhysicsModelError> {
        self.design_rows(window, design)?;
        let mut p = nalgebra::DVectorViewMut::from_slice(out, self.joints.len());
        p.gemv(1.0, design, &self.coefficients, 0.0);
        Ok(())
    }

    /// Predictions for the windows `rows`, row-major (rows × J).
    pub fn predict_rows(
        &mut self,
        windows: &Windows,
        rows: &[usize],
    ) -> Result<Vec<f64>, PhysicsModelError> {
        let n = self.joints.len();
        let width = windows.input_len();
        let mut out = vec![0.0; rows.len() * n];
        let mut design = DMatrix::<f64>::zeros(n, self.coefficients.len());
        for (k, &r) in rows.iter().enumerate() {
            let window = &windows.inputs[r * width..(r + 1) * width];
            self.predict_with(window, &mut design, &mut out[k * n..(k + 1) * n])?;
        }
        Ok(out)
    }
}

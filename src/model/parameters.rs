//! The inertial parameters of a robot as one vector, the form in which the equation of
//! motion is linear: τ = Y(q, q̇, q̈)·π (Atkeson, An & Hollerbach 1986; Khalil & Dombre 2002,
//! §12.3).
//!
//! Body j (the body moved by joint j, in joint order) contributes ten standard parameters,
//! with the inertia about the origin of its joint frame and in that frame's axes:
//!
//!   πⱼ = [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz],  I = I_c + m(|c|²·1 − c·cᵀ),
//!
//! the order of Pinocchio's `Inertia::toDynamicParameters` (Carpentier & Mansard 2018).
//! A [`ParameterLayout`] appends optional per-joint terms, in this order: the reflected
//! motor inertia G²·Jm of every joint (it adds G²Jm·q̈ᵢ to τᵢ), then the viscous friction
//! coefficient B of every joint, then the Coulomb friction level Fc of every joint (they
//! add B·q̇ᵢ + Fc·sign(q̇ᵢ) to the torque that drives the joint).

use super::builder::check_inertia;
use super::origin::Step;
use super::robot::Robot;
use crate::error::{check_nonnegative, Error, Result};
use crate::spatial::{Inertia, Mat3, Vec3};
use nalgebra::DVector;

/// Which per-joint terms follow the 10·n standard parameters in a parameter vector and in
/// the columns of the regressor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ParameterLayout {
    /// One column per joint for the reflected motor inertia G²·Jm.
    pub motor_inertia: bool,
    /// Two columns per joint: viscous B (all joints), then Coulomb Fc (all joints).
    pub friction: bool,
}

impl ParameterLayout {
    /// The standard parameters only.
    pub const STANDARD: ParameterLayout = ParameterLayout {
        motor_inertia: false,
        friction: false,
    };

    /// The number of parameters for a robot of `n` joints (and n bodies).
    #[inline]
    pub fn count(&self, n: usize) -> usize {
        10 * n + self.motor_offset_len(n) + if self.friction { 2 * n } else { 0 }
    }

    #[inline]
    fn motor_offset_len(&self, n: usize) -> usize {
        if self.motor_inertia {
            n
        } else {
            0
        }
    }

    /// The index of joint i's motor-inertia parameter, if the layout has them.
    #[inline]
    pub fn motor_index(&self, n: usize, i: usize) -> Option<usize> {
        self.motor_inertia.then_some(10 * n + i)
    }

    /// The indices of joint i's viscous and Coulomb parameters, if the layout has them.
    #[inline]
    pub fn friction_indices(&self, n: usize, i: usize) -> Option<(usize, usize)> {
        let base = 10 * n + self.motor_offset_len(n);
        self.friction.then_some((base + i, base + n + i))
    }
}

/// Names of the ten standard parameters of one body, in their order.
pub const BODY_PARAMETER_NAMES: [&str; 10] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// The ten standard parameters of a spatial inertia (see the module docs).
#[inline]
pub fn inertia_to_parameters(i: &Inertia) -> [f64; 10] {
    let io = &i.io;
    [
        i.mass,
        i.h.x,
        i.h.y,
        i.h.z,
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ]
}

/// The spatial inertia of ten standard parameters (no checks).
#[inline]
pub fn parameters_to_inertia(p: &[f64]) -> Inertia {
    Inertia {
        mass: p[0],
        h: Vec3::new(p[1], p[2], p[3]),
        io: Mat3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
    }
}

/// Why ten standard parameters are not those of a physical body, if they are not: the mass
/// must be positive (or zero with no first moment and no inertia) and the inertia about the
/// centre of mass positive semi-definite with its principal moments obeying the triangle
/// inequality (each at most the sum of the other two; Traversaro, Brossette, Escande &
/// Nori 2016). The tensor is checked as [`Robot::check_physical`] checks a link's, with the
/// same tolerance (10⁻¹² relative to the magnitude of the tensor about the origin) and the
/// same words.
///
/// ```
/// // A unit point mass at (1, 0, 0): consistent; a tensor with principal moments 1, 1, 3 is not.
/// let point = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
/// assert_eq!(robodyn::physical_consistency(&point), Ok(()));
/// let flat = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 3.0];
/// assert!(robodyn::physical_consistency(&flat).unwrap_err().contains("triangle inequality"));
/// ```
pub fn physical_consistency(p: &[f64]) -> std::result::Result<(), String> {
    if p.len() != 10 || p.iter().any(|x| !x.is_finite()) {
        return Err("ten finite numbers are needed".into());
    }
    let i = parameters_to_inertia(p);
    if i.mass < 0.0 {
        return Err(format!("negative mass {}", i.mass));
    }
    if i.mass == 0.0 {
        return if i.h == Vec3::zeros() && i.io.amax() == 0.0 {
            Ok(())
        } else {
            Err("no mass but a first moment or an inertia".into())
        };
    }
    match super::physical::inertia_inconsistency(&i) {
        None => Ok(()),
        Some(problem) => Err(problem.to_string()),
    }
}

impl Robot {
    /// The inertial parameters π of every body in joint order (10 per body; see the module
    /// docs), followed by the per-joint terms `layout` asks for, such that
    /// τ = [`Robot::regressor`]`(q, q̇, q̈, layout)`·π. The Coulomb level is the mean of the
    /// joint's positive and negative levels (the regressor models a symmetric Coulomb term).
    ///
    /// A robot with mimic joints is refused with an error naming them: its bodies are those
    /// of its full model, whose mimic joints move bodies of their own, so that no vector of
    /// one body per coordinate describes it (and the regressor refuses it too). Identify the
    /// full model instead, [`Robot::uncoupled`] (in Python, the robot loaded with
    /// `mimic=False`), whose parameters these are.
    ///
    /// ```
    /// use robodyn::{models, MimicJoint, ParameterLayout};
    /// let arm = models::two_link(2.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    /// let pi = arm.inertial_parameters(ParameterLayout::STANDARD).unwrap();
    /// assert_eq!(pi.len(), 20);
    /// assert_eq!(pi[0], 2.0); // the first body's mass
    /// let follow = MimicJoint { joint: "q2".into(), mimicked: "q1".into(), multiplier: 1.0, offset: 0.0 };
    /// let coupled = arm.with_mimic(&[follow]).unwrap();
    /// let e = coupled.inertial_parameters(ParameterLayout::STANDARD).unwrap_err().to_string();
    /// assert!(e.contains("\"q2\" (mimics \"q1\")"));
    /// assert_eq!(coupled.uncoupled().unwrap().inertial_parameters(ParameterLayout::STANDARD).unwrap(), pi);
    /// ```
    pub fn inertial_parameters(&self, layout: ParameterLayout) -> Result<DVector<f64>> {
        if self.coupling.is_some() {
            return Err(self.coupled_parameters_error());
        }
        Ok(self.parameters(layout))
    }

    /// The refusal of a parameter vector for a robot with mimic joints, naming them.
    #[cold]
    #[inline(never)]
    fn coupled_parameters_error(&self) -> Error {
        let joints: Vec<String> = self
            .mimic_joints()
            .iter()
            .map(|m| format!("{:?} (mimics {:?})", m.joint, m.mimicked))
            .collect();
        Error::invalid(
            "robot",
            "a robot without mimic joints for inertial parameters (its bodies are those of \
             the full model: identify that, Robot::uncoupled, or in Python the robot loaded \
             with mimic=False)",
            format!("a robot with the mimic joints {}", joints.join(", ")),
        )
    }

    /// [`Robot::inertial_parameters`] of a robot without mimic joints.
    fn parameters(&self, layout: ParameterLayout) -> DVector<f64> {
        let n = self.n();
        let mut pi = DVector::zeros(layout.count(n));
        for (j, joint) in self.joints.iter().enumerate() {
            pi.as_mut_slice()[10 * j..10 * j + 10]
                .copy_from_slice(&inertia_to_parameters(&joint.inertia));
            if let Some(k) = layout.motor_index(n, j) {
                pi[k] = joint.armature();
            }
            if let Some((kv, kc)) = layout.friction_indices(n, j) {
                let f = &joint.friction;
                pi[kv] = f.viscous;
                pi[kc] = 0.5 * (f.coulomb_positive - f.coulomb_negative);
            }
        }
        pi
    }

    /// The same robot with the inertial parameters `pi` (laid out as `layout` says; see
    /// [`Robot::inertial_parameters`]). Every body's mass must be finite and ≥ 0, its first
    /// moment zero when its mass is, the motor inertias and friction coefficients finite
    /// and ≥ 0. Tensors that are not physically consistent are accepted (check them with
    /// [`physical_consistency`]), as they are when a model is built.
    ///
    /// A motor inertia is stored as Jm = value / G² with the joint's gear ratio G (G is set
    /// to 1 where it was 0); Coulomb friction becomes symmetric (±Fc). The links fixed to a
    /// body are given its whole inertia on the first of them (the others none), so that the
    /// model's links, its DH table and its URDF export carry the new values.
    ///
    /// ```
    /// use robodyn::{models, ParameterLayout};
    /// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    /// let mut pi = arm.inertial_parameters(ParameterLayout::STANDARD).unwrap();
    /// pi[10] = 3.0; // the second body's mass, its centre of mass unchanged:
    /// pi[11] *= 3.0; pi[12] *= 3.0; pi[13] *= 3.0;
    /// let heavier = arm.with_inertial_parameters(pi.as_slice(), ParameterLayout::STANDARD).unwrap();
    /// assert_eq!(heavier.joints()[1].inertia.mass, 3.0);
    /// ```
    pub fn with_inertial_parameters(
        mut self,
        pi: &[f64],
        layout: ParameterLayout,
    ) -> Result<Robot> {
        if self.coupling.is_some() {
            return Err(self.coupled_parameters_error());
        }
        let n = self.n();
        let p = layout.count(n);
        if pi.len() != p {
            return Err(Error::shape(
                "pi",
                format!(
                    "{p} parameters (10 per body for {n} bodies{}{})",
                    if layout.motor_inertia {
                        ", n motor inertias"
                    } else {
                        ""
                    },
                    if layout.friction {
                        ", n viscous and n Coulomb coefficients"
                    } else {
                        ""
                    }
                ),
                format!("{} values", pi.len()),
            ));
        }
        if let Some(k) = pi.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                argument: "pi".into(),
                index: k,
                value: pi[k],
            });
        }
        let mut inertias = Vec::with_capacity(n);
        for j in 0..n {
            let inertia = parameters_to_inertia(&pi[10 * j..10 * j + 10]);
            let name = &self.joints[j].name;
            check_inertia(
                &format!("pi[{}..{}] (body of joint {name:?})", 10 * j, 10 * j + 10),
                &inertia,
            )?;
            inertias.push(inertia);
        }
        for j in 0..n {
            let name = &self.joints[j].name;
            if let Some(k) = layout.motor_index(n, j) {
                check_nonnegative(&format!("pi[{k}] (motor inertia of joint {name:?})"), pi[k])?;
            }
            if let Some((kv, kc)) = layout.friction_indices(n, j) {
                check_nonnegative(
                    &format!("pi[{kv}] (viscous friction of joint {name:?})"),
                    pi[kv],
                )?;
                check_nonnegative(
                    &format!("pi[{kc}] (Coulomb friction of joint {name:?})"),
                    pi[kc],
                )?;
            }
        }
        // Bodies and drives given exactly as they are keep their links and DH rows
        // untouched, so that a round trip gives back an equal robot.
        let old = self.parameters(layout);
        let changed: Vec<bool> = (0..n)
            .map(|j| {
                let mut idx: Vec<usize> = (10 * j..10 * j + 10).collect();
                idx.extend(layout.motor_index(n, j));
                if let Some((kv, kc)) = layout.friction_indices(n, j) {
                    idx.extend([kv, kc]);
                }
                idx.iter().any(|&k| pi[k].to_bits() != old[k].to_bits())
            })
            .collect();
        for (j, inertia) in inertias.into_iter().enumerate() {
            if !changed[j] {
                continue;
            }
            let joint = &mut self.joints[j];
            joint.inertia = inertia;
            joint.com = inertia.com();
            joint.inertia_at_com = inertia.inertia_com();
            if let Some(k) = layout.motor_index(n, j) {
                if joint.gear_ratio == 0.0 {
                    joint.gear_ratio = 1.0;
                }
                joint.motor_inertia = pi[k] / (joint.gear_ratio * joint.gear_ratio);
            }
            if let Some((kv, kc)) = layout.friction_indices(n, j) {
                joint.friction.viscous = pi[kv];
                joint.friction.coulomb_positive = pi[kc];
                joint.friction.coulomb_negative = -pi[kc];
            }
            let mut first = true;
            for link in self.links.iter_mut().filter(|l| l.joint == Some(j)) {
                link.inertia = if first {
                    link.placement.inverse().act_inertia(&inertia)
                } else {
                    Inertia::ZERO
                };
                first = false;
            }
        }
        self.sync_dh_table(&changed);
        self.origin.push(Step::InertialParameters {
            values: pi.to_vec(),
            layout,
        });
        Ok(self)
    }

    /// The same robot with `inertia` (base frame) as the links fixed to the base: on the
    /// first of them (the root link), the others given none, as
    /// [`Robot::with_inertial_parameters`] lumps a body's links. The fixed-base algorithms
    /// never move these links; a floating base's root body is them.
    pub(crate) fn with_base_inertia(mut self, inertia: Inertia) -> Result<Robot> {
        check_inertia("pi[0..10] (the base body)", &inertia)?;
        if !self.links.iter().any(|l| l.joint.is_none()) {
            return Err(Error::invalid(
                "robot",
                "a link fixed to the base to carry the base body's inertia",
                "no such link",
            ));
        }
        let mut first = true;
        for link in self.links.iter_mut().filter(|l| l.joint.is_none()) {
            link.inertia = if first {
                link.placement.inverse().act_inertia(&inertia)
            } else {
                Inertia::ZERO
            };
            first = false;
        }
        self.origin.push(Step::BaseInertia(inertia));
        Ok(self)
    }

    /// Writes the bodies' inertias and drives back into the DH table (DH row i describes
    /// the link of joint i, its inertia in that link's frame).
    fn sync_dh_table(&mut self, changed: &[bool]) {
        let Some((_, rows)) = self.dh.as_mut() else {
            return;
        };
        for (i, row) in rows.iter_mut().enumerate() {
            if !changed.get(i).copied().unwrap_or(false) {
                continue;
            }
            let Some(link) = self.links.iter().find(|l| l.joint == Some(i)) else {
                continue;
            };
            let joint = &self.joints[i];
            let li = &link.inertia;
            row.mass = li.mass;
            let c = li.com();
            row.com = [c.x, c.y, c.z];
            let ic = li.inertia_com();
            row.inertia = [
                [ic[(0, 0)], ic[(0, 1)], ic[(0, 2)]],
                [ic[(1, 0)], ic[(1, 1)], ic[(1, 2)]],
                [ic[(2, 0)], ic[(2, 1)], ic[(2, 2)]],
            ];
            row.motor_inertia = joint.motor_inertia;
            row.gear_ratio = joint.gear_ratio;
            // The table gives friction on the motor side (B·G², Tc·|G| on the joint).
            let g = joint.gear_ratio;
            if g != 0.0 {
                let f = &joint.friction;
                row.viscous_friction = f.viscous / (g * g);
                row.coulomb_friction = [f.coulomb_positive / g.abs(), f.coulomb_negative / g.abs()];
            }
        }
    }
}

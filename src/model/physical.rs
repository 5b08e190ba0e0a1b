//! Physical consistency of inertial parameters.
//!
//! A rigid body's rotational inertia about its centre of mass, I_c, has principal moments
//! λ₁, λ₂, λ₃ = ∫ (r² − xᵢ²) dm. A real mass distribution makes them non-negative (I_c
//! positive semi-definite) and satisfy the triangle inequality λᵢ + λⱼ ≥ λₖ (since
//! λᵢ + λⱼ − λₖ = 2∫ xₖ² dm ≥ 0) — together, positive semi-definiteness of the pseudo-inertia
//! matrix of "Robotics, Chapter 4: Dynamic Analysis and Forces" (Wensing, Kim & Slotine 2017
//! show the equivalence). Published models and vendors' files break these conditions
//! (rounded tensors of light links, identified parameters): such robots load, and
//! [`Robot::check_physical`] lists what is wrong, link by link.

use crate::spatial::{Inertia, Mat3};

use super::robot::Robot;

/// What is physically wrong with a link's inertia tensor (about its centre of mass).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Inconsistency {
    /// A principal moment is negative beyond rounding: the tensor is not positive
    /// semi-definite.
    NotPositiveSemiDefinite {
        /// The principal moments, ascending.
        principal_moments: [f64; 3],
    },
    /// One principal moment exceeds the sum of the other two (λₖ > λᵢ + λⱼ).
    TriangleInequality {
        /// The principal moments, ascending.
        principal_moments: [f64; 3],
    },
}

/// One finding of [`Robot::check_physical`]: the link and what is wrong with its inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalFinding {
    /// The link whose inertia is at fault.
    pub link: String,
    pub problem: Inconsistency,
}

impl std::fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Inconsistency::NotPositiveSemiDefinite { principal_moments: p } => write!(
                f,
                "the inertia tensor is not positive semi-definite (a negative principal moment: principal moments {:e}, {:e}, {:e} kg·m²)",
                p[0], p[1], p[2]
            ),
            Inconsistency::TriangleInequality { principal_moments: p } => write!(
                f,
                "the principal moments of inertia {:e}, {:e}, {:e} kg·m² break the triangle inequality ({:e} > {:e} + {:e})",
                p[0], p[1], p[2], p[2], p[0], p[1]
            ),
        }
    }
}

impl std::fmt::Display for PhysicalFinding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "link {:?}: {}", self.link, self.problem)
    }
}

/// Relative tolerance of the checks, the one tolerance of every physical-consistency check
/// of the crate ([`Robot::check_physical`], the URDF loader's findings,
/// [`crate::physical_consistency`]): rounding of the tensor's entries is not a finding.
pub(crate) const TOLERANCE: f64 = 1e-12;

/// The inconsistency of the tensor `i_c` about the centre of mass, if any: principal
/// moments below −ε or λ₃ > λ₁ + λ₂ + ε, with ε = 10⁻¹²·`scale` (the magnitude of the
/// numbers `i_c` was computed from, so that their rounding is not a finding).
pub(crate) fn tensor_inconsistency(i_c: &Mat3, scale: f64) -> Option<Inconsistency> {
    let scale = scale.max(i_c.trace().abs()).max(i_c.amax());
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    let eps = TOLERANCE * scale;
    let sym = 0.5 * (i_c + i_c.transpose());
    let mut p: [f64; 3] = nalgebra::SymmetricEigen::new(sym).eigenvalues.into();
    p.sort_by(f64::total_cmp);
    if p[0] < -eps {
        Some(Inconsistency::NotPositiveSemiDefinite {
            principal_moments: p,
        })
    } else if p[2] > p[0] + p[1] + eps {
        Some(Inconsistency::TriangleInequality {
            principal_moments: p,
        })
    } else {
        None
    }
}

/// The inconsistency of a spatial inertia's tensor about its centre of mass, if any. That
/// tensor is I_o + m·[c]ₓ², whose rounding scales with I_o.
pub(crate) fn inertia_inconsistency(inertia: &Inertia) -> Option<Inconsistency> {
    tensor_inconsistency(&inertia.inertia_com(), inertia.io.amax())
}

/// The finding for link `link` with spatial inertia `inertia` (about any frame), if any.
pub(crate) fn inertia_finding(link: &str, inertia: &Inertia) -> Option<PhysicalFinding> {
    inertia_inconsistency(inertia).map(|problem| PhysicalFinding {
        link: link.to_string(),
        problem,
    })
}

impl Robot {
    /// The physical inconsistencies of the robot's inertias, link by link (empty when every
    /// tensor is positive semi-definite and satisfies the triangle inequality, to rounding).
    ///
    /// Each link's own inertia is checked, and so is any inertia given to a body directly
    /// rather than through its links (named after the body's first link).
    ///
    /// ```
    /// use robodyn::{Inertia, JointKind, Pose, RobotBuilder};
    /// use nalgebra::{Matrix3, Vector3};
    /// let mut b = RobotBuilder::new("rod");
    /// let j = b.add_joint("hinge", None, JointKind::Revolute, [0.0, 0.0, 1.0], Pose::IDENTITY, Inertia::ZERO).unwrap();
    /// // Principal moments 1, 1, 3: no mass distribution has them (3 > 1 + 1).
    /// let bad = Inertia::from_com(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)));
    /// b.add_link("rod", Some(j), Pose::IDENTITY, bad).unwrap();
    /// let robot = b.build().unwrap();
    /// let findings = robot.check_physical();
    /// assert_eq!(findings.len(), 1);
    /// assert_eq!(findings[0].link, "rod");
    /// assert!(findings[0].to_string().contains("triangle inequality"));
    /// ```
    pub fn check_physical(&self) -> Vec<PhysicalFinding> {
        let mut findings = Vec::new();
        let mut from_links = vec![Inertia::ZERO; self.n()];
        for link in &self.links {
            if let Some(b) = link.joint {
                from_links[b] += link.placement.act_inertia(&link.inertia);
            }
            findings.extend(inertia_finding(&link.name, &link.inertia));
        }
        for (b, joint) in self.joints.iter().enumerate() {
            let body = &joint.inertia;
            let given = &from_links[b];
            let direct = Inertia {
                mass: body.mass - given.mass,
                h: body.h - given.h,
                io: body.io - given.io,
            };
            // What the links contributed cancels to rounding: not an inertia of its own.
            let scale = body.mass.abs() + body.h.amax() + body.io.amax();
            let rest = direct.mass.abs() + direct.h.amax() + direct.io.amax();
            if rest <= 1e-9 * scale {
                continue;
            }
            let name = self
                .links
                .iter()
                .find(|l| l.joint == Some(b))
                .map_or(joint.name.as_str(), |l| l.name.as_str());
            findings.extend(inertia_finding(name, &direct));
        }
        findings
    }
}

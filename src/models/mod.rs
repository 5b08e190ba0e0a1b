//! Built-in robots: the examples of "Robotics, Chapter 4: Dynamic Analysis and Forces" in closed form, and classic published arms.

use crate::dh::DHLink;
use crate::dh::DhConvention;
use crate::error::check_nonnegative;
use crate::error::Result;
use crate::model::{JointKind, Robot, RobotBuilder};
use crate::spatial::{Inertia, Mat3, Pose, Vec3};

const SEED_GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];

/// The course chapter's planar 2-DOF arm in a vertical plane (its §4 example, after Asada & Slotine).
///
/// Two revolute joints about the base z axis (standard DH, aᵢ = lᵢ, αᵢ = dᵢ = 0), θ₁ from
/// the base x axis, θ₂ relative to link 1; uniform thin rods: centre of mass at mid-length,
/// inertia mᵢlᵢ²/12 about it perpendicular to the rod; gravity (0, −9.81, 0), so the arm
/// hangs in the x–y plane. `motor_inertia` is the course chapter's I_act per joint (gear ratio 1).
///
/// For l₁ = l₂ = l the course chapter gives (page 27, with S = sin, C = cos):
/// τ₁ = (⅓m₁ + ⁴⁄₃m₂ + m₂C₂)l²q̈₁ + (⅓m₂ + ½m₂C₂)l²q̈₂ − m₂l²S₂(q̇₁q̇₂ + ½q̇₂²)
///      + (½m₁ + m₂)glC₁ + ½m₂glC₁₂ + I_act,₁q̈₁,
/// τ₂ = (⅓m₂ + ½m₂C₂)l²q̈₁ + ⅓m₂l²q̈₂ + ½m₂l²S₂q̇₁² + ½m₂glC₁₂ + I_act,₂q̈₂.
pub fn two_link(m1: f64, m2: f64, l1: f64, l2: f64, motor_inertia: [f64; 2]) -> Result<Robot> {
    let rod = |m: f64, l: f64| {
        let i = m * l * l / 12.0;
        DHLink::revolute(l, 0.0, 0.0, 0.0).with_inertial(
            m,
            [-l / 2.0, 0.0, 0.0],
            [[0.0, 0.0, 0.0], [0.0, i, 0.0], [0.0, 0.0, i]],
        )
    };
    let links = [
        rod(m1, l1).with_motor(motor_inertia[0], 1.0),
        rod(m2, l2).with_motor(motor_inertia[1], 1.0),
    ];
    Robot::from_dh("two_link", &links, DhConvention::Standard)?.with_gravity(SEED_GRAVITY)
}

/// The course chapter's Ex. 4.2: a cart with a pendulum. Joint 1 is prismatic along the base x axis
/// (the cart position x, cart mass M), joint 2 revolute about the base z axis (θ = 0 hanging
/// straight down, along −y) carrying a point mass m at distance l; gravity (0, −9.81, 0).
/// Equations: (M + m)ẍ + ml cos θ θ̈ − ml sin θ θ̇² = F, ml cos θ ẍ + ml²θ̈ + mgl sin θ = τ.
pub fn cart_pendulum(cart_mass: f64, mass: f64, length: f64) -> Result<Robot> {
    check_nonnegative("cart_mass", cart_mass)?;
    check_nonnegative("mass", mass)?;
    check_nonnegative("length", length)?;
    let mut b = RobotBuilder::new("cart_pendulum");
    let cart = b.add_joint(
        "cart",
        None,
        JointKind::Prismatic,
        [1.0, 0.0, 0.0],
        Pose::IDENTITY,
        Inertia::ZERO,
    )?;
    b.add_link(
        "cart",
        Some(cart),
        Pose::IDENTITY,
        Inertia::from_com(cart_mass, Vec3::zeros(), Mat3::zeros()),
    )?;
    let pole = b.add_joint(
        "pendulum",
        Some(cart),
        JointKind::Revolute,
        [0.0, 0.0, 1.0],
        Pose::IDENTITY,
        Inertia::ZERO,
    )?;
    b.add_link("pendulum", Some(pole), Pose::IDENTITY, Inertia::ZERO)?;
    b.add_link(
        "bob",
        Some(pole),
        Pose::translation(0.0, -length, 0.0),
        Inertia::from_com(mass, Vec3::zeros(), Mat3::zeros()),
    )?;
    b.set_gravity(SEED_GRAVITY)?;
    b.build()
}

/// The course chapter's Ex. 4.3: a double pendulum. Two revolute joints about z, θ₁ from the downward
/// vertical (−y), θ₂ relative to link 1; point masses m₁, m₂ at the link ends; gravity
/// (0, −9.81, 0).
pub fn double_pendulum(m1: f64, m2: f64, l1: f64, l2: f64) -> Result<Robot> {
    for (name, x) in [("m1", m1), ("m2", m2), ("l1", l1), ("l2", l2)] {
        check_nonnegative(name, x)?;
    }
    let point = |m: f64| Inertia::from_com(m, Vec3::zeros(), Mat3::zeros());
    let mut b = RobotBuilder::new("double_pendulum");
    let j1 = b.add_joint(
        "q1",
        None,
        JointKind::Revolute,
        [0.0, 0.0, 1.0],
        Pose::IDENTITY,
        Inertia::ZERO,
    )?;
    b.add_link(
        "link1",
        Some(j1),
        Pose::translation(0.0, -l1, 0.0),
        point(m1),
    )?;
    let j2 = b.add_joint(
        "q2",
        Some(j1),
        JointKind::Revolute,
        [0.0, 0.0, 1.0],
        Pose::translation(0.0, -l1, 0.0),
        Inertia::ZERO,
    )?;
    b.add_link(
        "link2",
        Some(j2),
        Pose::translation(0.0, -l2, 0.0),
        point(m2),
    )?;
    b.set_gravity(SEED_GRAVITY)?;
    b.build()
}

mod dh_data;
use dh_data::DhRow;
pub use dh_data::{
    PANDA_QR, PANDA_QZ, PUMA560_QN, PUMA560_QR, PUMA560_QS, PUMA560_QZ, STANFORD_QZ,
};

fn rows_to_links(rows: &[DhRow]) -> Vec<DHLink> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let [ixx, iyy, izz, ixy, iyz, ixz] = r.inertia;
            DHLink {
                a: r.a,
                alpha: r.alpha,
                d: r.d,
                theta: r.theta,
                offset: r.offset,
                joint: if r.sigma == 0 {
                    JointKind::Revolute
                } else {
                    JointKind::Prismatic
                },
                mass: r.mass,
                com: r.com,
                inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
                motor_inertia: r.jm,
                gear_ratio: r.gear,
                viscous_friction: r.b,
                coulomb_friction: r.tc,
                qlim: Some(r.qlim),
                name: Some(format!("link{}", i + 1)),
            }
        })
        .collect()
}

/// Corke's classic Unimation Puma 560 (standard DH), with the published masses, centres of
/// mass, inertias, motor inertias, gear ratios and friction (Corke & Armstrong-Hélouvry,
/// ICRA 1994, as in the Robotics Toolbox's `Puma560`). Friction is recorded on the joints
/// and used only where asked for. Named configurations: [`PUMA560_QZ`], [`PUMA560_QR`]
/// (ready, arm straight up), [`PUMA560_QS`] (stretched), [`PUMA560_QN`] (nominal, dextrous).
pub fn puma560() -> Robot {
    Robot::from_dh(
        "puma560",
        &rows_to_links(&dh_data::PUMA560),
        DhConvention::Standard,
    )
    .expect("published Puma 560 table is valid")
}

/// The Stanford arm (Scheinman), standard DH, joint 3 prismatic; Paul's (1981) dynamics as
/// in the Robotics Toolbox's `Stanford` (armature inertia already reflected, no friction).
pub fn stanford() -> Robot {
    Robot::from_dh(
        "stanford",
        &rows_to_links(&dh_data::STANFORD),
        DhConvention::Standard,
    )
    .expect("published Stanford table is valid")
}

/// The Franka Emika Panda in modified DH (Craig), with the inertial parameters identified by
/// Gaz et al. (IEEE RA-L 2019). The tool is the centre of the Franka Hand's fingertips:
/// Trans_z(0.107 + 0.103)·Rot_z(−π/4) from link 7 (flange, then hand), as in the Robotics
/// Toolbox's DH `Panda`.
pub fn panda() -> Robot {
    let tool = Pose::translation(0.0, 0.0, dh_data::PANDA_FLANGE_D + dh_data::PANDA_HAND_D)
        * Pose::rot_z(dh_data::PANDA_HAND_ROTZ);
    Robot::from_dh(
        "panda",
        &rows_to_links(&dh_data::PANDA),
        DhConvention::Modified,
    )
    .and_then(|r| r.with_tool(tool, None))
    .expect("published Panda table is valid")
}

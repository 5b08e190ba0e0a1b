//! Published parameters of the built-in DH robots.
//!
//! Plain data only; `models::puma560()`, `models::stanford()` and `models::panda()` build
//! robots from these tables. All values are SI (m, rad, kg, kg·m², N·m, N·m·s/rad).
//!
//! Sources:
//! - Puma 560 and Stanford arm: the Robotics Toolbox for Python (P. Corke, J. Haviland),
//!   `roboticstoolbox/models/DH/Puma560.py` and `Stanford.py`, roboticstoolbox-python 1.5.0.
//!   The Toolbox in turn cites, for the Puma: P. Corke and B. Armstrong-Hélouvry, "A search
//!   for consensus among model parameters reported for the PUMA 560 robot", Proc. IEEE ICRA
//!   1994, pp. 1608–1613 (kinematics and dynamics), and Wang & Chen, IEEE Trans. RA 7(4) 1991
//!   (joint limits); for the Stanford arm: Stanford AIM-177, fig. 2.3 (kinematics) and
//!   R. P. Paul, "Robot Manipulators: Mathematics, Programming and Control", MIT Press 1981,
//!   tables 6.5 and 6.6 (dynamics).
//! - Franka Emika Panda: kinematics (modified DH, Craig) from Franka Emika's documentation of
//!   the robot's DH frames; masses, centres of mass and inertia tensors from C. Gaz,
//!   M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic Identification of the
//!   Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based
//!   Optimization", IEEE Robotics and Automation Letters 4(4), 2019, supplementary material,
//!   tables VIII–IX. The Toolbox's DH `Panda.py` (1.5.0) carries the same numbers; see
//!   [`PANDA`] for the one place where its frames differ from these.
//!
//! Every table below reproduces the Toolbox model bit for bit except where a doc comment
//! says otherwise, so that robodyn agrees with the Toolbox's `fkine`, `jacob0`, `rne`,
//! `inertia`, `coriolis` and `gravload` to rounding error (`tests/python/test_toolbox.py`).

use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// One degree in radians (`pi / 180`, as the Toolbox computes it).
const DEG: f64 = PI / 180.0;
/// One inch in metres.
const INCH: f64 = 0.0254;

/// One DH row with its link's inertial and drive parameters, SI units.
/// `sigma`: 0 revolute, 1 prismatic. `theta`/`d`: the fixed one of the pair (the joint variable's
/// entry holds 0). `offset`: joint-variable offset. `com`: centre of mass in the link frame.
/// `inertia`: [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] about the COM, link axes. `jm`: motor inertia (kg m²),
/// `gear`: gear ratio, `b`: viscous friction (motor side, as in the Toolbox), `tc`: Coulomb friction [Tc+, Tc-] (motor side),
/// `qlim`: [lower, upper].
pub(crate) struct DhRow {
    pub a: f64,
    pub alpha: f64,
    pub d: f64,
    pub theta: f64,
    pub offset: f64,
    pub sigma: u8,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
    pub jm: f64,
    pub gear: f64,
    pub b: f64,
    pub tc: [f64; 2],
    pub qlim: [f64; 2],
}

/// Unimation Puma 560, standard DH, Corke's model (Toolbox `Puma560.py`).
///
/// - No base or tool transform (both identity in the Toolbox). The 26.45-inch pedestal, from
///   the mounting surface to the shoulder axis, is in `d1 = 26.45 in = 0.67183 m`; the
///   MATLAB Toolbox's `mdl_puma560` had `d1 = 0`, so its z-coordinates are 0.67183 m lower.
/// - `d3 = 0.15005 m` (Corke's 1995 correction of the shoulder offset).
/// - Link 1 has mass 0 but a rotational inertia `Iyy = 0.35` (Armstrong found no mass for it;
///   only its inertia about the waist axis, which is y₁, matters).
/// - The inertia tensors of links 1 (`[0, 0.35, 0]`) and 3 (`Iyy = 0.086 > Ixx + Izz = 0.0785`)
///   violate the triangle inequality: they are not the inertia of any physical body.
/// - Gear ratios of joints 1 and 3 are negative, as published (the motor turns the other way).
///   Only G² (reflected inertia, `G²·Jm = 0.784`, `2.325`, `0.577`, `0.191`, `0.171`, `0.194`
///   kg·m²) and |G| (friction) enter the dynamics.
/// - Friction is motor-side: the joint-side viscous coefficient is `G²·b`, the joint-side
///   Coulomb torque `|G|·tc[0]` for q̇ > 0 and `|G|·tc[1]` for q̇ < 0 (`tc[1]` is negative).
///   The Toolbox's `rne` includes this friction (opposing motion, so it adds to the required
///   torque); its `inertia`, `coriolis` and `gravload` do not.
pub(crate) const PUMA560: [DhRow; 6] = [
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 26.45 * INCH,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.0,
        com: [0.0, 0.0, 0.0],
        inertia: [0.0, 0.35, 0.0, 0.0, 0.0, 0.0],
        jm: 200e-6,
        gear: -62.6111,
        b: 1.48e-3,
        tc: [0.395, -0.435],
        qlim: [-160.0 * DEG, 160.0 * DEG],
    },
    DhRow {
        a: 0.4318,
        alpha: 0.0,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 17.4,
        com: [-0.3638, 0.006, 0.2275],
        inertia: [0.13, 0.524, 0.539, 0.0, 0.0, 0.0],
        jm: 200e-6,
        gear: 107.815,
        b: 0.817e-3,
        tc: [0.126, -0.071],
        qlim: [-45.0 * DEG, 225.0 * DEG],
    },
    DhRow {
        a: 0.0203,
        alpha: -FRAC_PI_2,
        d: 0.15005,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 4.8,
        com: [-0.0203, -0.0141, 0.070],
        inertia: [0.066, 0.086, 0.0125, 0.0, 0.0, 0.0],
        jm: 200e-6,
        gear: -53.7063,
        b: 1.38e-3,
        tc: [0.132, -0.105],
        qlim: [-225.0 * DEG, 45.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.4318,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.82,
        com: [0.0, 0.019, 0.0],
        inertia: [1.8e-3, 1.3e-3, 1.8e-3, 0.0, 0.0, 0.0],
        jm: 33e-6,
        gear: 76.0364,
        b: 71.2e-6,
        tc: [11.2e-3, -16.9e-3],
        qlim: [-110.0 * DEG, 170.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.34,
        com: [0.0, 0.0, 0.0],
        inertia: [0.3e-3, 0.4e-3, 0.3e-3, 0.0, 0.0, 0.0],
        jm: 33e-6,
        gear: 71.923,
        b: 82.6e-6,
        tc: [9.26e-3, -14.5e-3],
        qlim: [-100.0 * DEG, 100.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.09,
        com: [0.0, 0.0, 0.032],
        inertia: [0.15e-3, 0.15e-3, 0.04e-3, 0.0, 0.0, 0.0],
        jm: 33e-6,
        gear: 76.686,
        b: 36.7e-6,
        tc: [3.96e-3, -10.5e-3],
        qlim: [-266.0 * DEG, 266.0 * DEG],
    },
];

/// Puma 560 zero configuration `qz`: the arm in an "L" shape, upper arm horizontal along x.
pub const PUMA560_QZ: [f64; 6] = [0.0; 6];
/// Puma 560 "ready" configuration `qr`: the arm straight up.
pub const PUMA560_QR: [f64; 6] = [0.0, FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0];
/// Puma 560 nominal table-top picking configuration `qn` (non-singular).
pub const PUMA560_QN: [f64; 6] = [0.0, FRAC_PI_4, -PI, 0.0, FRAC_PI_4, 0.0];
/// Puma 560 "stretch" configuration `qs`: the arm straight out along x.
pub const PUMA560_QS: [f64; 6] = [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0];

/// Stanford arm (Scheinman), standard DH, joint 3 prismatic (Toolbox `Stanford.py`).
///
/// - No base or tool transform.
/// - Joint 3 is prismatic: `theta3 = -pi/2` is fixed and `d3` is the joint variable, limited to
///   12–50 in (0.3048–1.27 m).
/// - Gear ratios are not known; the published armature inertia is already reflected to the
///   joint, so `gear = 1` and `jm` is the reflected inertia. No friction.
/// - Taken verbatim from the Toolbox, oddities included: the centres of mass of links 2, 3, 5
///   and 6 (`-1.054`, `-6.447`, `0.566`, `1.554` m) cannot be metres for an arm this size (Paul's
///   table is evidently in other units), `a3 = 0.0203` m equals the Puma's `a3`, and link 5's
///   inertia `[0.003, 0.0004, 0]` violates the triangle inequality. Kept so that robodyn and
///   the Toolbox describe the same model.
pub(crate) const STANFORD: [DhRow; 6] = [
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.412,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 9.29,
        com: [0.0, 0.0175, -0.1105],
        inertia: [0.276, 0.255, 0.071, 0.0, 0.0, 0.0],
        jm: 0.953,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-170.0 * DEG, 170.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.154,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 5.01,
        com: [0.0, -1.054, 0.0],
        inertia: [0.108, 0.018, 0.100, 0.0, 0.0, 0.0],
        jm: 2.193,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-170.0 * DEG, 170.0 * DEG],
    },
    DhRow {
        a: 0.0203,
        alpha: 0.0,
        d: 0.0,
        theta: -FRAC_PI_2,
        offset: 0.0,
        sigma: 1,
        mass: 4.25,
        com: [0.0, 0.0, -6.447],
        inertia: [2.51, 2.51, 0.006, 0.0, 0.0, 0.0],
        jm: 0.782,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [12.0 * INCH, (12.0 + 38.0) * INCH],
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 1.08,
        com: [0.0, 0.092, -0.054],
        inertia: [0.002, 0.001, 0.001, 0.0, 0.0, 0.0],
        jm: 0.106,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-170.0 * DEG, 170.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.630,
        com: [0.0, 0.566, 0.003],
        inertia: [0.003, 0.0004, 0.0, 0.0, 0.0, 0.0],
        jm: 0.097,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-90.0 * DEG, 90.0 * DEG],
    },
    DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.51,
        com: [0.0, 0.0, 1.554],
        inertia: [0.013, 0.013, 0.0003, 0.0, 0.0, 0.0],
        jm: 0.020,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-170.0 * DEG, 170.0 * DEG],
    },
];

/// Stanford arm zero configuration `qz` (the Toolbox's `qr` is the same). Note that its
/// `d3 = 0` lies below the prismatic joint's lower limit of 0.3048 m.
pub const STANFORD_QZ: [f64; 6] = [0.0; 6];

/// Franka Emika Panda, modified DH (Craig), frames as in Franka Emika's documentation and in
/// Gaz et al. 2019; inertial parameters identified by Gaz et al. (see the module doc).
///
/// - Frame 7 is Franka's joint-7 frame (`d7 = 0`), in which Gaz et al. give link 7's centre of
///   mass (`z = 0.061597` m). The flange is a further fixed `Trans_z(PANDA_FLANGE_D)`.
///   The Toolbox's `Panda.py` instead folds the flange into the last row (`d7 = 0.107`) and
///   shifts link 7's centre of mass to match (`z = -0.045403`); the two models are the same
///   body and give identical joint-space dynamics, tool pose and Jacobian, but the Toolbox's
///   last link frame is our flange frame.
/// - The Toolbox's model has a tool transform `Trans_z(0.103)·Rot_z(-pi/4)` after its flange:
///   the Franka Hand's fingertip centre ([`PANDA_HAND_D`], [`PANDA_HAND_ROTZ`]). To reproduce
///   its `fkine`/`jacob0`, `models::panda()` uses the tool
///   `Trans_z(PANDA_FLANGE_D)·Trans_z(PANDA_HAND_D)·Rot_z(PANDA_HAND_ROTZ)`.
/// - No base transform. No motor inertia or gear data (Gaz et al. identify link-side
///   dynamics, so `jm = 0`, `gear = 1`); their friction model is a sigmoid
///   `φ1/(1+exp(-φ2(q̇+φ3))) - φ1/(1+exp(-φ2 φ3))`, which does not fit `b`/`tc`, so friction is 0.
/// - Joint limits from Franka Emika's datasheet (joint 4 is always negative, joint 6 almost
///   always positive).
pub(crate) const PANDA: [DhRow; 7] = [
    DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.333,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 4.970684,
        com: [3.875e-03, 2.081e-03, 0.0],
        inertia: [
            7.0337e-01,
            7.0661e-01,
            9.1170e-03,
            -1.3900e-04,
            1.9169e-02,
            6.7720e-03,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-2.8973, 2.8973],
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 0.646926,
        com: [-3.141e-03, -2.872e-02, 3.495e-03],
        inertia: [
            7.9620e-03,
            2.8110e-02,
            2.5995e-02,
            -3.9250e-03,
            7.0400e-04,
            1.0254e-02,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-1.7628, 1.7628],
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.316,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 3.228604,
        com: [2.7518e-02, 3.9252e-02, -6.6502e-02],
        inertia: [
            3.7242e-02,
            3.6155e-02,
            1.0830e-02,
            -4.7610e-03,
            -1.2805e-02,
            -1.1396e-02,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-2.8973, 2.8973],
    },
    DhRow {
        a: 0.0825,
        alpha: FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 3.587895,
        com: [-5.317e-02, 1.04419e-01, 2.7454e-02],
        inertia: [
            2.5853e-02,
            1.9552e-02,
            2.8323e-02,
            7.7960e-03,
            8.6410e-03,
            -1.3320e-03,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-3.0718, -0.0698],
    },
    DhRow {
        a: -0.0825,
        alpha: -FRAC_PI_2,
        d: 0.384,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 1.225946,
        com: [-1.1953e-02, 4.1065e-02, -3.8437e-02],
        inertia: [
            3.5549e-02,
            2.9474e-02,
            8.6270e-03,
            -2.1170e-03,
            2.2900e-04,
            -4.0370e-03,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-2.8973, 2.8973],
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 1.666555,
        com: [6.0149e-02, -1.4117e-02, -1.0517e-02],
        inertia: [
            1.9640e-03,
            4.3540e-03,
            5.4330e-03,
            1.0900e-04,
            3.4100e-04,
            -1.1580e-03,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-0.0175, 3.7525],
    },
    DhRow {
        a: 0.088,
        alpha: FRAC_PI_2,
        d: 0.0,
        theta: 0.0,
        offset: 0.0,
        sigma: 0,
        mass: 7.35522e-01,
        com: [1.0517e-02, -4.252e-03, 6.1597e-02],
        inertia: [
            1.2516e-02,
            1.0027e-02,
            4.8150e-03,
            -4.2800e-04,
            -7.4100e-04,
            -1.1960e-03,
        ],
        jm: 0.0,
        gear: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
        qlim: [-2.8973, 2.8973],
    },
];

/// Panda flange: the fixed `Trans_z(0.107 m)` from frame 7 to the flange frame (Franka's
/// "F" frame). Part of `models::panda()`'s tool transform, see [`PANDA`].
pub(crate) const PANDA_FLANGE_D: f64 = 0.107;
/// Panda hand: `Trans_z(0.103 m)` from the flange to the Franka Hand's fingertip centre, as in
/// the Toolbox's tool transform.
pub(crate) const PANDA_HAND_D: f64 = 0.103;
/// Panda hand: the fingertip frame is turned `-pi/4` about z relative to the flange
/// (Toolbox tool transform `Trans_z(0.103)·Rot_z(-pi/4)`).
pub(crate) const PANDA_HAND_ROTZ: f64 = -FRAC_PI_4;

/// Panda zero configuration `qz` (outside joint 4's limits: the Toolbox defines it anyway).
pub const PANDA_QZ: [f64; 7] = [0.0; 7];
/// Panda "ready" configuration `qr`.
pub const PANDA_QR: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, FRAC_PI_4];

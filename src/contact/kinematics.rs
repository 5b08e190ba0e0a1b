//! The contact Jacobian J_c, the drift γ = J̇_c v and the Baumgarte position error of a set
//! of contacts.

use super::{Contact, ContactKind, Multibody};
use crate::algorithms::forward_kinematics::{joint_poses_unchecked, link_pose_from_joints};
use crate::algorithms::inverse_kinematics::rotation_log;
use crate::algorithms::rnea::{
    local_poses_unchecked, rnea_forward_from, world_poses_from_local, Root,
};
use crate::error::Result;
use crate::model::JointKind;
use crate::spatial::{skew, Motion, Pose, Vec3};
use crate::workspace::Workspace;

/// The world pose of the frame `placement` of link `link`.
fn frame_pose<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    q: &[f64],
    link: usize,
    placement: &Pose,
) -> Result<Pose> {
    Ok(robot.link_pose(ws, q, link)? * *placement)
}

/// Adds `sign` × the 6 × nv world Jacobian (row-major, [v; ω]) of the point of frame
/// `placement` of `link` to the first `rows` rows of `out`, from the joint poses in
/// `ws.o_m_i` (tree base frame) and the base pose: a revolute joint with axis z through o
/// moves the point p at z × (p − o), a prismatic one along z; a floating base at
/// [R_b  −R_b[p]ₓ; 0  R_b] (p in the base frame).
#[allow(clippy::too_many_arguments)]
fn add_frame_jacobian<R: Multibody>(
    robot: &R,
    ws: &Workspace,
    base: &Pose,
    link: usize,
    placement: &Pose,
    rows: usize,
    sign: f64,
    out: &mut [f64],
) {
    let (tree, nv) = (robot.tree(), robot.nv());
    let offset = nv - tree.n();
    let l = &tree.links()[link];
    let local = link_pose_from_joints(tree, ws, link) * (*placement);
    let p = local.trans;
    let mut put = |r: usize, c: usize, x: f64| out[r * nv + c] += sign * x;
    if offset > 0 {
        let lin = base.rot * -skew(&p);
        for r in 0..3 {
            for k in 0..3 {
                put(r, k, base.rot[(r, k)]);
                put(r, 3 + k, lin[(r, k)]);
                if rows == 6 {
                    put(3 + r, 3 + k, base.rot[(r, k)]);
                }
            }
        }
    }
    for j in tree.supporting_joints(l.joint) {
        let joint = &tree.joints()[j];
        let pose = &ws.o_m_i[j];
        let z = joint.axis_in(pose);
        let (v, w) = match joint.kind {
            JointKind::Revolute => (z.cross(&(p - pose.trans)), z),
            _ => (z, Vec3::zeros()),
        };
        let (v, w) = (base.rot * v, base.rot * w);
        for r in 0..3 {
            put(r, offset + j, v[r]);
            if rows == 6 {
                put(3 + r, offset + j, w[r]);
            }
        }
    }
}

/// The deepest velocity coordinate that moves `link` (its joint's, the base's last for a
/// link fixed to a floating base, `usize::MAX` for one fixed to the world): the link's
/// Jacobian columns are zero outside it and its ancestors.
pub(super) fn carrying_coordinate<R: Multibody>(robot: &R, link: usize) -> usize {
    let tree = robot.tree();
    let offset = robot.nv() - tree.n();
    match tree.links()[link].joint {
        Some(j) => offset + j,
        None => offset.wrapping_sub(1),
    }
}

/// For each velocity coordinate i, the rows [lo, hi) of J_c (`contacts` in order) outside
/// which column i of J_c may be nonzero, for the coordinates of i's subtree as well (empty
/// when hi ≤ lo): a contact's rows reach only the coordinates that carry its links, the
/// base's and those of the joints supporting them. `parents` are the velocity parents
/// ([`Multibody::velocity_parents_into`]).
pub(super) fn jacobian_supports<R: Multibody>(
    robot: &R,
    contacts: &[Contact],
    parents: &[usize],
    out: &mut Vec<(usize, usize)>,
) {
    out.clear();
    out.resize(robot.nv(), (usize::MAX, 0));
    let mut row = 0;
    for c in contacts {
        let end = row + c.kind.rows();
        for link in std::iter::once(c.link).chain(c.other) {
            let mut k = carrying_coordinate(robot, link);
            while k != usize::MAX {
                let r = &mut out[k];
                *r = (r.0.min(row), r.1.max(end));
                k = parents[k];
            }
        }
        row = end;
    }
}

/// J_c (m × nv, row-major) of `contacts` into `out`, from one pass of joint poses.
pub fn contact_jacobian_into<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    q: &[f64],
    contacts: &[Contact],
    out: &mut [f64],
) {
    let nv = robot.nv();
    joint_poses_unchecked(robot.tree(), ws, robot.joint_part(q));
    let base = robot.base_pose(q);
    out.fill(0.0);
    let mut row = 0;
    for c in contacts {
        let rows = c.kind.rows();
        let block = &mut out[row * nv..(row + rows) * nv];
        add_frame_jacobian(robot, ws, &base, c.link, &c.placement, rows, 1.0, block);
        if let Some(other) = c.other {
            let placement = c.other_placement.unwrap_or(Pose::IDENTITY);
            add_frame_jacobian(robot, ws, &base, other, &placement, rows, -1.0, block);
        }
        row += rows;
    }
}

/// The bodies' velocities and accelerations at q̈ = 0 without gravity (`ws.v`, `ws.a`,
/// joint frames) and the joint poses in the tree's base frame (`ws.o_m_i`).
fn velocity_product_motions<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    q: &[f64],
    v: &[f64],
) -> Option<Motion> {
    let tree = robot.tree();
    let (qj, vj) = (robot.joint_part(q), robot.joint_velocity(v));
    local_poses_unchecked(tree, ws, qj);
    let zeros = std::mem::take(&mut ws.zeros_nv);
    let base = robot.base_twist(v);
    let zero_g = Vec3::zeros();
    let root = match &base {
        Some(v0) => Root::Moving(v0, &Motion::ZERO),
        None => Root::Fixed(&zero_g),
    };
    rnea_forward_from(
        tree, &ws.li_m_i, vj, &zeros, root, &mut ws.v, &mut ws.a, &mut ws.f,
    );
    ws.zeros_nv = zeros;
    world_poses_from_local(tree, ws);
    base
}

/// The classical acceleration (linear, angular; world axes) at q̈ = 0 of the frame
/// `placement` of `link`, after [`velocity_product_motions`] (`root_acc` zero) or after
/// the RNEA's forward pass with gravity as a base acceleration (`root_acc` = the base's
/// (0, −g) in its frame; the result then lacks the uniform −g, which the caller adds back).
#[allow(clippy::too_many_arguments)]
fn frame_drift<R: Multibody>(
    robot: &R,
    ws: &Workspace,
    base_pose: &Pose,
    base: &Option<Motion>,
    root_acc: &Motion,
    link: usize,
    placement: &Pose,
) -> (Vec3, Vec3) {
    let tree = robot.tree();
    let l = &tree.links()[link];
    let local = l.placement * *placement;
    let r = local.trans;
    let (v, a, rot) = match (l.joint, base) {
        (Some(i), _) => (ws.v[i], ws.a[i], base_pose.rot * ws.o_m_i[i].rot),
        (None, Some(v0)) => (*v0, *root_acc, base_pose.rot),
        (None, None) => (Motion::ZERO, *root_acc, base_pose.rot),
    };
    // v_p = v + ω × r, a_p = a + α × r + ω × v_p (the body's frame).
    let vp = v.lin + v.ang.cross(&r);
    let ap = a.lin + a.ang.cross(&r) + v.ang.cross(&vp);
    (rot * ap, rot * a.ang)
}

/// γ = J̇_c v (m values) of `contacts` into `out`.
pub fn contact_drift_into<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    q: &[f64],
    v: &[f64],
    contacts: &[Contact],
    out: &mut [f64],
) {
    let base = velocity_product_motions(robot, ws, q, v);
    drifts(
        robot,
        ws,
        q,
        &base,
        &Motion::ZERO,
        &Vec3::zeros(),
        contacts,
        out,
    );
}

/// γ = J̇_c v of `contacts` after the bias RNEA at (q, v) (`ws.v`, `ws.a` with gravity as a
/// base acceleration) and the joint poses (`ws.o_m_i`): the velocity products are those of
/// the bias pass, and the gravity it adds to every acceleration is taken back out.
pub fn contact_drift_after_bias<R: Multibody>(
    robot: &R,
    ws: &Workspace,
    q: &[f64],
    v: &[f64],
    contacts: &[Contact],
    out: &mut [f64],
) {
    let base_pose = robot.base_pose(q);
    let g = robot.tree().gravity();
    let root_acc = Motion::new(Vec3::zeros(), -(base_pose.rot.transpose() * g));
    drifts(
        robot,
        ws,
        q,
        &robot.base_twist(v),
        &root_acc,
        &g,
        contacts,
        out,
    );
}

#[allow(clippy::too_many_arguments)]
fn drifts<R: Multibody>(
    robot: &R,
    ws: &Workspace,
    q: &[f64],
    base: &Option<Motion>,
    root_acc: &Motion,
    gravity: &Vec3,
    contacts: &[Contact],
    out: &mut [f64],
) {
    let base_pose = robot.base_pose(q);
    let mut row = 0;
    for c in contacts {
        let (mut lin, mut ang) =
            frame_drift(robot, ws, &base_pose, base, root_acc, c.link, &c.placement);
        if let Some(other) = c.other {
            let placement = c.other_placement.unwrap_or(Pose::IDENTITY);
            let (l2, a2) = frame_drift(robot, ws, &base_pose, base, root_acc, other, &placement);
            lin -= l2;
            ang -= a2;
        } else {
            lin += gravity;
        }
        out[row..row + 3].copy_from_slice(lin.as_slice());
        if c.kind == ContactKind::Frame {
            out[row + 3..row + 6].copy_from_slice(ang.as_slice());
        }
        row += c.kind.rows();
    }
}

/// The position error e (m values) of `contacts` for Baumgarte stabilisation: the frame's
/// offset from its target (the other link's frame, or `other_placement` in the world, or
/// none: zero), [p − p*; log(R R*ᵀ)] in world axes.
pub fn contact_error_into<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    q: &[f64],
    contacts: &[Contact],
    out: &mut [f64],
) -> Result<()> {
    let mut row = 0;
    for c in contacts {
        let rows = c.kind.rows();
        let target = match (c.other, c.other_placement) {
            (Some(other), p) => Some(frame_pose(
                robot,
                ws,
                q,
                other,
                &p.unwrap_or(Pose::IDENTITY),
            )?),
            (None, Some(p)) => Some(p),
            (None, None) => None,
        };
        match target {
            None => out[row..row + rows].fill(0.0),
            Some(t) => {
                let pose = frame_pose(robot, ws, q, c.link, &c.placement)?;
                out[row..row + 3].copy_from_slice((pose.trans - t.trans).as_slice());
                if c.kind == ContactKind::Frame {
                    let w = rotation_log(&(pose.rot * t.rot.transpose()));
                    out[row + 3..row + 6].copy_from_slice(w.as_slice());
                }
            }
        }
        row += rows;
    }
    Ok(())
}

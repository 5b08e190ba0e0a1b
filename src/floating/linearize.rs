//! The continuous-time linearization of a floating robot's dynamics on the tangent space:
//! δẋ = A δx + B δτ for x = (q, v), q perturbed as q ⊕ δq.
//!
//! The velocity rows are forward dynamics' derivatives ([`FloatingRobot::aba_derivatives_into`]):
//! δv̇ = F_q δq + F_v δv + H⁻¹ δτ. The configuration rows follow from q̇ = q·v on the
//! group: for q(t) = q̄(t) ⊕ δ(t), q̄̇ = q̄·v̄ and q̇ = q·v give, to first order,
//!
//!   δ̇ = δv − ad_v̄ δ,   ad_V = \[\[ω×, v×\], \[0, ω×\]\] for the free joint's V = \[v; ω\],
//!
//! (the tangent moved by the base's own twist; Bullo & Lewis 2005, §4.3), δ̇ = δv on the
//! joints. So A = \[\[−ad, 1\], \[F_q, F_v\]\] and B = \[\[0\], \[H⁻¹\]\]. One step of semi-implicit
//! Euler of length h has A_d = 1 + hA + O(h²).

use super::configuration::check_room;
use super::free_joint::NV;
use super::FloatingRobot;
use crate::error::{check_output, Result};
use crate::spatial::skew;
use crate::spatial::Vec3;
use crate::workspace::Workspace;
use nalgebra::DMatrix;

impl FloatingRobot {
    /// (A, B) of the module docs at (q, v, τ): A 2nv × 2nv and B 2nv × nv, row-major into
    /// `a_out` and `b_out`, rows and columns \[δq; δv\] (δq in the tangent space at q).
    pub fn linearize_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        a_out: &mut [f64],
        b_out: &mut [f64],
    ) -> Result<()> {
        let nv = self.nv();
        let w = 2 * nv;
        check_room(a_out, w * w)?;
        check_room(b_out, w * nv)?;
        let parts = self.take_aba_partials(ws, q, v, tau)?;
        {
            let (fq, rest) = parts.split_at(nv * nv);
            let (fv, minv) = rest.split_at(nv * nv);
            let (top, bottom) = a_out[..w * w].split_at_mut(nv * w);
            let (b_top, b_bottom) = b_out[..w * nv].split_at_mut(nv * nv);
            top.fill(0.0);
            b_top.fill(0.0);
            for r in 0..nv {
                top[r * w + nv + r] = 1.0;
                let row = &mut bottom[r * w..(r + 1) * w];
                row[..nv].copy_from_slice(&fq[r * nv..(r + 1) * nv]);
                row[nv..].copy_from_slice(&fv[r * nv..(r + 1) * nv]);
            }
            b_bottom.copy_from_slice(minv);
            let (lin, ang) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
            let (wx, vx) = (skew(&ang), skew(&lin));
            for r in 0..3 {
                for c in 0..3 {
                    top[r * w + c] = -wx[(r, c)];
                    top[r * w + 3 + c] = -vx[(r, c)];
                    top[(3 + r) * w + 3 + c] = -wx[(r, c)];
                }
            }
            debug_assert_eq!(NV, 6);
        }
        ws.floating_partials = parts;
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        check_output("linearize", &a_out[..w * w], &inputs)?;
        check_output("linearize", &b_out[..w * nv], &inputs)
    }

    /// (A, B), 2nv × 2nv and 2nv × nv; see [`FloatingRobot::linearize_into`].
    pub fn linearize(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let nv = self.nv();
        let (mut a, mut b) = (vec![0.0; 4 * nv * nv], vec![0.0; 2 * nv * nv]);
        self.linearize_into(&mut self.workspace(), q, v, tau, &mut a, &mut b)?;
        Ok((
            DMatrix::from_row_slice(2 * nv, 2 * nv, &a),
            DMatrix::from_row_slice(2 * nv, nv, &b),
        ))
    }
}

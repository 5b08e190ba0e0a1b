//! Contacts on `Robot` and `FloatingRobot`: contact Jacobians and drifts, constrained and
//! impulse dynamics, inverse dynamics with contacts.

use super::arrays::{pose_arg, split_parts, States};
use super::floating::PyFloatingRobot;
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::contact::{rows_of, ConstrainedDynamics, Contact, ContactKind, Multibody};
use robodyn::{Robot, Workspace};
use std::sync::Mutex;

thread_local! {
    /// Each thread's contact solver: its buffers are sized once per robot and contact set.
    static SOLVER: std::cell::RefCell<ConstrainedDynamics> =
        std::cell::RefCell::new(ConstrainedDynamics::new());
}

/// `f` with this thread's contact solver.
fn with_solver<T>(f: impl FnOnce(&mut ConstrainedDynamics) -> T) -> T {
    SOLVER.with(|s| f(&mut s.borrow_mut()))
}

/// The contacts of a Python sequence of `robodyn.Contact` (anything with the attributes
/// link, kind, placement, other, other_placement), errors naming `contacts[k]`.
pub(crate) fn contacts_arg(robot: &Robot, contacts: &Bound<'_, PyAny>) -> PyResult<Vec<Contact>> {
    let items: Vec<Bound<'_, PyAny>> = contacts
        .try_iter()
        .map_err(|_| PyValueError::new_err("contacts: expected a sequence of robodyn.Contact"))?
        .collect::<PyResult<_>>()?;
    let mut out = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        let name = format!("contacts[{k}]");
        let attr = |a: &str| {
            item.getattr(a).map_err(|_| {
                PyValueError::new_err(format!(
                    "{name}: expected a robodyn.Contact, got {}",
                    item.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })
        };
        let link_of = |v: Bound<'_, PyAny>, what: &str| -> PyResult<usize> {
            let s: String = v.extract().map_err(|_| {
                PyValueError::new_err(format!("{name}: {what} must be a link name"))
            })?;
            robot
                .link_index(&format!("{name}.{what}"), &s)
                .map_err(to_py_err)
        };
        let link = link_of(attr("link")?, "link")?;
        let kind: String = attr("kind")?.extract()?;
        let kind = ContactKind::parse(&format!("{name}.kind"), &kind).map_err(to_py_err)?;
        let placement = pose_arg(&format!("{name}.placement"), Some(&attr("placement")?))?
            .unwrap_or(robodyn::Pose::IDENTITY);
        let other = attr("other")?;
        let other = if other.is_none() {
            None
        } else {
            Some(link_of(other, "other")?)
        };
        let other_placement = pose_arg(
            &format!("{name}.other_placement"),
            Some(&attr("other_placement")?),
        )?;
        out.push(Contact {
            link,
            kind,
            placement,
            other,
            other_placement,
        });
    }
    rows_of(robot, &out).map_err(to_py_err)?;
    Ok(out)
}

fn pair(v: Option<(f64, f64)>) -> (f64, f64) {
    v.unwrap_or((0.0, 0.0))
}

/// Splits rows [a | b] of an (…, wa + wb) array into two arrays.
fn split<'py>(
    py: Python<'py>,
    joined: Bound<'py, PyArrayDyn<f64>>,
    wa: usize,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = py;
    let a = joined.call_method1(
        "__getitem__",
        ((
            pyo3::types::PyEllipsis::get(py),
            pyo3::types::PySlice::new(py, 0, wa as isize, 1),
        ),),
    )?;
    let b = joined.call_method1(
        "__getitem__",
        ((
            pyo3::types::PyEllipsis::get(py),
            pyo3::types::PySlice::new(py, wa as isize, isize::MAX, 1),
        ),),
    )?;
    Ok((a.call_method0("copy")?, b.call_method0("copy")?))
}

/// The contact methods, for any robot kind.
pub(crate) struct Contacts<'a, R: Multibody + Sync> {
    pub robot: &'a R,
    pub ws: &'a Mutex<Workspace>,
}

impl<'a, R: Multibody + Sync> Contacts<'a, R> {
    fn widths(&self) -> (usize, usize) {
        (self.robot.nq(), self.robot.nv())
    }

    pub fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq)])?;
        let views = states.all_views();
        let r = self.robot;
        states.run(
            py,
            r.tree(),
            self.ws,
            "contact_jacobian",
            &[m, nv],
            |ws, k, out| {
                out.copy_from_slice(&ConstrainedDynamics::new().jacobian(
                    r,
                    ws,
                    views[0].row(k),
                    &cs,
                )?);
                Ok(())
            },
        )
    }

    pub fn drift<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq), ("v", v, nv)])?;
        let views = states.all_views();
        let r = self.robot;
        states.run(
            py,
            r.tree(),
            self.ws,
            "contact_acceleration_bias",
            &[m],
            |ws, k, out| {
                out.copy_from_slice(&ConstrainedDynamics::new().drift(
                    r,
                    ws,
                    views[0].row(k),
                    views[1].row(k),
                    &cs,
                )?);
                Ok(())
            },
        )
    }

    #[allow(clippy::too_many_arguments)]
    pub fn forward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
        baumgarte: Option<(f64, f64)>,
        damping: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq), ("v", v, nv), ("tau", tau, nv)])?;
        let views = states.all_views();
        let (r, gains) = (self.robot, pair(baumgarte));
        let joined = states.run(
            py,
            r.tree(),
            self.ws,
            "constrained_dynamics",
            &[nv + m],
            |ws, k, out| {
                let (qdd, forces) = out.split_at_mut(nv);
                with_solver(|s| {
                    s.forward_into(
                        r,
                        ws,
                        views[0].row(k),
                        views[1].row(k),
                        views[2].row(k),
                        &cs,
                        gains,
                        damping,
                        qdd,
                        forces,
                    )
                })
            },
        )?;
        split(py, joined, nv)
    }

    /// The derivatives of constrained forward dynamics, joined per state as
    /// [∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ (nv × nv each), ∂f/∂q, ∂f/∂v, ∂f/∂τ (m × nv each)], row-major.
    #[allow(clippy::too_many_arguments)]
    pub fn derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
        baumgarte: Option<(f64, f64)>,
        damping: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq), ("v", v, nv), ("tau", tau, nv)])?;
        let rows = states.rows;
        let views = states.all_views();
        let (r, gains) = (self.robot, pair(baumgarte));
        let per = 3 * nv * nv + 3 * m * nv;
        let joined = states.run(
            py,
            r.tree(),
            self.ws,
            "constrained_dynamics_derivatives",
            &[per],
            |ws, k, out| {
                with_solver(|s| {
                    s.derivatives_into(
                        r,
                        ws,
                        views[0].row(k),
                        views[1].row(k),
                        views[2].row(k),
                        &cs,
                        gains,
                        damping,
                        out,
                    )
                })
            },
        )?;
        split_parts(
            py,
            joined,
            rows,
            &[
                &[nv, nv],
                &[nv, nv],
                &[nv, nv],
                &[m, nv],
                &[m, nv],
                &[m, nv],
            ],
        )
    }

    pub fn impulse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v_minus: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
        restitution: f64,
        damping: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq), ("v_minus", v_minus, nv)])?;
        let views = states.all_views();
        let r = self.robot;
        let joined = states.run(
            py,
            r.tree(),
            self.ws,
            "impulse_dynamics",
            &[nv + m],
            |ws, k, out| {
                let (v_plus, impulses) = out.split_at_mut(nv);
                with_solver(|s| {
                    s.impulse_into(
                        r,
                        ws,
                        views[0].row(k),
                        views[1].row(k),
                        &cs,
                        restitution,
                        damping,
                        v_plus,
                        impulses,
                    )
                })
            },
        )?;
        split(py, joined, nv)
    }

    #[allow(clippy::too_many_arguments)]
    pub fn inverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        contacts: &Bound<'py, PyAny>,
        unactuated: Vec<usize>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let cs = contacts_arg(self.robot.tree(), contacts)?;
        let m = rows_of(self.robot.tree(), &cs).map_err(to_py_err)?;
        let (nq, nv) = self.widths();
        let states = States::read_widths(&[("q", q, nq), ("v", v, nv), ("qdd", qdd, nv)])?;
        let views = states.all_views();
        let r = self.robot;
        let joined = states.run(
            py,
            r.tree(),
            self.ws,
            "inverse_dynamics_with_contacts",
            &[nv + m + 1],
            |ws, k, out| {
                let (tau, f, res) = with_solver(|s| {
                    s.inverse(
                        r,
                        ws,
                        views[0].row(k),
                        views[1].row(k),
                        views[2].row(k),
                        &cs,
                        &unactuated,
                    )
                })?;
                out[..nv].copy_from_slice(&tau);
                out[nv..nv + m].copy_from_slice(&f);
                out[nv + m] = res;
                Ok(())
            },
        )?;
        let (tau, rest) = split(py, joined, nv)?;
        let rest = rest.cast_into::<PyArrayDyn<f64>>()?;
        let (f, res) = split(py, rest, m)?;
        let res = res.call_method1("__getitem__", ((pyo3::types::PyEllipsis::get(py), 0),))?;
        Ok((tau, f, res))
    }
}

/// The unactuated velocity indices of `actuated` (a boolean mask of nv, or None: `default`).
fn unactuated(
    actuated: Option<&Bound<'_, PyAny>>,
    nv: usize,
    default: Vec<usize>,
) -> PyResult<Vec<usize>> {
    let Some(a) = actuated.filter(|a| !a.is_none()) else {
        return Ok(default);
    };
    let mask: Vec<bool> = a.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "actuated: expected {nv} booleans (one per velocity coordinate)"
        ))
    })?;
    if mask.len() != nv {
        return Err(PyValueError::new_err(format!(
            "actuated: expected {nv} booleans (one per velocity coordinate), got {}",
            mask.len()
        )));
    }
    Ok(mask
        .iter()
        .enumerate()
        .filter(|(_, &a)| !a)
        .map(|(i, _)| i)
        .collect())
}

macro_rules! contact_methods {
    ($class:ty, $robot:ident, $default_unactuated:expr) => {
        #[pymethods]
        impl $class {
            /// J_c (m × nv): the contacts' velocity rows, world axes at each contact point,
            /// linear before angular, in contact order (a loop closure: relative to `other`).
            fn contact_jacobian<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                let $robot = self;
                Contacts {
                    robot: $robot.multibody(),
                    ws: $robot.workspace(),
                }
                .jacobian(py, q, contacts)
            }

            /// γ = J̇_c v (m,): the contacts' classical acceleration at zero q̈ (world axes).
            fn contact_acceleration_bias<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                v: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                let $robot = self;
                Contacts {
                    robot: $robot.multibody(),
                    ws: $robot.workspace(),
                }
                .drift(py, q, v, contacts)
            }

            /// (q̈, forces) of the constrained equations of motion H q̈ + b = τ + J_cᵀ f,
            /// J_c q̈ = −γ − k_p e − k_d J_c v (`baumgarte` = (k_p, k_d), zero by default):
            /// `forces` (m,) are what the environment exerts on the robot, in contact
            /// order, world axes. `damping` μ ≥ 0 regularises a redundant or singular
            /// contact set ((Λ⁻¹ + μ1) f = …); at 0 a singular one gets least-norm forces.
            #[pyo3(signature = (q, v, tau, contacts, baumgarte = None, damping = 0.0))]
            #[allow(clippy::too_many_arguments)]
            fn constrained_dynamics<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                v: &Bound<'py, PyAny>,
                tau: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
                baumgarte: Option<(f64, f64)>,
                damping: f64,
            ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
                let $robot = self;
                Contacts {
                    robot: $robot.multibody(),
                    ws: $robot.workspace(),
                }
                .forward(py, q, v, tau, contacts, baumgarte, damping)
            }

            /// (∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ, ∂f/∂q, ∂f/∂v, ∂f/∂τ): the analytical derivatives of
            /// `constrained_dynamics` (same arguments), q in the tangent space; each
            /// (nv, nv) for q̈ and (m, nv) for the forces ((N, ...) for a batch).
            /// Pinocchio's `computeConstraintDynamicsDerivatives`. Not for robots with
            /// enforced mimic joints.
            #[pyo3(signature = (q, v, tau, contacts, baumgarte = None, damping = 0.0))]
            #[allow(clippy::too_many_arguments)]
            fn constrained_dynamics_derivatives<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                v: &Bound<'py, PyAny>,
                tau: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
                baumgarte: Option<(f64, f64)>,
                damping: f64,
            ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                let $robot = self;
                Contacts {
                    robot: $robot.multibody(),
                    ws: $robot.workspace(),
                }
                .derivatives(py, q, v, tau, contacts, baumgarte, damping)
            }

            /// (v⁺, impulses): the velocity just after an impact on `contacts` and the
            /// impulses that make it, J_c v⁺ = −e·J_c v⁻ (e = `restitution` in [0, 1]).
            #[pyo3(signature = (q, v_minus, contacts, restitution = 0.0, damping = 0.0))]
            fn impulse_dynamics<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                v_minus: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
                restitution: f64,
                damping: f64,
            ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
                let $robot = self;
                Contacts {
                    robot: $robot.multibody(),
                    ws: $robot.workspace(),
                }
                .impulse(py, q, v_minus, contacts, restitution, damping)
            }

            /// (τ, forces, residual): whole-body inverse dynamics. The unactuated
            /// coordinates (`actuated`, a boolean mask of nv; by default a floating base's
            /// six are unactuated, every joint of a fixed base actuated) exert nothing: the
            /// least-norm contact forces carry them, τ = RNEA(q, v, q̈) − J_cᵀ f. `residual`
            /// is zero when q̈ agrees with the contacts (J_c q̈ + γ = 0) and the forces can
            /// carry the unactuated coordinates; else it measures by how much they fail.
            #[pyo3(signature = (q, v, qdd, contacts, actuated = None))]
            fn inverse_dynamics_with_contacts<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                v: &Bound<'py, PyAny>,
                qdd: &Bound<'py, PyAny>,
                contacts: &Bound<'py, PyAny>,
                actuated: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
                let $robot = self;
                let mb = $robot.multibody();
                let u = unactuated(actuated, mb.nv(), $default_unactuated)?;
                Contacts {
                    robot: mb,
                    ws: $robot.workspace(),
                }
                .inverse(py, q, v, qdd, contacts, u)
            }
        }
    };
}

contact_methods!(PyRobot, robot, Vec::new());
contact_methods!(PyFloatingRobot, robot, (0..6).collect());

impl PyRobot {
    fn multibody(&self) -> &Robot {
        &self.inner
    }
    fn workspace(&self) -> &Mutex<Workspace> {
        &self.ws
    }
}

impl PyFloatingRobot {
    fn multibody(&self) -> &robodyn::FloatingRobot {
        &self.inner
    }
    fn workspace(&self) -> &Mutex<Workspace> {
        &self.ws
    }
}

/// Runs robodyn::contact::simulate on `robot` from (q0, v0) (nq and nv values), the
/// torque None (zero), an array (nv,) or a callable (t, q, v) -> (nv,), with `contacts`
/// held by `baumgarte` and `damping`. A Python exception raised by the callable reaches
/// the caller unchanged.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_multibody<R: Multibody>(
    py: Python<'_>,
    robot: &R,
    q0: &[f64],
    v0: &[f64],
    t_final: f64,
    dt: f64,
    torque: Option<&Bound<'_, PyAny>>,
    (method, rtol, atol): (&str, f64, f64),
    contacts: &[Contact],
    baumgarte: Option<(f64, f64)>,
    damping: f64,
) -> PyResult<robodyn::contact::simulate::FloatingSimulation> {
    use robodyn::contact::simulate::{simulate, FloatingIntegrator, Held};
    let nv = robot.nv();
    let method = FloatingIntegrator::parse_with(method, rtol, atol).map_err(to_py_err)?;
    let held = Held {
        contacts,
        baumgarte: pair(baumgarte),
        damping,
    };
    let torque = torque.filter(|t| !t.is_none());
    let constant = match torque {
        Some(t) if !t.is_callable() => Some(super::arrays::vector_arg("torque", t, nv)?),
        _ => None,
    };
    let mut failure: Option<PyErr> = None;
    let mut source = |t: f64, q: &[f64], v: &[f64], out: &mut [f64]| -> robodyn::Result<()> {
        match (torque, &constant) {
            (None, _) => out.fill(0.0),
            (Some(_), Some(c)) => out.copy_from_slice(c),
            (Some(f), None) => {
                let got = f
                    .call1((
                        t,
                        numpy::PyArray1::from_slice(py, q),
                        numpy::PyArray1::from_slice(py, v),
                    ))
                    .and_then(|x| super::arrays::vector_arg("torque", &x, nv));
                match got {
                    Ok(x) => out.copy_from_slice(&x),
                    Err(e) => {
                        failure = Some(e);
                        return Err(robodyn::Error::invalid(
                            "torque",
                            "a callable that returns nv values",
                            "an exception",
                        ));
                    }
                }
            }
        }
        Ok(())
    };
    let result = simulate(robot, q0, v0, t_final, dt, method, &held, &mut source);
    match failure {
        Some(e) => Err(e),
        None => result.map_err(to_py_err),
    }
}

/// `Robot.simulate` with contacts: [`simulate_multibody`], recorded as a SimulationResult.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_held(
    py: Python<'_>,
    robot: &PyRobot,
    q0: &Bound<'_, PyAny>,
    qd0: &Bound<'_, PyAny>,
    t_final: f64,
    dt: f64,
    torque: Option<&Bound<'_, PyAny>>,
    method: (&str, f64, f64),
    contacts: &Bound<'_, PyAny>,
    baumgarte: Option<(f64, f64)>,
    damping: f64,
) -> PyResult<super::simulation::PySimulationResult> {
    let r = &*robot.inner;
    let n = r.n();
    let q0 = super::arrays::vector_arg("q0", q0, n)?;
    let qd0 = super::arrays::vector_arg("qd0", qd0, n)?;
    let cs = contacts_arg(r, contacts)?;
    let controller = |t: &Bound<'_, PyAny>| {
        t.cast::<super::simulation::PyComputedTorque>().is_ok()
            || t.cast::<super::simulation::PyPdGravity>().is_ok()
            || t.cast::<super::cartesian::PyOperationalSpace>().is_ok()
    };
    if torque.is_some_and(controller) {
        return Err(PyValueError::new_err("torque: with contacts, expected None, an array (n,) or a callable τ(t, q, qd), got a controller"));
    }
    let s = simulate_multibody(
        py, r, &q0, &qd0, t_final, dt, torque, method, &cs, baumgarte, damping,
    )?;
    let steps = s.t.len().saturating_sub(1);
    let sim = robodyn::simulate::Simulation::from_samples(n, s.t, s.q, s.v, s.a, s.tau, steps)
        .map_err(to_py_err)?;
    Ok(super::simulation::PySimulationResult::from_simulation(sim))
}

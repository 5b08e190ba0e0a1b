//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong when building a model or calling an algorithm.
///
/// Every variant names the argument (or model element) at fault, what was expected and
/// what came, so that the message alone tells the caller what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// An argument has the wrong length or shape.
    #[error("{argument}: expected {expected}, got {got}")]
    Shape {
        argument: String,
        expected: String,
        got: String,
    },
    /// An argument holds NaN or an infinity.
    #[error("{argument}: expected finite numbers, got {value} at index {index}")]
    NonFinite {
        argument: String,
        index: usize,
        value: f64,
    },
    /// A parameter is outside its valid range.
    #[error("{argument}: expected {expected}, got {got}")]
    InvalidParameter {
        argument: String,
        expected: String,
        got: String,
    },
    /// A link or frame name that the model does not have.
    #[error("{argument}: unknown link {name:?}; the robot's links are {known}")]
    UnknownLink {
        argument: String,
        name: String,
        known: String,
    },
    /// The joint-space inertia matrix is not positive definite, so q̈ is undefined.
    #[error("forward dynamics: the mass matrix H(q) is singular or not positive definite ({detail}); every joint must move some mass or have motor inertia")]
    SingularMassMatrix { detail: String },
    /// A URDF document that cannot be turned into a robot.
    #[error("urdf: {0}")]
    Urdf(String),
    /// A file that cannot be read.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// A result that is not finite although every input was: an overflow, traced to the
    /// input of largest magnitude.
    #[error("{output}: the result overflowed to non-finite values; {cause}")]
    Overflow { output: String, cause: String },
    /// A simulated state that stopped being finite.
    #[error("the simulation diverged at t = {time} s: {quantity} is no longer finite")]
    Diverged { time: f64, quantity: String },
    /// The adaptive integrator could not meet its tolerances with a step above its floor.
    #[error("the adaptive step collapsed at t = {time} s: {detail}")]
    StepCollapse { time: f64, detail: String },
    /// A caller-supplied function (torque law, progress hook) failed or asked to stop.
    #[error("{argument}: {message}")]
    Callback { argument: String, message: String },
    /// A result larger than the memory the machine has available.
    #[error("{argument}: the result needs {needed} bytes, more than the {available} bytes available; {hint}")]
    OutOfMemory {
        argument: String,
        needed: u64,
        available: u64,
        hint: String,
    },
}

/// `Result` with the crate's [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Shape`] for `argument`: what was `expected` and what came (`got`).
    pub fn shape(argument: &str, expected: impl ToString, got: impl ToString) -> Self {
        Error::Shape {
            argument: argument.to_string(),
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }

    /// An [`Error::InvalidParameter`] for `argument`: what was `expected` and what came
    /// (`got`).
    pub fn invalid(argument: &str, expected: impl ToString, got: impl ToString) -> Self {
        Error::InvalidParameter {
            argument: argument.to_string(),
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }
}

/// Checks that `values` has `n` entries, all finite.
#[inline]
pub(crate) fn check_vector(argument: &str, values: &[f64], n: usize) -> Result<()> {
    if values.len() == n && all_finite(values) {
        return Ok(());
    }
    Err(vector_error(argument, values, n))
}

#[cold]
#[inline(never)]
fn vector_error(argument: &str, values: &[f64], n: usize) -> Error {
    if values.len() != n {
        return Error::shape(
            argument,
            format!("{n} values (one per joint)"),
            format!("{} values", values.len()),
        );
    }
    let index = values.iter().position(|x| !x.is_finite()).unwrap_or(0);
    Error::NonFinite {
        argument: argument.to_string(),
        index,
        value: values.get(index).copied().unwrap_or(f64::NAN),
    }
}

/// Checks a result for finiteness on its way out: `Ok` when every entry of `values` is
/// finite, else [`Error::Overflow`] naming `output` and, among `inputs`, the one of largest
/// magnitude (the likely cause, since the inputs were checked finite on the way in).
///
/// ```
/// let q = [0.0, 1e300];
/// let e = robodyn::check_output("tau", &[f64::INFINITY], &[("q", &q)]).unwrap_err();
/// assert!(e.to_string().contains("q (1e300 at index 1)"));
/// ```
#[inline]
pub fn check_output(output: &str, values: &[f64], inputs: &[(&str, &[f64])]) -> Result<()> {
    if all_finite(values) {
        return Ok(());
    }
    Err(overflow_error(output, inputs))
}

crate::dispatch::dispatched! {
    /// Whether every entry is finite (the fast path of the output checks), with the AVX2
    /// instructions where the CPU has them: eight values per two vector instructions.
    pub(crate) fn all_finite(values: &[f64]) -> bool {
        all_finite_of(values)
    }
}

#[inline(always)]
fn all_finite_of(values: &[f64]) -> bool {
    // x − x is 0 for a finite x and NaN for ±∞ or NaN, so sums of these stay 0 exactly
    // when every entry is finite. Summed four values at a time in two accumulators (vector
    // instructions, no branches); the entries past the last whole eight are summed as the
    // last eight again (overlapping: an entry checked twice changes nothing), and the four
    // sums are compared with zero at once rather than added up one after another.
    let n = values.len();
    let s = if n >= 8 {
        let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
        let mut chunks = values.chunks_exact(8);
        for c in &mut chunks {
            (a, b) = (add4(a, zeros4(&c[..4])), add4(b, zeros4(&c[4..])));
        }
        if !chunks.remainder().is_empty() {
            let c = &values[n - 8..];
            (a, b) = (add4(a, zeros4(&c[..4])), add4(b, zeros4(&c[4..])));
        }
        add4(a, b)
    } else if n >= 4 {
        add4(zeros4(&values[..4]), zeros4(&values[n - 4..]))
    } else {
        return values.iter().all(|x| x.is_finite());
    };
    (s[0] == 0.0) & (s[1] == 0.0) & (s[2] == 0.0) & (s[3] == 0.0)
}

/// x − x of four consecutive values: zeros where they are finite.
#[inline(always)]
#[allow(clippy::eq_op)]
fn zeros4(c: &[f64]) -> [f64; 4] {
    [c[0] - c[0], c[1] - c[1], c[2] - c[2], c[3] - c[3]]
}

#[inline(always)]
fn add4(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// The [`Error::Overflow`] of [`check_output`], naming `output` and the input of largest
/// magnitude.
#[cold]
#[inline(never)]
pub fn overflow_error(output: &str, inputs: &[(&str, &[f64])]) -> Error {
    // The first entry of largest magnitude (the first input on a tie).
    let mut largest: Option<(&str, usize, f64)> = None;
    for (name, v) in inputs {
        for (i, x) in v.iter().enumerate() {
            if largest.is_none_or(|(_, _, m)| x.abs() > m) {
                largest = Some((name, i, x.abs()));
            }
        }
    }
    let cause = match largest {
        Some((name, i, m)) => {
            format!("the input of largest magnitude is {name} ({m:e} at index {i}): scale it down")
        }
        None => "the model's parameters are too large".to_string(),
    };
    Error::Overflow {
        output: output.to_string(),
        cause,
    }
}

/// Checks that every entry of `values` is finite; the error ([`Error::NonFinite`]) names
/// `argument`, the first offending index and its value.
///
/// ```
/// assert!(robodyn::check_finite("q", &[0.0, 1.0]).is_ok());
/// assert!(robodyn::check_finite("q", &[0.0, f64::NAN]).is_err());
/// ```
pub fn check_finite(argument: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            argument: argument.to_string(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_nonnegative(argument: &str, x: f64) -> Result<()> {
    if !(x.is_finite() && x >= 0.0) {
        return Err(Error::invalid(argument, "a finite number ≥ 0", x));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{all_finite, all_finite_of};

    #[test]
    fn all_finite_finds_a_non_finite_entry_at_every_length_and_place() {
        let finite = [1.7e308, -1.7e308, -0.0, 5e-324, 1.0];
        for n in 0..41 {
            let v: Vec<f64> = (0..n).map(|k| finite[k % finite.len()]).collect();
            assert!(all_finite(&v) && all_finite_of(&v), "{n} finite values");
            for at in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut w = v.clone();
                    w[at] = bad;
                    assert!(!all_finite(&w), "{bad} at {at} of {n}");
                    assert!(!all_finite_of(&w), "{bad} at {at} of {n} (baseline)");
                }
            }
        }
    }
}

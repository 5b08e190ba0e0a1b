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
    if values.len() == n && values.iter().all(|x| x.is_finite()) {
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

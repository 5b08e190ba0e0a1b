//! The public API's forms that keep it stable across 0.x releases: option structs built
//! from their defaults, paths of any path type.

use robodyn::simulate::{Integrator, SimulationOptions};

#[test]
fn simulation_options_default_to_a_millisecond_rk4_without_friction() {
    let o = SimulationOptions::default();
    assert_eq!(o.dt, 1e-3);
    assert_eq!(o.integrator, Integrator::Rk4);
    assert!(!o.friction);
    let custom = SimulationOptions {
        dt: 1e-2,
        ..Default::default()
    };
    assert_eq!((custom.dt, custom.integrator), (1e-2, Integrator::Rk4));
}

#[cfg(feature = "urdf")]
#[test]
fn from_urdf_takes_any_path_type() {
    use robodyn::Robot;
    use std::path::{Path, PathBuf};
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/urdf/branched.urdf");
    let from_str = Robot::from_urdf(file, None).unwrap();
    let from_path = Robot::from_urdf(Path::new(file), None).unwrap();
    let from_buf = Robot::from_urdf(PathBuf::from(file), None).unwrap();
    assert_eq!(from_str.joint_names(), from_path.joint_names());
    assert_eq!(from_str.joint_names(), from_buf.joint_names());
    assert!(from_str.n() > 0);
    // A missing file names the path it tried.
    let missing = Path::new("no/such/robot.urdf");
    let e = Robot::from_urdf(missing, None).unwrap_err().to_string();
    assert!(e.contains("no/such/robot.urdf"), "{e}");
}

//! The `serde` feature: robots serialise as what they were built from and load as robots
//! that compute bitwise the same results; a newer format is refused by number.
#![cfg(feature = "serde")]

mod common;

use common::{rng, test_robots, uniform};
use robodyn::{models, trajectory::Trajectory, Pose, Robot};

fn round_trip(robot: &Robot) -> Robot {
    let bytes = postcard::to_allocvec(robot).unwrap();
    postcard::from_bytes(&bytes).unwrap()
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

fn assert_same_results(a: &Robot, b: &Robot) {
    assert_eq!(a, b);
    let mut r = rng(3);
    let n = a.n();
    for _ in 0..5 {
        let q = uniform(&mut r, n, -2.0, 2.0);
        let qd = uniform(&mut r, n, -2.0, 2.0);
        let x = uniform(&mut r, n, -2.0, 2.0);
        let ta = a.inverse_dynamics(&q, &qd, &x, None).unwrap();
        let tb = b.inverse_dynamics(&q, &qd, &x, None).unwrap();
        assert_eq!(bits(ta.iter().copied()), bits(tb.iter().copied()));
        let (ha, hb) = (a.mass_matrix(&q).unwrap(), b.mass_matrix(&q).unwrap());
        assert_eq!(bits(ha.iter().copied()), bits(hb.iter().copied()));
        let (pa, pb) = (a.link_poses(&q).unwrap(), b.link_poses(&q).unwrap());
        for (x, y) in pa.iter().zip(&pb) {
            assert_eq!(bits(x.iter().copied()), bits(y.iter().copied()));
        }
    }
}

#[test]
fn robots_round_trip_bitwise() {
    let mut robots = test_robots();
    #[cfg(feature = "urdf")]
    robots.push(Robot::from_urdf("tests/urdf/branched.urdf", None).unwrap());
    robots.push(
        models::puma560()
            .with_gravity([0.0, 0.1, -9.7])
            .unwrap()
            .with_base(Pose::rot_x(0.3) * Pose::translation(0.1, 0.2, 0.3))
            .unwrap()
            .with_tool(Pose::translation(0.0, 0.0, 0.1), None)
            .unwrap()
            .with_motor(2, 1e-3, 40.0)
            .unwrap()
            .without_friction(),
    );
    for robot in &robots {
        let back = round_trip(robot);
        assert_same_results(robot, &back);
        // Loading rebuilds the recipe too: a second round trip is the same again.
        assert_same_results(robot, &round_trip(&back));
    }
}

#[test]
fn a_newer_format_is_refused_by_number() {
    let mut bytes = postcard::to_allocvec(&models::panda()).unwrap();
    assert_eq!(bytes[0], 1, "the format number comes first");
    assert_eq!(robodyn::SERDE_FORMAT, 1);
    bytes[0] = 9;
    assert!(postcard::from_bytes::<Robot>(&bytes).is_err());
    // A self-describing format carries the message: the number is read before the rest.
    let e = serde_json::from_str::<Robot>(r#"{"format": 9, "origin": {"something": "new"}}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("serialised in format 9") && e.contains("reads formats 1 to 1"),
        "{e}"
    );
    let e = serde_json::from_str::<Robot>(r#"{"origin": 1, "format": 1}"#).unwrap_err();
    assert!(e.to_string().contains("format"), "{e}");
}

#[test]
fn trajectories_round_trip() {
    let t = Trajectory::quintic(&[0.0, 1.0], &[1.0, -1.0], 2.0).unwrap();
    let back: Trajectory = postcard::from_bytes(&postcard::to_allocvec(&t).unwrap()).unwrap();
    assert_eq!(t, back);
}

#[test]
fn a_simulation_with_tables_of_other_lengths_is_refused_on_load() {
    use robodyn::simulate::{simulate, Simulation, SimulationOptions, TorqueSource};
    let robot = models::two_link(1.0, 1.0, 0.5, 0.5, [0.0, 0.0]).unwrap();
    let options = SimulationOptions::new(1e-3, robodyn::simulate::Integrator::Rk4);
    let sim = simulate(
        &robot,
        &[0.1, 0.2],
        &[0.0, 0.0],
        0.01,
        TorqueSource::Zero,
        options,
        None,
    )
    .unwrap();
    let json = serde_json::to_value(&sim).unwrap();
    let back: Simulation = serde_json::from_value(json.clone()).unwrap();
    assert_eq!(back, sim);
    assert_eq!(back.q_at(back.len() - 1), sim.q_at(sim.len() - 1));
    for table in ["q", "qd", "qdd", "tau"] {
        let mut bad = json.clone();
        bad[table].as_array_mut().unwrap().pop();
        let err = serde_json::from_value::<Simulation>(bad)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(table) && err.contains("one row per sample"),
            "{err}"
        );
    }
    let mut wide = json.clone();
    wide["n"] = serde_json::json!(usize::MAX);
    assert!(serde_json::from_value::<Simulation>(wide).is_err());
}

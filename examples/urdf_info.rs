//! Loads a URDF and prints its joint table, then the gravity torques and mass matrix at
//! q = 0.
//!
//!     cargo run --release --example urdf_info -- path/to/robot.urdf [tip_link]

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: urdf_info ROBOT.urdf [TIP_LINK]");
        std::process::exit(2);
    };
    match robodyn::Robot::from_urdf(path, args.get(2).map(String::as_str)) {
        Ok(robot) => {
            println!("{robot}");
            let q = vec![0.0; robot.n()];
            println!(
                "G(0) = {:.4}",
                robot.gravity_torques(&q).unwrap().transpose()
            );
            println!("H(0) = {:.4}", robot.mass_matrix(&q).unwrap());
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

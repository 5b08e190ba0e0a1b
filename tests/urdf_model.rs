//! `Robot::from_urdf_model` (feature `urdf-rs`): a urdf-rs model gives the same robot as
//! robodyn's loader gives for the file it was read from. Swept over the URDFs of
//! `tests/urdf/` and, when `ROBODYN_URDF_DIR` names example-robot-data's robots directory,
//! over every file there that urdf-rs parses.

use robodyn::{Robot, UrdfOptions};
use std::path::{Path, PathBuf};

fn urdf_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            urdf_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "urdf") {
            out.push(p);
        }
    }
}

#[test]
fn a_urdf_rs_model_is_the_robot_of_its_file() {
    let mut files = Vec::new();
    urdf_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/urdf"),
        &mut files,
    );
    let local = files.len();
    let sweep = std::env::var("ROBODYN_URDF_DIR").ok();
    if let Some(dir) = &sweep {
        urdf_files(Path::new(dir), &mut files);
    }
    let (mut same, mut refused_by_urdf_rs) = (0, Vec::new());
    for path in &files {
        let Ok(model) = urdf_rs::read_file(path) else {
            refused_by_urdf_rs.push(path.display().to_string());
            continue;
        };
        for options in [
            UrdfOptions::default(),
            UrdfOptions {
                mimic: true,
                ..UrdfOptions::default()
            },
        ] {
            let from_file = Robot::from_urdf_with(path, &options);
            let from_model = Robot::from_urdf_model(&model, &options);
            match (from_file, from_model) {
                (Ok((a, fa)), Ok((b, fb))) => {
                    assert_eq!(a, b, "{}: the robots differ", path.display());
                    assert_eq!(fa, fb, "{}: the findings differ", path.display());
                    assert_eq!(a.joint_names(), b.joint_names());
                    assert_eq!(a.link_names(), b.link_names());
                    let q: Vec<f64> = (0..a.n()).map(|i| 0.1 * i as f64 - 0.3).collect();
                    if a.n() > 0 && a.dh_table().is_none() {
                        assert_eq!(a.mass_matrix(&q).ok(), b.mass_matrix(&q).ok());
                    }
                    same += 1;
                }
                (Err(_), Err(_)) => {}
                (a, b) => panic!(
                    "{}: the file loads {}, the urdf-rs model {}",
                    path.display(),
                    if a.is_ok() { "fine" } else { "with an error" },
                    match b {
                        Ok(_) => "fine".to_string(),
                        Err(e) => format!("with the error {e}"),
                    }
                ),
            }
        }
    }
    eprintln!(
        "{same} loads agree; urdf-rs refuses {} of {} files: {refused_by_urdf_rs:?}",
        refused_by_urdf_rs.len(),
        files.len()
    );
    assert!(same >= 2, "too few files compared ({same})");
    if sweep.is_some() {
        assert!(
            files.len() - local >= 40 && same >= 2 * 40,
            "example-robot-data's robots: {} files, {same} loads compared",
            files.len() - local
        );
    }
}

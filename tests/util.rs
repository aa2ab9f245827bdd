//! Shared helpers: seeded random inputs, and the walk of a source tree (layers, size).

#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::{fk, ik, Arm, Branch, Joints, Pose};
use std::f64::consts::PI;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn random_joints(rng: &mut ChaCha8Rng) -> Joints {
    let mut q = [0.0; 7];
    for v in &mut q {
        *v = rng.gen_range(-PI..PI);
    }
    Joints::try_new(q).unwrap()
}

/// A random reachable pose: position from FK of random joints, independent random RPY.
pub fn random_reachable_pose(arm: &Arm, rng: &mut ChaCha8Rng) -> Pose {
    loop {
        let q = random_joints(rng);
        let p = *fk::fk(arm, &q).position();
        if p.x.hypot(p.y) < 1e-3 {
            continue;
        }
        return Pose::from_xyz_rpy([
            p.x,
            p.y,
            p.z,
            rng.gen_range(-PI..PI),
            rng.gen_range(-PI / 2.0..PI / 2.0),
            rng.gen_range(-PI..PI),
        ])
        .unwrap();
    }
}

/// A random φ in the feasible set (uniform over its measure).
pub fn random_feasible_phi(f: &ik::FeasiblePhi, rng: &mut ChaCha8Rng) -> f64 {
    let mag = rng.gen_range(f.lo()..=f.hi());
    if rng.gen_bool(0.5) {
        mag
    } else {
        -mag
    }
}

pub fn random_branch(rng: &mut ChaCha8Rng) -> Branch {
    Branch::ALL[rng.gen_range(0..8)]
}

pub fn paper_x_e2() -> Pose {
    Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap()
}

/// The number written right after `tag` in `text` (up to the next space), e.g. the speed in
/// "joint 5 needs 0.0412 rad/s". Panics, naming the tag and the text, when there is none.
pub fn number_after(text: &str, tag: &str) -> f64 {
    text.split(tag)
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number after {tag:?} in {text:?}"))
}

/// Every `.rs` file under `dir`, sorted by path (directories walked depth first).
pub fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let mut entries: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

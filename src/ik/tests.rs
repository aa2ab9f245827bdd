//! Tests of the scalar IK (the AVX copies against the plain ones).

use super::*;
use crate::fk::fk;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn same(a: &IkSolution, b: &IkSolution) -> bool {
    let (qa, qb) = (a.joints.to_array(), b.joints.to_array());
    a.wrist_aligned == b.wrist_aligned && (0..7).all(|j| qa[j].to_bits() == qb[j].to_bits())
}

/// The AVX copies of `solve`, `solve_all` and `solve_with_manipulability` against the
/// plain ones (which the other tests see only on a CPU without AVX2), to the bit:
/// random poses and φ (some infeasible), the aligned wrist, φ outside (−π, π].
#[cfg(target_arch = "x86_64")]
#[test]
fn avx_copies_of_the_scalar_solvers_are_the_plain_ones_to_the_bit() {
    assert!(
        crate::isa::Isa::Avx2.available(),
        "this test needs a CPU with AVX2 (the AVX copies are what it checks)"
    );
    let arm = Arm::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut cases: Vec<(IkProblem, f64)> = Vec::new();
    while cases.len() < 20_000 {
        let q: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
        let Ok(prob) = IkProblem::new(&arm, &fk(&arm, &Joints::try_new(q).unwrap())) else {
            continue;
        };
        cases.push((prob, rng.gen_range(-4.0..4.0)));
    }
    let q = Joints::try_new([0.3, 0.4, 0.5, 0.6, 0.7, 0.0, 0.2]).unwrap();
    let aligned = recover(&arm, &q).unwrap();
    let prob = IkProblem::new(&arm, &fk(&arm, &q)).unwrap();
    for phi in [aligned.phi, -aligned.phi, 7.0, 0.0, PI, -PI] {
        cases.push((prob, phi));
    }
    let (mut solved, mut failed, mut wrist_aligned) = (0, 0, 0);
    for (prob, phi) in &cases {
        // SAFETY: AVX2 checked above.
        let all_avx = unsafe { prob.solve_all_avx2(*phi) };
        match (all_avx, prob.solve_all_on(*phi, PlainLanes)) {
            (Ok(a), Ok(b)) => assert!(a.iter().zip(&b).all(|(x, y)| same(x, y)), "φ = {phi}"),
            (Err(_), Err(_)) => {}
            (a, b) => panic!("φ = {phi}: {a:?} vs {b:?}"),
        }
        for branch in Branch::ALL {
            // SAFETY: as above.
            let (a, b) = (
                unsafe { prob.solve_avx2(*phi, branch) },
                prob.solve_on(*phi, branch, PlainLanes),
            );
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    assert!(same(&a, &b), "solve, φ = {phi}, {branch}");
                    solved += 1;
                    wrist_aligned += usize::from(a.wrist_aligned);
                }
                (Err(_), Err(_)) => failed += 1,
                (a, b) => panic!("φ = {phi}, {branch}: {a:?} vs {b:?}"),
            }
            // SAFETY: as above.
            let a = unsafe { prob.solve_with_manipulability_avx2(*phi, branch) };
            let b = prob.solve_with_manipulability_on(*phi, branch, PlainLanes);
            match (a, b) {
                (Ok((a, wa)), Ok((b, wb))) => {
                    assert!(same(&a, &b) && wa.to_bits() == wb.to_bits(), "ω, φ = {phi}");
                }
                (Err(_), Err(_)) => {}
                (a, b) => panic!("φ = {phi}, {branch}: {a:?} vs {b:?}"),
            }
        }
    }
    assert!(
        solved > 50_000 && failed > 5_000 && wrist_aligned > 0,
        "{solved} {failed} {wrist_aligned}"
    );
}

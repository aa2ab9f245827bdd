//! The ω floor of the candidate grid: absolute (mm³) or a fraction of ω_ref (scale-free).

use redres::resolver::{self, Cell, ResolverSettings};
use redres::trajectory::{PathKind, Trajectory, Waypoint};
use redres::{Arm, Geometry};

/// A short Case-1-like line on the paper's arm scaled by `k` (lengths and positions).
fn run(k: f64, absolute: f64, fraction: f64) -> resolver::Resolution {
    let arm = Arm::new(Geometry::new(10.0 * k, 20.0 * k, 30.0 * k, 20.0 * k).unwrap());
    let w = |t, p: [f64; 3]| Waypoint {
        t,
        pose: [p[0] * k, p[1] * k, p[2] * k, 0.6, 0.4, 1.2],
    };
    let samples = Trajectory::new(
        PathKind::Linear,
        &[w(0.0, [30.0, 30.0, 30.0]), w(10.0, [40.0, 10.0, 10.0])],
    )
    .unwrap()
    .sample(41)
    .unwrap();
    let mut b = ResolverSettings::builder().grid(720);
    b.min_manipulability = absolute;
    b.min_manipulability_fraction = fraction;
    resolver::resolve_model(&arm, &samples, &b.build().unwrap(), &|| {}).unwrap()
}

fn low_cells(r: &resolver::Resolution) -> usize {
    let g = r.grid().unwrap();
    g.cells()
        .iter()
        .filter(|&&c| c == Cell::LowManipulability)
        .count()
}

#[test]
fn a_fractional_floor_means_the_same_on_a_ten_times_larger_arm_an_absolute_one_does_not() {
    // ω scales with length³: the 10× arm has 1000× the ω at the same joints.
    let small = run(1.0, 0.0, 0.4);
    let large = run(10.0, 0.0, 0.4);
    let (ns, nl) = (low_cells(&small), low_cells(&large));
    println!("fraction 0.4: {ns} cells below the floor on the paper's arm, {nl} on the 10× arm");
    assert!(ns > 100, "the floor should bite: {ns}");
    assert_eq!(ns, nl);
    for (a, b) in small.samples.iter().zip(&large.samples) {
        assert!((a.phi - b.phi).abs() < 1e-6, "{} vs {}", a.phi, b.phi);
        assert!((b.manipulability / a.manipulability / 1000.0 - 1.0).abs() < 1e-9);
    }
    // The same floor as an absolute number (0.4 × the small arm's ω_ref) excludes ~all
    // of the small arm's low cells and none of the large arm's.
    let omega_ref = small.grid().unwrap().omega_ref();
    let (abs_s, abs_l) = (
        run(1.0, 0.4 * omega_ref, 0.0),
        run(10.0, 0.4 * omega_ref, 0.0),
    );
    assert_eq!(low_cells(&abs_s), ns);
    assert_eq!(low_cells(&abs_l), 0);
    // Every admissible cell of the fractional run is at or above the floor.
    let g = small.grid().unwrap();
    for (c, w) in g.cells().iter().zip(g.omega()) {
        if *c == Cell::Admissible {
            assert!(*w >= 0.4 * omega_ref);
        }
    }
}

#[test]
fn the_higher_of_the_two_floors_excludes() {
    let omega_ref = run(1.0, 0.0, 0.0).grid().unwrap().omega_ref();
    let both = low_cells(&run(1.0, 0.5 * omega_ref, 0.2));
    assert_eq!(both, low_cells(&run(1.0, 0.5 * omega_ref, 0.0)));
    let both = low_cells(&run(1.0, 0.2 * omega_ref, 0.5));
    let fraction_only = low_cells(&run(1.0, 0.0, 0.5));
    assert_eq!(both, fraction_only);
    assert!(fraction_only > low_cells(&run(1.0, 0.2 * omega_ref, 0.0)));
}

#[test]
fn the_fraction_must_be_in_zero_to_one() {
    for f in [-0.1, 1.0, 2.0, f64::NAN] {
        let mut b = ResolverSettings::builder();
        b.min_manipulability_fraction = f;
        let e = b.build().unwrap_err().to_string();
        assert!(
            e.contains("ResolverSettings::min_manipulability_fraction"),
            "{f}: {e}"
        );
    }
}

const CONFIG: &str = r#"
[trajectory]
kind = "linear"
waypoints = [[30, 30, 30, 0.6, 0.4, 1.2], [40, 10, 10, 0.6, 0.4, 1.2]]
duration = 10.0
samples = 21

[candidates]
count = 360
singular_margin = 0.05
FLOOR
branch = [1, 1, 1]

[weights]
manipulability = 1.0
travel = 1.0
joint_weights = [1, 1, 1, 1, 1, 1, 1]
theta2_hold = 0.0
smoothness = 0.0
"#;

fn floors(keys: &str) -> Result<(f64, f64), String> {
    let raw = redres::config::RawConfig::parse(&CONFIG.replace("FLOOR", keys))
        .map_err(|e| e.to_string())?;
    let plan = raw.validate().map_err(|e| e.to_string())?;
    Ok((
        plan.settings.min_manipulability,
        plan.settings.min_manipulability_fraction,
    ))
}

#[test]
fn config_floors_default_to_one_percent_of_omega_ref_and_an_absolute_one_replaces_it() {
    assert_eq!(floors(""), Ok((0.0, 0.01)));
    assert_eq!(floors("min_manipulability = 100.0"), Ok((100.0, 0.0)));
    assert_eq!(floors("min_manipulability_fraction = 0.2"), Ok((0.0, 0.2)));
    assert_eq!(
        floors("min_manipulability = 5.0\nmin_manipulability_fraction = 0.2"),
        Ok((5.0, 0.2))
    );
    for bad in ["1.0", "-0.5", "nan", "\"half\""] {
        let e = floors(&format!("min_manipulability_fraction = {bad}")).unwrap_err();
        assert!(
            e.contains("candidates.min_manipulability_fraction") && e.contains("line 11"),
            "{bad}: {e}"
        );
    }
}

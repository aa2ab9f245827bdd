//! `method = "coarse_to_fine"` on long CSV paths generated from Case 3's path: every row
//! exact and within its limits, the joint travel against the full-resolution plan of the
//! same path, refinement where the interpolated φ fails a check, the same bytes at 1 and 2
//! threads, and errors naming the key or the row.

use redres::config::{self, Plan};
use redres::joints::{wrap_to_pi, Joints};
use redres::{plan, resolver};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Case 3's path (configs/case3.toml) as a CSV of `n` rows, t = 100·i/(n − 1) s.
fn case3_csv(n: usize) -> String {
    let base =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    let mut s = String::from("t,x,y,z,roll,pitch,yaw\n");
    for x in base.trajectory.sample(n).unwrap() {
        let p = x.xyz_rpy;
        writeln!(
            s,
            "{},{},{},{},{},{},{}",
            x.t, p[0], p[1], p[2], p[3], p[4], p[5]
        )
        .unwrap();
    }
    s
}

/// A scratch directory holding the CSV of `n` rows (written once per `n`).
fn dir_with_csv(n: usize) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("coarse_to_fine_{n}"));
    std::fs::create_dir_all(&d).unwrap();
    let csv = d.join("path.csv");
    if !csv.exists() {
        let tmp = d.join(format!("path.csv.{}", std::process::id()));
        std::fs::write(&tmp, case3_csv(n)).unwrap();
        std::fs::rename(&tmp, &csv).unwrap();
    }
    d
}

/// Case 3's settings on the CSV of `n` rows, with `extra` TOML appended (tables after
/// `[resolver]`), loaded from a file beside it.
fn plan_of(n: usize, name: &str, method: &str, extra: &str) -> Result<Plan, redres::Error> {
    plan_with(n, name, method, LIMITS, extra)
}

/// [`plan_of`] with the robot's `limits = …` line.
fn plan_with(
    n: usize,
    name: &str,
    method: &str,
    limits: &str,
    extra: &str,
) -> Result<Plan, redres::Error> {
    let d = dir_with_csv(n);
    let text = format!(
        "[robot]\ngeometry = [10.0, 20.0, 30.0, 20.0]\n{robot}\n\
         [trajectory]\nkind = \"csv\"\nfile = \"path.csv\"\n\
         [candidates]\ncount = 360\nsingular_margin = 0.05\nmin_manipulability = 100.0\nbranch = [1, 1, 1]\n\
         [weights]\nmanipulability = 1.0\ntravel = 0.002\nsmoothness = 1e-7\n\
         [resolver]\nmethod = \"{method}\"\n{extra}\n",
        robot = limits,
    );
    let path = d.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    config::load(&path)
}

/// Joint limits around the range Case 3's plan sweeps on this path (q1 0…0.59, q2
/// 1.63…2.20, q3 −2.20…−1.68, q4 0.28…0.63, q5 −0.28…3.18, q6 0.83…1.79, q7 −0.08…0.84
/// rad), so that every row's check of them is a real one; q5's crosses π.
const LIMITS: &str = "limits = [[-0.3, 0.9], [1.3, 2.5], [-2.5, -1.4], [0.0, 0.9], [-0.6, 3.5], [0.5, 2.1], [-0.4, 1.1]]";

/// Every row: FK of its joints on the plan's robot is the row's pose to 1e-9 mm / rad,
/// every joint within its limits, and the speed limit between rows.
fn check_every_row(p: &Plan, run: &plan::PlanResult, max_speed: Option<f64>) {
    let res = &run.resolution;
    assert_eq!(res.samples.len(), run.samples.len());
    for (i, (r, s)) in res.samples.iter().zip(&run.samples).enumerate() {
        let q = Joints::try_new(r.joints).unwrap();
        let tcp = p.robot.fk(&q).tcp;
        assert!(tcp.position_error(&s.pose) < 1e-9, "row {i}");
        assert!(tcp.rotation_error(&s.pose) < 1e-9, "row {i}");
        assert!(
            p.robot.limit_violation(&q).is_none(),
            "row {i}: {:?}",
            r.joints
        );
        assert!(
            r.singular_distance >= p.settings.singular_margin * (1.0 - 1e-9),
            "row {i}"
        );
        if let (Some(v), Some(prev)) = (max_speed, i.checked_sub(1).map(|j| &res.samples[j])) {
            let dt = r.t - prev.t;
            for j in 0..7 {
                let w = wrap_to_pi(r.joints[j] - prev.joints[j]).abs() / dt;
                assert!(w <= v * (1.0 + 1e-6), "row {i} joint {j}: {w} rad/s");
            }
        }
    }
}

#[test]
fn a_long_csv_path_is_exact_at_every_row_and_travels_as_the_full_plan() {
    // 20 000 rows from 400 knots, every row checked, within joint limits around the
    // plan's range (they do not bind: the same optimum as without them).
    let n = 20_000;
    let c2f = plan_of(
        n,
        "c2f",
        "coarse_to_fine",
        "[coarse_to_fine]\nknots = 400\n",
    )
    .unwrap();
    let run = plan::run(&c2f, &|| {}).unwrap();
    check_every_row(&c2f, &run, None);
    let report = run.resolution.coarse_to_fine().unwrap();
    // Every 51st row (⌈19 999/399⌉: 0, 51, …, 19 992) and the last: 394 knots, none
    // refined.
    assert_eq!(report.knots.len(), 394);
    assert!(report.refinements.is_empty(), "{:?}", report.refinements);
    assert_eq!((report.knots[0], *report.knots.last().unwrap()), (0, n - 1));
    // The full-resolution plan (the position method on every row, its SQP converged) of
    // a 3000-row version of the same path, and the coarse-to-fine plan of those rows.
    let (m, free) = (3000, "");
    let full = plan_with(m, "full", "position", free, "[qp]\nmax_iterations = 400\n").unwrap();
    let reference = plan::run(&full, &|| {}).unwrap();
    use resolver::qp::StopReason::{CostTolerance, StepTolerance};
    let stop = reference.resolution.qp().map(|q| q.stop);
    assert!(
        matches!(stop, Some(CostTolerance | StepTolerance)),
        "{stop:?}"
    );
    let same_rows = plan_with(
        m,
        "c2f_free",
        "coarse_to_fine",
        free,
        "[coarse_to_fine]\nknots = 200\n",
    )
    .unwrap();
    let same_rows = plan::run(&same_rows, &|| {}).unwrap();
    let b = resolver::joint_travel(&reference.resolution.samples);
    for (what, r) in [("20 000 rows", &run), ("the same 3000 rows", &same_rows)] {
        let a = resolver::joint_travel(&r.resolution.samples);
        assert!(((a - b) / b).abs() < 0.01, "{what}: travel {a} against {b}");
        // The same functional, close to the same value.
        let (ca, cb) = (r.resolution.costs.total, reference.resolution.costs.total);
        assert!(
            (ca - cb).abs() < 0.01 * cb.abs(),
            "{what}: cost {ca} against {cb}"
        );
    }
}

#[test]
fn coarse_to_fine_gives_the_same_bytes_at_one_and_two_threads() {
    let p = plan_of(
        3000,
        "threads",
        "coarse_to_fine",
        "[coarse_to_fine]\nknots = 200\n",
    )
    .unwrap();
    let at = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let run = pool.install(|| plan::run(&p, &|| {})).unwrap();
        plan::output_files(&p, &run, Vec::new()).unwrap()
    };
    let (one, two) = (at(1), at(2));
    assert!(!one.is_empty());
    assert_eq!(one, two);
}

/// Case 3's limits with joint 6's upper bound at 1.7 rad (its plan reaches 1.79).
const TIGHT_Q6: &str = "limits = [[-0.3, 0.9], [1.3, 2.5], [-2.5, -1.4], [0.0, 0.9], [-0.6, 3.5], [0.5, 1.7], [-0.4, 1.1]]";

#[test]
fn a_failing_row_refines_the_knots_around_it() {
    // Five knots over Case 3's 100 s and joint 6 held below 1.7 rad: the knots keep it
    // (with their slack), the spline between them does not, so rows fail and the knots
    // are refined there.
    let extra = "[coarse_to_fine]\nknots = 5\nmax_refinements = 12\n";
    let p = plan_with(3000, "refine", "coarse_to_fine", TIGHT_Q6, extra).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    check_every_row(&p, &run, None);
    let report = run.resolution.coarse_to_fine().unwrap();
    assert!(!report.refinements.is_empty());
    let first = &report.refinements[0];
    assert!(first.failing > 0 && first.index < 3000, "{first:?}");
    assert!(first.reason.starts_with("joint 6 at "), "{first:?}");
    assert!(first.knots > 5);
    // Refined locally: the knots are denser somewhere than elsewhere.
    let gaps: Vec<usize> = report.knots.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(gaps.iter().max() > gaps.iter().min(), "{gaps:?}");
    let summary = plan::summary(&p, &run);
    assert_eq!(summary["method"], "coarse_to_fine");
    assert_eq!(
        summary["coarse_to_fine"]["refinements"]
            .as_array()
            .unwrap()
            .len(),
        report.refinements.len()
    );
    // Without refinements allowed, the same rows fail: an error naming the row and check.
    let extra = "[coarse_to_fine]\nknots = 5\nmax_refinements = 0\n";
    let p = plan_with(3000, "norefine", "coarse_to_fine", TIGHT_Q6, extra).unwrap();
    let e = plan::run(&p, &|| {}).unwrap_err().to_string();
    assert!(
        e.contains("coarse-to-fine: sample ") && e.contains("after 0 refinement(s)"),
        "{e}"
    );
    assert!(
        e.contains(&format!("sample {} ", first.index)) && e.contains("joint 6 at "),
        "{e}"
    );
}

#[test]
fn a_speed_limit_holds_at_every_row() {
    // Case 3's plan moves joint 5 at up to 0.164 rad/s here; a limit of 0.16 binds.
    let free = plan_of(
        3000,
        "free",
        "coarse_to_fine",
        "[coarse_to_fine]\nknots = 100\n",
    )
    .unwrap();
    let fastest = |run: &plan::PlanResult| {
        run.resolution
            .samples
            .windows(2)
            .map(|w| wrap_to_pi(w[1].joints[4] - w[0].joints[4]).abs() / (w[1].t - w[0].t))
            .fold(0.0, f64::max)
    };
    let unlimited = fastest(&plan::run(&free, &|| {}).unwrap());
    assert!(unlimited > 0.16, "{unlimited}");
    let extra = "[coarse_to_fine]\nknots = 100\n[constraints]\nmax_joint_speed = [inf, inf, inf, inf, 0.16, inf, inf]\n";
    let p = plan_of(3000, "speed", "coarse_to_fine", extra).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    check_every_row(&p, &run, None);
    let limited = fastest(&run);
    assert!(
        limited <= 0.16 * (1.0 + 1e-6) && limited > 0.15,
        "{limited}"
    );
}

#[test]
fn bad_coarse_to_fine_settings_name_their_key() {
    let e = |extra: &str| {
        plan_of(1000, "bad", "coarse_to_fine", extra)
            .and_then(|p| plan::run(&p, &|| {}).map(|_| ()))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let rows = e("[coarse_to_fine]\nknots = 2\n");
    assert!(
        rows.contains("coarse_to_fine.knots") && rows.contains("3..=1000000"),
        "{rows}"
    );
    let r = e("[coarse_to_fine]\nmax_refinements = 65\n");
    assert!(r.contains("coarse_to_fine.max_refinements"), "{r}");
    let unknown = e("[coarse_to_fine]\nstride = 5\n");
    assert!(unknown.contains("stride"), "{unknown}");
    let method = e("").is_empty();
    assert!(method, "the defaults are valid");
}

//! NSGA-II and the Pareto tools: ZDT1 and ZDT2 fronts reach a hypervolume within 3 % of the
//! analytic fronts' (2/3 and 1/3 against the reference (1, 1)), the exact 3-D hypervolume
//! against a Monte Carlo estimate, determinism, resume equality and thread independence.

use ga::pareto::{dominates, hypervolume, knee_point};
use ga::{run_nsga2, Bounds, MultiProblem, Nsga2Settings, Nsga2State, Nsga2Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// ZDT1 (Zitzler, Deb and Thiele 2000), n = 30: front f2 = 1 - sqrt(f1), f1 in [0, 1].
struct Zdt1;
/// ZDT2, n = 30: front f2 = 1 - f1^2.
struct Zdt2;

fn zdt_g(x: &[f64]) -> f64 {
    1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
}

impl MultiProblem for Zdt1 {
    fn objectives(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64], out: &mut [f64]) {
        let g = zdt_g(x);
        out[0] = x[0];
        out[1] = g * (1.0 - (x[0] / g).sqrt());
    }
}

impl MultiProblem for Zdt2 {
    fn objectives(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64], out: &mut [f64]) {
        let g = zdt_g(x);
        out[0] = x[0];
        out[1] = g * (1.0 - (x[0] / g).powi(2));
    }
}

fn unit(n: usize) -> Bounds {
    Bounds::new(vec![0.0; n], vec![1.0; n]).unwrap()
}

fn front_hv(s: &Nsga2State) -> f64 {
    let pts: Vec<Vec<f64>> = s.front().iter().map(|&i| s.objectives[i].clone()).collect();
    hypervolume(&pts, &[1.0, 1.0])
}

fn zdt(p: &(impl MultiProblem + ?Sized), threads: usize) -> Nsga2State {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run_nsga2(p, unit(30), Nsga2Settings::default(), 250, None, |_| {}).unwrap())
}

#[test]
fn zdt1_reaches_the_analytic_hypervolume() {
    // 100 x 251 = 25,100 evaluations; the analytic front's hypervolume is 2/3.
    let s = zdt(&Zdt1, 2);
    let hv = front_hv(&s);
    assert!(hv > 0.97 * 2.0 / 3.0 && hv <= 2.0 / 3.0, "hypervolume {hv}");
    assert_eq!(s.evaluations, 100 * 251);
    // The knee of ZDT1's front lies near f1 = 1/4 (where sqrt(f1) - f1 peaks).
    let front: Vec<Vec<f64>> = s.front().iter().map(|&i| s.objectives[i].clone()).collect();
    let k = knee_point(&front).unwrap();
    assert!((front[k][0] - 0.25).abs() < 0.08, "knee {:?}", front[k]);
}

#[test]
fn zdt2_reaches_the_analytic_hypervolume() {
    // The concave front's hypervolume is 1/3.
    let s = zdt(&Zdt2, 2);
    let hv = front_hv(&s);
    assert!(hv > 0.97 / 3.0 && hv <= 1.0 / 3.0, "hypervolume {hv}");
}

#[test]
fn the_front_is_non_dominated_and_the_run_deterministic_for_any_thread_count() {
    let one = zdt(&Zdt1, 1);
    let four = zdt(&Zdt1, 4);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&four).unwrap()
    );
    let f = one.front();
    for &a in &f {
        for &b in &f {
            assert!(!dominates(&one.objectives[a], &one.objectives[b]));
        }
    }
}

#[test]
fn resume_equals_an_uninterrupted_run() {
    let full = run_nsga2(&Zdt1, unit(30), Nsga2Settings::default(), 60, None, |_| {}).unwrap();
    let mut kept = None;
    run_nsga2(&Zdt1, unit(30), Nsga2Settings::default(), 60, None, |s| {
        if s.generation == 23 {
            kept = Some(serde_json::to_string(s).unwrap());
        }
    })
    .unwrap();
    let mid: Nsga2State = serde_json::from_str(&kept.unwrap()).unwrap();
    let resumed = run_nsga2(
        &Zdt1,
        unit(30),
        Nsga2Settings::default(),
        60,
        Some(mid),
        |_| {},
    )
    .unwrap();
    assert_eq!(
        serde_json::to_string(&full).unwrap(),
        serde_json::to_string(&resumed).unwrap()
    );
}

#[test]
fn exact_3d_hypervolume_matches_monte_carlo() {
    // 30 random points in [0, 1]^3 against (1, 1, 1); 400,000 uniform samples: the estimate's
    // standard error is at most 0.5 / sqrt(4e5) = 8e-4, the tolerance 4e-3 is five of them.
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let pts: Vec<Vec<f64>> = (0..30)
        .map(|_| (0..3).map(|_| 0.3 + 0.7 * rng.gen::<f64>()).collect())
        .collect();
    let exact = hypervolume(&pts, &[1.0; 3]);
    let n = 400_000;
    let hits = (0..n)
        .filter(|_| {
            let s: Vec<f64> = (0..3).map(|_| rng.gen::<f64>()).collect();
            pts.iter().any(|p| p.iter().zip(&s).all(|(a, b)| a <= b))
        })
        .count();
    let mc = hits as f64 / n as f64;
    assert!(exact > 0.05, "{exact}");
    assert!((exact - mc).abs() < 4e-3, "exact {exact}, Monte Carlo {mc}");
}

#[test]
fn tells_out_of_step_and_bad_settings_are_refused() {
    let mut step = Nsga2Step::new(unit(3), Nsga2Settings::default(), 2).unwrap();
    let g = step.ask_initial().to_vec();
    let rows: Vec<Vec<f64>> = g.iter().map(|x| vec![x[0], 1.0 - x[0]]).collect();
    assert!(step.tell_initial(&rows[..10]).is_err());
    let mut s = step.tell_initial(&rows).unwrap();
    assert!(step.tell(&mut s, &rows).is_err(), "no ask pending");
    let e = Nsga2Step::new(
        unit(3),
        Nsga2Settings {
            population: 7,
            ..Nsga2Settings::default()
        },
        2,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("population"), "{e}");
}

//! `sfc-tune init`: a starting tuning document for any scenario's arm, its search bounds
//! scaled from the arm's torque limits and its desired trajectory (docs/tuning.md §8.15).

use sfc_docs::tuning::{LoadedTuning, PdJointSpace, SfcJointSpace, TuningDoc};
use sfc_docs::LoadedScenario;

/// Samples of the desired trajectory over [0, T] from which the ranges are measured.
pub const INIT_SAMPLES: usize = 2001;

/// What the bounds of one joint are scaled from.
#[derive(Clone, Debug, PartialEq)]
pub struct JointScale {
    /// Actuator limit L, N m.
    pub torque_limit_nm: f64,
    /// E: the largest position error the controller must act on, deg: the larger of the
    /// desired trajectory's span over [0, T] and its initial error |qd(0) - q(0)|, at least 1.
    pub position_range_deg: f64,
    /// V: the largest desired speed |qd'(t)| over [0, T], deg/s, at least 10.
    pub velocity_range_deg_s: f64,
}

/// The scales of every joint of `sc`, from [`INIT_SAMPLES`] points of its trajectory.
pub fn joint_scales(sc: &LoadedScenario) -> Vec<JointScale> {
    let n = sc.dof();
    let deg = 180.0 / std::f64::consts::PI;
    let (q, qd): (Vec<Vec<f64>>, Vec<Vec<f64>>) = sfc_docs::with_plan!(&sc.plan, |p| {
        let t_end = p.config().duration;
        (0..INIT_SAMPLES)
            .map(|k| {
                let pt = p
                    .trajectory()
                    .eval(t_end * k as f64 / (INIT_SAMPLES - 1) as f64);
                (
                    pt.q.iter().copied().collect(),
                    pt.qd.iter().copied().collect(),
                )
            })
            .unzip()
    });
    (0..n)
        .map(|j| {
            let lo = q.iter().map(|v| v[j]).fold(f64::INFINITY, f64::min);
            let hi = q.iter().map(|v| v[j]).fold(f64::NEG_INFINITY, f64::max);
            let e0 = (q[0][j] - sc.doc.initial_state.q_rad[j]).abs();
            let speed = qd.iter().map(|v| v[j].abs()).fold(0.0, f64::max);
            JointScale {
                torque_limit_nm: sc.doc.torque_limits_nm[j],
                position_range_deg: ((hi - lo).max(e0) * deg).max(1.0),
                velocity_range_deg_s: (speed * deg).max(10.0),
            }
        })
        .collect()
}

/// Rounds to 3 significant digits, so the written bounds read like a person's.
fn round3(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    // Through the decimal text, so the result is the double nearest the 3-digit decimal.
    format!("{x:.2e}").parse().unwrap_or(x)
}

/// The SFC search space of one joint (docs/tuning.md §8.15): with E, V and L of `s`,
/// P1 in [E/300, E/3], later q~ increments in [E/150, E] then [E/150, 2E]; q~' increments in
/// [V/30, 4V], then [V/150, 4V], then [V/150, 10V]; singleton increments in [L/150, L]
/// then [L/150, 2L], and Y_max = 3L. `pos`, `vel` and `out` are the counts of each.
pub fn sfc_space(s: &JointScale, pos: usize, vel: usize, out: usize) -> SfcJointSpace {
    let (e, v, l) = (
        s.position_range_deg,
        s.velocity_range_deg_s,
        s.torque_limit_nm,
    );
    let ladder = |n: usize, first: [f64; 2], next: [f64; 2], last: [f64; 2]| -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| match k {
                0 => first,
                k if k + 1 == n => last,
                _ => next,
            })
            .map(|[a, b]| [round3(a), round3(b)])
            .collect()
    };
    let singles: Vec<[f64; 2]> = (0..out)
        .map(|k| {
            let hi = if k == 0 { l } else { 2.0 * l };
            [round3(l / 150.0), round3(hi)]
        })
        .collect();
    let max = singles
        .iter()
        .map(|r| r[1])
        .sum::<f64>()
        .max(round3(3.0 * l));
    SfcJointSpace {
        position_error_increments_deg: ladder(
            pos,
            [e / 300.0, e / 3.0],
            [e / 150.0, e],
            [e / 150.0, 2.0 * e],
        ),
        velocity_error_increments_deg_s: ladder(
            vel,
            [v / 30.0, 4.0 * v],
            [v / 150.0, 4.0 * v],
            [v / 150.0, 10.0 * v],
        ),
        singleton_increments_nm: singles,
        singleton_max_nm: max,
    }
}

/// The PD search space of one joint (docs/tuning.md §8.15): around the gains that give the
/// full torque L at the error E (Kp0 = L / E[rad]) and at the speed V (Kv0 = L / V[rad/s]),
/// Kp in [Kp0/100, 100 Kp0] and Kv in [Kv0/100, 100 Kv0].
pub fn pd_space(s: &JointScale) -> PdJointSpace {
    let rad = std::f64::consts::PI / 180.0;
    let kp0 = s.torque_limit_nm / (s.position_range_deg * rad);
    let kv0 = s.torque_limit_nm / (s.velocity_range_deg_s * rad);
    PdJointSpace {
        kp: [round3(kp0 / 100.0), round3(100.0 * kp0)],
        kv: [round3(kv0 / 100.0), round3(100.0 * kv0)],
    }
}

/// A tuning document for the arm of `sc`: the embedded default's cost weights (per joint),
/// search settings (docs/tuning.md §8.11), rule table and budgets, with per-joint bounds from [`sfc_space`] and
/// [`pd_space`]. It passes [`LoadedTuning::parse`].
pub fn init_tuning(sc: &LoadedScenario) -> TuningDoc {
    let mut doc = LoadedTuning::default_doc().doc;
    let scales = joint_scales(sc);
    let n = scales.len();
    let first = doc.sfc.joints[0].clone();
    let (pos, vel, out) = (
        first.position_error_increments_deg.len(),
        first.velocity_error_increments_deg_s.len(),
        first.singleton_increments_nm.len(),
    );
    doc.sfc.joints = scales.iter().map(|s| sfc_space(s, pos, vel, out)).collect();
    doc.pd.joints = scales.iter().map(pd_space).collect();
    let c = &mut doc.cost;
    let per_joint = |v: &[f64]| vec![v[0]; n];
    c.rms_error_weight = per_joint(&c.rms_error_weight);
    c.rms_error_ss_weight = per_joint(&c.rms_error_ss_weight);
    c.rms_torque_weight = per_joint(&c.rms_torque_weight);
    c.saturation_weight = per_joint(&c.saturation_weight);
    c.peak_torque_weight = per_joint(&c.peak_torque_weight);
    c.torque_increment_weight = Vec::new();
    c.gain_cap = None;
    doc.name = Some(format!("init: {}", sc.display_name()));
    doc.description = Some(format!(
        "Written by sfc-tune init for {} (sha256 {}): the default cost per joint and search, \
         bounds scaled from each joint's torque limit L, largest position error E and desired \
         speed V (docs/tuning.md §8.15): {}.",
        sc.source,
        sc.digest,
        scales
            .iter()
            .enumerate()
            .map(|(j, s)| format!(
                "joint {} L {} N m, E {} deg, V {} deg/s",
                j + 1,
                sfc::numfmt::significant(s.torque_limit_nm, 4),
                sfc::numfmt::significant(s.position_range_deg, 4),
                sfc::numfmt::significant(s.velocity_range_deg_s, 4)
            ))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    doc
}

//! The `sfc-tune/dynamics@1` document (`dynamics --json`): the rigid-body terms of one model
//! at one state, and its text form.

use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;

/// Format tag of [`DynamicsDoc`].
pub const DYNAMICS_FORMAT: &str = "sfc-tune/dynamics@1";

/// `sfc-tune/dynamics@1`: M(q), C(q,q')q', g(q), Fv q' and the inverse-dynamics torque of one
/// of a scenario's models at one state. Vectors have one entry per joint, joint 1 first.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicsDoc {
    /// Format tag, [`DYNAMICS_FORMAT`].
    #[schemars(extend("const" = DYNAMICS_FORMAT))]
    pub format: &'static str,
    /// Scenario name or source.
    pub scenario: String,
    /// Which model: `plant (MODEL)` or `controller_model (MODEL)`.
    pub model: String,
    /// Number of joints n.
    pub joints: usize,
    /// Joint angles q, rad.
    pub q_rad: Vec<f64>,
    /// Joint velocities q', rad/s.
    pub qd_rad_s: Vec<f64>,
    /// Joint accelerations q'', rad/s^2.
    pub qdd_rad_s2: Vec<f64>,
    /// Rows of M(q), kg m^2.
    pub mass_matrix: Vec<Vec<f64>>,
    /// C(q,q') q', N m.
    pub coriolis_times_qd_nm: Vec<f64>,
    /// g(q), N m.
    pub gravity_nm: Vec<f64>,
    /// Fv q', N m.
    pub viscous_friction_nm: Vec<f64>,
    /// M(q) q'' + C(q,q') q' + g(q) + Fv q', N m (the feedforward of (11)/(16)).
    pub inverse_dynamics_nm: Vec<f64>,
}

impl DynamicsDoc {
    /// The text form `dynamics` prints: one labelled row per term, 6 decimals.
    pub fn text(&self) -> String {
        let row = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:>14.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: {}, {} joints",
            self.scenario, self.model, self.joints
        );
        // One row: the label padded to 31 columns, then the values.
        let line = |s: &mut String, label: &str, v: &[f64]| {
            let _ = writeln!(s, "{label:<31}{}", row(v));
        };
        line(&mut s, "q [rad]", &self.q_rad);
        line(&mut s, "q' [rad/s]", &self.qd_rad_s);
        line(&mut s, "q'' [rad/s^2]", &self.qdd_rad_s2);
        let _ = writeln!(s, "M(q) [kg m^2]");
        for m in &self.mass_matrix {
            line(&mut s, "", m);
        }
        line(&mut s, "C(q,q')q' [N m]", &self.coriolis_times_qd_nm);
        line(&mut s, "g(q) [N m]", &self.gravity_nm);
        line(&mut s, "Fv q' [N m]", &self.viscous_friction_nm);
        line(
            &mut s,
            "tau = M q'' + C q' + g + Fv q'",
            &self.inverse_dynamics_nm,
        );
        s
    }
}

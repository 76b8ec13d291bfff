//! The `sfc-tune/dynamics@1` document (`dynamics --json`): the rigid-body terms of one model
//! at one state, and its text form.

use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;

/// Format tag of [`DynamicsDoc`].
pub const DYNAMICS_FORMAT: &str = "sfc-tune/dynamics@1";

fn dynamics_format(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({ "type": "string", "const": DYNAMICS_FORMAT })
}

/// `sfc-tune/dynamics@1`: M(q), C(q,q')q', g(q), Fv q' and the inverse-dynamics torque of one
/// of a scenario's models at one state. Vectors have one entry per joint, joint 1 first.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicsDoc {
    /// Format tag, [`DYNAMICS_FORMAT`].
    #[schemars(schema_with = "dynamics_format")]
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
        let _ = writeln!(s, "q [rad]                        {}", row(&self.q_rad));
        let _ = writeln!(s, "q' [rad/s]                     {}", row(&self.qd_rad_s));
        let _ = writeln!(
            s,
            "q'' [rad/s^2]                  {}",
            row(&self.qdd_rad_s2)
        );
        let _ = writeln!(s, "M(q) [kg m^2]");
        for m in &self.mass_matrix {
            let _ = writeln!(s, "                               {}", row(m));
        }
        let _ = writeln!(
            s,
            "C(q,q')q' [N m]                {}",
            row(&self.coriolis_times_qd_nm)
        );
        let _ = writeln!(
            s,
            "g(q) [N m]                     {}",
            row(&self.gravity_nm)
        );
        let _ = writeln!(
            s,
            "Fv q' [N m]                    {}",
            row(&self.viscous_friction_nm)
        );
        let _ = writeln!(
            s,
            "tau = M q'' + C q' + g + Fv q' {}",
            row(&self.inverse_dynamics_nm)
        );
        s
    }
}

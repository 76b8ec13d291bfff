//! The paper's setup (docs/model.md §1.1, docs/trajectory.md §2, docs/paper-values.md §6, docs/simulation.md §7) embedded in the binary: the same bytes as the files
//! under `fixtures/paper/`, so the default run needs no file.

use crate::ControllerDoc;

/// The paper's scenario with viscous and Coulomb friction in the plant (the default).
pub fn paper_scenario_text() -> &'static str {
    include_str!("../../../fixtures/paper/scenario.json")
}

/// The paper's scenario without Coulomb friction (used for the published PD+ff check, docs/simulation.md §7).
pub fn paper_scenario_no_coulomb_text() -> &'static str {
    include_str!("../../../fixtures/paper/scenario-no-coulomb.json")
}

fn embedded(text: &str, name: &str) -> ControllerDoc {
    ControllerDoc::parse(text, name).expect("embedded fixtures are valid (tested)")
}

/// The paper's GA-tuned SFC+ff (docs/paper-values.md §6).
pub fn paper_sfc() -> ControllerDoc {
    embedded(
        include_str!("../../../fixtures/paper/sfc-ff.json"),
        "<embedded paper SFC+ff>",
    )
}

/// The paper's GA-tuned PD+ff (docs/paper-values.md §6).
pub fn paper_pd_ga() -> ControllerDoc {
    embedded(
        include_str!("../../../fixtures/paper/pd-ff-ga.json"),
        "<embedded paper PD+ff GA>",
    )
}

/// The paper's PD+ff retuned on the real arm (docs/paper-values.md §6).
pub fn paper_pd_retuned() -> ControllerDoc {
    embedded(
        include_str!("../../../fixtures/paper/pd-ff-retuned.json"),
        "<embedded paper PD+ff retuned>",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ControllerBody;

    #[test]
    fn embedded_fixtures_parse_and_carry_the_published_values() {
        match paper_sfc().body {
            ControllerBody::SfcFf(s) => {
                assert_eq!(s.len(), 2);
                assert_eq!(s[0].x1_supports, vec![6.518, 53.77, 125.5]);
                assert_eq!(s[1].singletons, vec![15.0, 180.0]);
            }
            _ => panic!("paper SFC fixture is not sfc_ff"),
        }
        match paper_pd_ga().body {
            ControllerBody::PdFf { kp, kv } => {
                assert_eq!(kp, vec![70.7137, 9.5283]);
                assert_eq!(kv, vec![16.1162, 4.377]);
            }
            _ => panic!("paper PD fixture is not pd_ff"),
        }
        match paper_pd_retuned().body {
            ControllerBody::PdFf { kp, kv } => {
                assert_eq!(kp, vec![70.7137, 41.7283]);
                assert_eq!(kv, vec![11.1162, 4.377]);
            }
            _ => panic!("paper retuned PD fixture is not pd_ff"),
        }
    }
}

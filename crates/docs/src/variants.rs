//! Plant variants for robust tuning and robustness evaluation (docs/rig.md §9.6): named plant
//! and rig parameters perturbed by seeded distributions, applied to a scenario document.
//!
//! Each variant is the scenario with its `plant` (never the controller model: the controller
//! keeps its nominal feedforward) and `rig` changed, parsed and validated like any scenario.
//! Draws happen in document order (variant, then parameter, then joint), from one ChaCha8
//! generator seeded with the given seed, so the same seed gives the same variants on any
//! machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::scenario::{LoadedScenario, ScenarioDoc};
use crate::DocError;

/// A perturbed parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ParameterName {
    /// Link mass (two-link: m_j; chain: link j's `mass_kg`), relative.
    Mass,
    /// Link inertia about its centre of mass (two-link: I_j; chain: the whole tensor of link
    /// j), relative.
    Inertia,
    /// Centre-of-mass distance (two-link: lc_j; chain: link j's `com_m` vector), relative.
    Com,
    /// Viscous friction coefficient of joint j, relative.
    Viscous,
    /// Coulomb friction level of joint j (the plant's, and both levels of a rig friction law),
    /// relative.
    Coulomb,
    /// The rig's amplifier gain of joint j (needs a `rig` section), relative to its value.
    AmplifierGain,
    /// The rig's delay in samples (one value for the arm; `values` only).
    DelaySamples,
    /// The rig's noise seed: a fresh seed per variant from the variant generator (no
    /// distribution).
    NoiseSeed,
}

impl ParameterName {
    fn per_joint(self) -> bool {
        !matches!(self, ParameterName::DelaySamples | ParameterName::NoiseSeed)
    }

    fn name(self) -> &'static str {
        match self {
            ParameterName::Mass => "mass",
            ParameterName::Inertia => "inertia",
            ParameterName::Com => "com",
            ParameterName::Viscous => "viscous",
            ParameterName::Coulomb => "coulomb",
            ParameterName::AmplifierGain => "amplifier_gain",
            ParameterName::DelaySamples => "delay_samples",
            ParameterName::NoiseSeed => "noise_seed",
        }
    }
}

/// One perturbed parameter and its distribution: exactly one of `relative` and `values`
/// (neither for `noise_seed`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// The parameter.
    pub name: ParameterName,
    /// Joints it applies to, 1-based (default: every joint); per-joint parameters only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<usize>>,
    /// `[lo, hi]`: the nominal value times `1 + U(lo, hi)`, drawn independently per joint
    /// (lo <= hi, lo > -1). `[-0.1, 0.1]` is +-10 %; `[-0.5, 1.5]` is x0.5 to x2.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative: Option<[f64; 2]>,
    /// Absolute values, one drawn uniformly per variant (and joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

/// Checks a list of perturbations for an `n`-joint scenario; `field` prefixes the paths
/// in errors (e.g. `robust.parameters`).
pub fn validate_perturbations(
    list: &[Perturbation],
    n: usize,
    source: &str,
    field: &str,
) -> Result<(), DocError> {
    for (i, p) in list.iter().enumerate() {
        let at = |f: &str| format!("{field}[{i}]{f}");
        let err = |f: &str, m: String| Err(DocError::new(source, at(f), m));
        if let Some(js) = &p.joints {
            if !p.name.per_joint() {
                return err(
                    ".joints",
                    format!("{} is not a per-joint parameter", p.name.name()),
                );
            }
            if js.is_empty() {
                return err(".joints", "must name at least one joint".into());
            }
            if let Some(j) = js.iter().find(|j| !(1..=n).contains(*j)) {
                return err(
                    ".joints",
                    format!("joint {j} does not exist: the arm has joints 1 to {n}"),
                );
            }
        }
        match (p.name, &p.relative, &p.values) {
            (ParameterName::NoiseSeed, None, None) => {}
            (ParameterName::NoiseSeed, _, _) => {
                return err(
                    "",
                    "noise_seed takes no distribution (a fresh seed per variant)".into(),
                )
            }
            (ParameterName::DelaySamples, Some(_), _) => {
                return err(".relative", "delay_samples takes a list of `values`".into())
            }
            (_, Some(_), Some(_)) | (_, None, None) => {
                return err("", "give exactly one of `relative` and `values`".into())
            }
            (_, Some([lo, hi]), None) => {
                if !(lo.is_finite() && *hi <= MAX_RELATIVE && *lo > -1.0 && lo <= hi) {
                    return err(
                        ".relative",
                        format!(
                            "must be finite with -1 < lo <= hi <= {MAX_RELATIVE}, got [{lo}, {hi}]"
                        ),
                    );
                }
            }
            (_, None, Some(v)) => {
                if v.is_empty() {
                    return err(".values", "must hold at least one value".into());
                }
                if let Some((k, x)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
                {
                    return err(
                        &format!(".values[{k}]"),
                        format!("must be finite and >= 0, got {x}"),
                    );
                }
            }
        }
    }
    Ok(())
}

/// Largest upper end of a `relative` range: a parameter at most 1001 times its nominal value
/// (a wider range is a typing error, and its width would overflow the sampler).
pub const MAX_RELATIVE: f64 = 1000.0;

/// The value a perturbation gives for nominal value `x`.
fn draw(p: &Perturbation, x: f64, rng: &mut ChaCha8Rng) -> f64 {
    match (&p.relative, &p.values) {
        (Some([lo, hi]), _) => x * (1.0 + rng.gen_range(*lo..=*hi)),
        (None, Some(v)) => v[rng.gen_range(0..v.len())],
        (None, None) => x,
    }
}

/// Applies one draw of every perturbation to `doc` (in list order, joint order).
fn perturb(doc: &mut ScenarioDoc, list: &[Perturbation], n: usize, rng: &mut ChaCha8Rng) {
    for p in list {
        if !p.name.per_joint() {
            // `variants` refuses these without a rig section.
            let Some(rig) = doc.rig.as_mut() else {
                continue;
            };
            match p.name {
                ParameterName::DelaySamples => {
                    rig.delay_samples = draw(p, rig.delay_samples, rng);
                }
                _ => rig.noise_seed = rng.gen(),
            }
            continue;
        }
        let joints: Vec<usize> = match &p.joints {
            Some(js) => js.iter().map(|j| j - 1).collect(),
            None => (0..n).collect(),
        };
        for j in joints {
            perturb_joint(doc, p, j, rng);
        }
    }
}

fn perturb_joint(doc: &mut ScenarioDoc, p: &Perturbation, j: usize, rng: &mut ChaCha8Rng) {
    let scale = |x: &mut f64, rng: &mut ChaCha8Rng| *x = draw(p, *x, rng);
    match p.name {
        ParameterName::AmplifierGain => {
            if let Some(r) = doc.rig.as_mut().and_then(|r| r.joints.get_mut(j)) {
                scale(&mut r.amplifier_gain, rng);
            }
            return;
        }
        ParameterName::Coulomb => {
            // One draw per joint: a relative one scales the plant's level and the rig law's
            // levels alike (the factor applied to 1), a value replaces them all.
            let x = draw(p, 1.0, rng);
            let relative = p.relative.is_some();
            let apply = |v: &mut f64| *v = if relative { *v * x } else { x };
            doc.plant.coulomb_nm_mut(j).for_each(apply);
            if let Some(fr) = doc
                .rig
                .as_mut()
                .and_then(|r| r.joints.get_mut(j))
                .and_then(|r| r.friction.as_mut())
            {
                apply(&mut fr.coulomb_positive_nm);
                apply(&mut fr.coulomb_negative_nm);
            }
            return;
        }
        _ => {}
    }
    if let Some(a) = doc.plant.params.as_mut() {
        let slot = match (p.name, j) {
            (ParameterName::Mass, 0) => &mut a.m1_kg,
            (ParameterName::Mass, _) => &mut a.m2_kg,
            (ParameterName::Inertia, 0) => &mut a.i1_kg_m2,
            (ParameterName::Inertia, _) => &mut a.i2_kg_m2,
            (ParameterName::Com, 0) => &mut a.lc1_m,
            (ParameterName::Com, _) => &mut a.lc2_m,
            (_, j) => &mut a.viscous_friction_nm_s_rad[j.min(1)],
        };
        scale(slot, rng);
    }
    if let Some(l) = doc.plant.chain.as_mut().and_then(|c| c.links.get_mut(j)) {
        match p.name {
            ParameterName::Mass => scale(&mut l.mass_kg, rng),
            ParameterName::Inertia => {
                // One factor for the whole tensor keeps it positive semi-definite.
                let mut f = 1.0;
                scale(&mut f, rng);
                l.inertia_kg_m2.iter_mut().for_each(|x| *x *= f);
            }
            ParameterName::Com => {
                let mut f = 1.0;
                scale(&mut f, rng);
                l.com_m.iter_mut().for_each(|x| *x *= f);
            }
            _ => scale(&mut l.viscous_friction_nm_s_rad, rng),
        }
    }
}

/// `count` variants of `scenario` under `list`, drawn from `seed`, each parsed and validated
/// (named `<source> variant v`); with `nominal`, the unperturbed scenario comes first.
/// The variants' documents are built from the document as read.
pub fn variants(
    scenario: &LoadedScenario,
    list: &[Perturbation],
    count: usize,
    seed: u64,
    nominal: bool,
) -> Result<Vec<LoadedScenario>, DocError> {
    let n = scenario.dof();
    validate_perturbations(list, n, &scenario.source, "parameters")?;
    if scenario.doc.rig.is_none() {
        let rig_only = [
            ParameterName::AmplifierGain,
            ParameterName::DelaySamples,
            ParameterName::NoiseSeed,
        ];
        if let Some((i, p)) = list
            .iter()
            .enumerate()
            .find(|(_, p)| rig_only.contains(&p.name))
        {
            return Err(DocError::new(
                &scenario.source,
                format!("parameters[{i}]"),
                format!(
                    "{} perturbs the scenario's rig, and this scenario has no `rig` section",
                    p.name.name()
                ),
            ));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count + usize::from(nominal));
    if nominal {
        out.push(reparse(
            &scenario.doc,
            &format!("{} (nominal)", scenario.source),
        )?);
    }
    for v in 0..count {
        let mut doc = scenario.doc.clone();
        perturb(&mut doc, list, n, &mut rng);
        out.push(reparse_variant(
            &doc,
            &format!("{} variant {}", scenario.source, v + 1),
            scenario,
        )?);
    }
    Ok(out)
}

fn reparse(doc: &ScenarioDoc, source: &str) -> Result<LoadedScenario, DocError> {
    LoadedScenario::parse(&variant_text(doc, source)?, source)
}

/// [`reparse`] of a variant of `nominal`, sharing its references where they are the same.
fn reparse_variant(
    doc: &ScenarioDoc,
    source: &str,
    nominal: &LoadedScenario,
) -> Result<LoadedScenario, DocError> {
    LoadedScenario::parse_variant(&variant_text(doc, source)?, source, nominal)
}

fn variant_text(doc: &ScenarioDoc, source: &str) -> Result<String, DocError> {
    serde_json::to_string(doc)
        .map_err(|e| DocError::new(source, "", format!("cannot serialise the variant: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::load_scenario;

    fn pert(
        name: ParameterName,
        relative: Option<[f64; 2]>,
        values: Option<Vec<f64>>,
    ) -> Perturbation {
        Perturbation {
            name,
            joints: None,
            relative,
            values,
        }
    }

    #[test]
    fn variants_stay_in_their_ranges_and_repeat_for_a_seed() {
        let sc = load_scenario(None).unwrap();
        let list = vec![
            pert(ParameterName::Mass, Some([-0.1, 0.1]), None),
            pert(ParameterName::Coulomb, Some([-0.5, 1.5]), None),
        ];
        let a = variants(&sc, &list, 20, 3, true).unwrap();
        let b = variants(&sc, &list, 20, 3, true).unwrap();
        assert_eq!(a.len(), 21);
        assert_eq!(a[0].doc, sc.doc);
        let p0 = sc.doc.plant.params.as_ref().unwrap();
        let mut distinct = std::collections::BTreeSet::new();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.doc, y.doc);
            let p = x.doc.plant.params.as_ref().unwrap();
            let r = p.m1_kg / p0.m1_kg;
            assert!((0.9..=1.1).contains(&r), "{r}");
            let c = p.coulomb_friction_nm.unwrap()[1] / p0.coulomb_friction_nm.unwrap()[1];
            assert!((0.5..=2.5).contains(&c), "{c}");
            // The controller model is never perturbed.
            assert_eq!(x.doc.controller_model, sc.doc.controller_model);
            distinct.insert(p.m2_kg.to_bits());
        }
        assert!(distinct.len() > 15);
        let c = variants(&sc, &list, 20, 4, false).unwrap();
        assert_ne!(c[0].doc, a[1].doc);
    }

    /// `v`, a variant's plan, shares the references of `nominal`'s plan; `alone`, the same
    /// document parsed on its own, does not, and simulates `ctrl` bit for bit as `v` does
    /// (metrics printed round-trip exact).
    fn check_shared<P: robot::RobotModel<N> + 'static, const N: usize>(
        v: &sim::SimPlan<P, N>,
        nominal: &crate::AnyPlan,
        alone: &crate::AnyPlan,
        ctrl: &crate::ControllerDoc,
    ) {
        let n = nominal
            .downcast::<P, N>()
            .expect("a variant has the nominal's plan type");
        let a = alone
            .downcast::<P, N>()
            .expect("the same document, the same type");
        assert!(v.shares_references_with(n));
        assert!(!a.shares_references_with(n));
        let c = ctrl.build::<N>("controller").unwrap();
        assert_eq!(
            format!("{:?}", v.metrics(&c)),
            format!("{:?}", a.metrics(&c))
        );
    }

    /// Whether `p` shares the references of the plan `nominal`.
    fn shares<P: robot::RobotModel<N> + 'static, const N: usize>(
        p: &sim::SimPlan<P, N>,
        nominal: &crate::AnyPlan,
    ) -> bool {
        nominal
            .downcast::<P, N>()
            .is_some_and(|n| p.shares_references_with(n))
    }

    /// Plant variants of `sc` share its references and simulate as if computed again.
    fn shared_references_simulate_as_computed_ones(sc: &LoadedScenario, controller: &str) {
        let list = vec![
            pert(ParameterName::Mass, Some([-0.2, 0.2]), None),
            pert(ParameterName::Inertia, Some([-0.2, 0.2]), None),
            pert(ParameterName::Viscous, Some([-0.2, 0.2]), None),
        ];
        let ctrl = crate::load_controller(std::path::Path::new(controller)).unwrap();
        for v in variants(sc, &list, 3, 11, false).unwrap() {
            let alone = LoadedScenario::parse(&variant_text(&v.doc, "x").unwrap(), "x").unwrap();
            crate::with_plan!(&v.plan, |p| check_shared(p, &sc.plan, &alone.plan, &ctrl));
        }
        // Another trajectory: the references are computed, not shared.
        let mut doc = sc.doc.clone();
        match &mut doc.trajectory {
            crate::scenario::TrajectoryDoc::ExpSine { joints } => joints[0].c_rad *= 0.99,
            crate::scenario::TrajectoryDoc::Quintic { joints } => joints[0].qf_rad *= 0.99,
        }
        let other = reparse_variant(&doc, "other", sc).unwrap();
        let shared = crate::with_plan!(&other.plan, |p| shares(p, &sc.plan));
        assert!(
            !shared,
            "another trajectory shares the nominal's references"
        );
    }

    #[test]
    fn plant_variants_share_the_nominal_references() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
        let paper = load_scenario(None).unwrap();
        shared_references_simulate_as_computed_ones(&paper, &format!("{root}/paper/pd-ff-ga.json"));
        let puma = load_scenario(Some(std::path::Path::new(&format!(
            "{root}/puma560/scenario.json"
        ))))
        .unwrap();
        shared_references_simulate_as_computed_ones(&puma, &format!("{root}/puma560/pd-ff.json"));
    }

    #[test]
    fn bad_perturbations_name_the_field() {
        let sc = load_scenario(None).unwrap();
        let cases = [
            (pert(ParameterName::Mass, None, None), "parameters[0]"),
            (
                pert(ParameterName::Mass, Some([0.2, 0.1]), None),
                "parameters[0].relative",
            ),
            (
                pert(ParameterName::DelaySamples, Some([0.0, 1.0]), None),
                "parameters[0].relative",
            ),
            (
                pert(ParameterName::Viscous, None, Some(vec![])),
                "parameters[0].values",
            ),
            (
                Perturbation {
                    joints: Some(vec![3]),
                    ..pert(ParameterName::Mass, Some([0.0, 0.1]), None)
                },
                "parameters[0].joints",
            ),
        ];
        for (p, field) in cases {
            let Err(e) = variants(&sc, &[p], 2, 0, false) else {
                panic!("accepted a bad perturbation for {field}");
            };
            assert_eq!(e.field, field, "{e}");
        }
    }
}

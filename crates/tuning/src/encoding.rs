//! Genome <-> controller encodings: SFC+ff under the sectorial constraints (every genome a
//! valid SFC by construction, inert parameters left out) and PD+ff gains.
//!
//! SFC genome, joint after joint: the free increments of the q~ supports, of the q~'
//! supports, of the singletons (each a gene on the document's [`GeneScale`]), then, in
//! rule-search mode, [`crate::rules::rule_genes`] genes in [0, 1] for the joint's rule table.
//! Supports are P_k = d_1 + ... + d_k, singletons Y_k = e_1 + ... + e_k: positive, strictly
//! increasing, Y_m' <= sum of the upper bounds <= `singleton_max_nm`.
//!
//! Inert parameters (fixed rule table only): a support or singleton that cannot change phi
//! under the table ([`crate::rules::inert_supports`], [`crate::rules::inert_singletons`]) gets no gene;
//! its increment is fixed at the centre of its gene interval (the arithmetic midpoint of its
//! bounds on the linear scale, their geometric mean on the log scale), which keeps the
//! ordering valid. With the paper's Table 1 that is P2, P3 of both inputs of every joint.

use robot::Vector;
use serde::{Deserialize, Serialize};
use sfc::{Family, Inference, Input, Sfc, SfcSpec};
use sfc_docs::{AnyController, ControllerBody, ControllerDoc};
use sim::{PdFf, SfcFf};

use crate::rules::{decode_rules, inert_singletons, inert_supports, rule_genes};
use ga::Bounds;
use sfc_docs::tuning::{GeneScale, PdSpace, Range, SfcSpace};

/// Which controller kind a run tunes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// SFC + feedforward (16).
    Sfc,
    /// PD + feedforward (11).
    Pd,
}

impl ControllerKind {
    /// `"sfc"` or `"pd"` (run names in checkpoints, file names).
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Sfc => "sfc",
            ControllerKind::Pd => "pd",
        }
    }
}

/// A parameter left out of the search because it cannot change the controller's output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InertParameter {
    /// Joint, 1-based.
    pub joint: usize,
    /// Controller-document field, e.g. `"position_error_supports_deg"`.
    pub field: String,
    /// 1-based index within the field (P_k, Y_k).
    pub index: usize,
    /// The value it was set to.
    pub value: f64,
    /// Why it is inert.
    pub reason: String,
}

/// A searched parameter that ended close to one of its bounds (within [`NEAR_BOUND`] of the
/// gene range): the bound, not the arm, may be what fixed it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearBound {
    /// Joint, 1-based.
    pub joint: usize,
    /// Search-space field, e.g. `"position_error_increments_deg"` or `"kp"`.
    pub field: String,
    /// 1-based index within the field (1 for a PD gain).
    pub index: usize,
    /// The parameter's value (units of the field).
    pub value: f64,
    /// `"lower"` or `"upper"`.
    pub bound: String,
    /// The bound's value (units of the field).
    pub bound_value: f64,
}

/// Fraction of a gene's range (in gene space: log space for log-scaled genes) within which
/// a tuned parameter counts as sitting at a bound.
pub const NEAR_BOUND: f64 = 0.01;

#[derive(Clone, Debug)]
enum Slot {
    Gene(usize),
    Fixed(f64),
}

#[derive(Clone, Debug)]
struct JointLayout {
    x1: Vec<Slot>,
    x2: Vec<Slot>,
    y: Vec<Slot>,
    x1_ranges: Vec<Range>,
    x2_ranges: Vec<Range>,
    y_ranges: Vec<Range>,
    rule_start: Option<usize>,
}

/// The SFC+ff search space of a tuning document, as a genome layout.
#[derive(Clone, Debug)]
pub struct SfcEncoding {
    family: Family,
    inference: Inference,
    rules: Vec<Vec<i32>>,
    search_rules: bool,
    scale: GeneScale,
    joints: Vec<JointLayout>,
    bounds: Bounds,
    m1: usize,
    m2: usize,
}

fn to_gene(scale: GeneScale, v: f64) -> f64 {
    match scale {
        GeneScale::Linear => v,
        GeneScale::Log => v.ln(),
    }
}

fn from_gene(scale: GeneScale, g: f64, r: Range) -> f64 {
    let v = match scale {
        GeneScale::Linear => g,
        GeneScale::Log => g.exp(),
    };
    // exp(ln(hi)) may land an ulp outside; the bounds are part of the guarantees.
    v.clamp(r[0], r[1])
}

fn centre(scale: GeneScale, r: Range) -> f64 {
    match scale {
        GeneScale::Linear => 0.5 * (r[0] + r[1]),
        GeneScale::Log => (r[0] * r[1]).sqrt(),
    }
}

impl SfcEncoding {
    /// The layout of `space`.
    ///
    /// # Panics
    /// If `space` fails [`crate::TuningDoc::validate`] (e.g. a range with
    /// lo >= hi); [`crate::TuneRun::new`] validates first.
    pub fn new(space: &SfcSpace) -> SfcEncoding {
        let rules = space.rules.clone();
        let (m1, m2) = (rules[0].len() / 2, rules.len() / 2);
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        let mut joints = Vec::new();
        let scale = space.gene_scale;
        for jt in &space.joints {
            let mp = jt.singleton_increments_nm.len();
            let (ix1, ix2, iy) = if space.search_rules {
                (Vec::new(), Vec::new(), Vec::new())
            } else {
                (
                    inert_supports(&rules, space.family, space.inference, Input::X1),
                    inert_supports(&rules, space.family, space.inference, Input::X2),
                    inert_singletons(&rules, mp),
                )
            };
            let mut slots = |ranges: &[Range], inert: &[usize]| -> Vec<Slot> {
                ranges
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        if inert.contains(&k) {
                            Slot::Fixed(centre(scale, *r))
                        } else {
                            lo.push(to_gene(scale, r[0]));
                            hi.push(to_gene(scale, r[1]));
                            Slot::Gene(lo.len() - 1)
                        }
                    })
                    .collect()
            };
            let x1 = slots(&jt.position_error_increments_deg, &ix1);
            let x2 = slots(&jt.velocity_error_increments_deg_s, &ix2);
            let y = slots(&jt.singleton_increments_nm, &iy);
            let rule_start = space.search_rules.then(|| {
                let start = lo.len();
                for _ in 0..rule_genes(m1, m2) {
                    lo.push(0.0);
                    hi.push(1.0);
                }
                start
            });
            joints.push(JointLayout {
                x1,
                x2,
                y,
                x1_ranges: jt.position_error_increments_deg.clone(),
                x2_ranges: jt.velocity_error_increments_deg_s.clone(),
                y_ranges: jt.singleton_increments_nm.clone(),
                rule_start,
            });
        }
        SfcEncoding {
            family: space.family,
            inference: space.inference,
            rules,
            search_rules: space.search_rules,
            scale,
            joints,
            bounds: Bounds::new(lo, hi).expect("validated ranges give valid bounds"),
            m1,
            m2,
        }
    }

    /// Gene bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.joints.len()
    }

    fn cumulative(&self, g: &[f64], slots: &[Slot], ranges: &[Range]) -> Vec<f64> {
        let mut acc = 0.0;
        slots
            .iter()
            .zip(ranges)
            .map(|(s, r)| {
                acc += match *s {
                    Slot::Gene(i) => from_gene(self.scale, g[i], *r),
                    Slot::Fixed(v) => v,
                };
                acc
            })
            .collect()
    }

    /// The SFC descriptions of every joint (valid by construction).
    pub fn specs(&self, genome: &[f64]) -> Vec<SfcSpec> {
        self.joints
            .iter()
            .map(|j| SfcSpec {
                family: self.family,
                inference: self.inference,
                x1_supports: self.cumulative(genome, &j.x1, &j.x1_ranges),
                x2_supports: self.cumulative(genome, &j.x2, &j.x2_ranges),
                singletons: self.cumulative(genome, &j.y, &j.y_ranges),
                rules: match j.rule_start {
                    Some(s) => decode_rules(
                        &genome[s..s + rule_genes(self.m1, self.m2)],
                        self.m1,
                        self.m2,
                        j.y.len(),
                    ),
                    None => self.rules.clone(),
                },
            })
            .collect()
    }

    /// The controller of `genome` for an `N`-joint arm; an error (never expected: the
    /// encoding is valid by construction) carries the sectorial violation.
    pub fn controller<const N: usize>(&self, genome: &[f64]) -> Result<SfcFf<N>, String> {
        let sfcs: Vec<Sfc> = self
            .specs(genome)
            .into_iter()
            .enumerate()
            .map(|(i, s)| Sfc::new(s).map_err(|e| format!("joint {}, {e}", i + 1)))
            .collect::<Result<_, _>>()?;
        let arr: [Sfc; N] = sfcs
            .try_into()
            .map_err(|v: Vec<Sfc>| format!("{} SFCs for an arm of {N} joints", v.len()))?;
        Ok(SfcFf::new(arr))
    }

    /// The inert parameters of `genome`'s controller with their values. With a fixed table
    /// these are the parameters left out of the search; in rule-search mode they are found
    /// on each joint's decoded table (they were searched, but turned out not to matter).
    pub fn inert(&self, genome: &[f64]) -> Vec<InertParameter> {
        let mut out = Vec::new();
        for (j, s) in self.specs(genome).iter().enumerate() {
            let mp = s.singletons.len();
            for (input, field, vals, what) in [
                (
                    Some(Input::X1),
                    "position_error_supports_deg",
                    &s.x1_supports,
                    "q~ (columns)",
                ),
                (
                    Some(Input::X2),
                    "velocity_error_supports_deg_s",
                    &s.x2_supports,
                    "q~' (rows)",
                ),
                (None, "output_singletons_nm", &s.singletons, ""),
            ] {
                let (idx, reason) = match input {
                    Some(inp) => (
                        inert_supports(&s.rules, s.family, s.inference, inp),
                        format!(
                            "adjacent sets of {what} have identical consequents in the rule table, \
                             so with product inference only the sum of their memberships enters phi"
                        ),
                    ),
                    None => (
                        inert_singletons(&s.rules, mp),
                        "no rule refers to this singleton".to_string(),
                    ),
                };
                for k in idx {
                    out.push(InertParameter {
                        joint: j + 1,
                        field: field.to_string(),
                        index: k + 1,
                        value: vals[k],
                        reason: reason.clone(),
                    });
                }
            }
        }
        out
    }

    /// The genome that reproduces `specs` (phi-equivalent: inert parameters are ignored),
    /// or the first parameter outside the search space. Fixed-table mode only.
    pub fn encode(&self, specs: &[SfcSpec]) -> Result<Vec<f64>, String> {
        if self.search_rules {
            return Err("encode is only defined for a fixed rule table".into());
        }
        if specs.len() != self.joints.len() {
            return Err(format!(
                "{} joints, expected {}",
                specs.len(),
                self.joints.len()
            ));
        }
        let mut g = vec![0.0; self.bounds.dim()];
        for (j, (lay, s)) in self.joints.iter().zip(specs).enumerate() {
            if s.rules != self.rules || s.family != self.family || s.inference != self.inference {
                return Err(format!(
                    "joint {}: different rule table, family or inference",
                    j + 1
                ));
            }
            for (name, slots, ranges, vals) in [
                (
                    "position_error_supports_deg",
                    &lay.x1,
                    &lay.x1_ranges,
                    &s.x1_supports,
                ),
                (
                    "velocity_error_supports_deg_s",
                    &lay.x2,
                    &lay.x2_ranges,
                    &s.x2_supports,
                ),
                ("output_singletons_nm", &lay.y, &lay.y_ranges, &s.singletons),
            ] {
                if vals.len() != slots.len() {
                    return Err(format!(
                        "joint {}: {name} has {} values, expected {}",
                        j + 1,
                        vals.len(),
                        slots.len()
                    ));
                }
                // A free support must sit at its given absolute value (a breakpoint of
                // phi); a fixed (inert) one may differ, shifting the increments above it.
                let mut prev = 0.0;
                for (k, (slot, r)) in slots.iter().zip(ranges).enumerate() {
                    match *slot {
                        Slot::Gene(i) => {
                            let d = vals[k] - prev;
                            if !(d >= r[0] && d <= r[1]) {
                                return Err(format!(
                                    "joint {}: {name}[{}] = {} needs increment {d}, outside the bounds [{}, {}]",
                                    j + 1, k + 1, vals[k], r[0], r[1]
                                ));
                            }
                            g[i] = to_gene(self.scale, d);
                            prev = vals[k];
                        }
                        Slot::Fixed(v) => prev += v,
                    }
                }
            }
        }
        Ok(g)
    }

    /// A stable description of the layout (for the run digest).
    pub fn describe(&self) -> String {
        format!(
            "sfc;family={:?};inference={:?};rules={:?};search_rules={};scale={:?};m=({},{});joints={}",
            self.family,
            self.inference,
            self.rules,
            self.search_rules,
            self.scale,
            self.m1,
            self.m2,
            self.joints.len()
        )
    }
}

/// The PD+ff search space: genome `[kp_1, kv_1, kp_2, kv_2, ...]` on the document's scale.
#[derive(Clone, Debug)]
pub struct PdEncoding {
    scale: GeneScale,
    ranges: Vec<Range>,
    bounds: Bounds,
}

impl PdEncoding {
    /// The layout of `space`.
    ///
    /// # Panics
    /// If `space` fails [`crate::TuningDoc::validate`].
    pub fn new(space: &PdSpace) -> PdEncoding {
        let ranges: Vec<Range> = space.joints.iter().flat_map(|j| [j.kp, j.kv]).collect();
        let lo = ranges
            .iter()
            .map(|r| to_gene(space.gene_scale, r[0]))
            .collect();
        let hi = ranges
            .iter()
            .map(|r| to_gene(space.gene_scale, r[1]))
            .collect();
        PdEncoding {
            scale: space.gene_scale,
            bounds: Bounds::new(lo, hi).expect("validated ranges give valid bounds"),
            ranges,
        }
    }

    /// Gene bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.ranges.len() / 2
    }

    /// (Kp, Kv) per joint, N m/rad and N m s/rad.
    pub fn gains(&self, genome: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let v: Vec<f64> = genome
            .iter()
            .zip(&self.ranges)
            .map(|(&g, r)| from_gene(self.scale, g, *r))
            .collect();
        (
            v.iter().step_by(2).copied().collect(),
            v.iter().skip(1).step_by(2).copied().collect(),
        )
    }

    /// The controller of `genome`.
    pub fn controller<const N: usize>(&self, genome: &[f64]) -> PdFf<N> {
        let (kp, kv) = self.gains(genome);
        PdFf::new(
            Vector::<N>::from_column_slice(&kp),
            Vector::<N>::from_column_slice(&kv),
        )
    }

    /// The genome of the gains `kp`, `kv`, or the first gain outside the bounds.
    pub fn encode(&self, kp: &[f64], kv: &[f64]) -> Result<Vec<f64>, String> {
        if kp.len() != self.joints() || kv.len() != self.joints() {
            return Err(format!("expected {} joints", self.joints()));
        }
        let mut g = Vec::new();
        for (j, (&p, &v)) in kp.iter().zip(kv).enumerate() {
            for (name, x, r) in [
                ("kp", p, self.ranges[2 * j]),
                ("kv", v, self.ranges[2 * j + 1]),
            ] {
                if !(x >= r[0] && x <= r[1]) {
                    return Err(format!(
                        "joint {}: {name} = {x} outside [{}, {}]",
                        j + 1,
                        r[0],
                        r[1]
                    ));
                }
                g.push(to_gene(self.scale, x));
            }
        }
        Ok(g)
    }

    /// A stable description of the layout (for the run digest).
    pub fn describe(&self) -> String {
        format!("pd;scale={:?};joints={}", self.scale, self.joints())
    }
}

/// Either encoding.
#[derive(Clone, Debug)]
pub enum Encoding {
    /// SFC+ff.
    Sfc(SfcEncoding),
    /// PD+ff.
    Pd(PdEncoding),
}

impl Encoding {
    /// Controller kind.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Encoding::Sfc(_) => ControllerKind::Sfc,
            Encoding::Pd(_) => ControllerKind::Pd,
        }
    }

    /// Gene bounds.
    pub fn bounds(&self) -> &Bounds {
        match self {
            Encoding::Sfc(e) => e.bounds(),
            Encoding::Pd(e) => e.bounds(),
        }
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        match self {
            Encoding::Sfc(e) => e.joints(),
            Encoding::Pd(e) => e.joints(),
        }
    }

    /// The controller of `genome` for an `N`-joint arm.
    pub fn controller<const N: usize>(&self, genome: &[f64]) -> Result<AnyController<N>, String> {
        match self {
            Encoding::Sfc(e) => e.controller(genome).map(AnyController::Sfc),
            Encoding::Pd(e) => Ok(AnyController::Pd(e.controller(genome))),
        }
    }

    /// The controller definition body of `genome`.
    pub fn body(&self, genome: &[f64]) -> ControllerBody {
        match self {
            Encoding::Sfc(e) => ControllerBody::SfcFf(e.specs(genome)),
            Encoding::Pd(e) => {
                let (kp, kv) = e.gains(genome);
                ControllerBody::PdFf { kp, kv }
            }
        }
    }

    /// Inert parameters of `genome`'s controller (none for PD+ff).
    pub fn inert(&self, genome: &[f64]) -> Vec<InertParameter> {
        match self {
            Encoding::Sfc(e) => e.inert(genome),
            Encoding::Pd(_) => Vec::new(),
        }
    }

    /// The genome reproducing a controller definition of this kind, or why it lies outside
    /// the search space.
    pub fn encode(&self, doc: &ControllerDoc) -> Result<Vec<f64>, String> {
        match (self, &doc.body) {
            (Encoding::Sfc(e), ControllerBody::SfcFf(specs)) => e.encode(specs),
            (Encoding::Pd(e), ControllerBody::PdFf { kp, kv }) => e.encode(kp, kv),
            _ => Err("controller kind does not match the encoding".into()),
        }
    }

    /// A stable description of the layout (for the run digest).
    pub fn describe(&self) -> String {
        match self {
            Encoding::Sfc(e) => e.describe(),
            Encoding::Pd(e) => e.describe(),
        }
    }

    /// Every searched support increment, singleton increment or gain of `genome` that lies
    /// within [`NEAR_BOUND`] of its gene range from a bound (rule genes are not reported).
    pub fn near_bounds(&self, genome: &[f64]) -> Vec<NearBound> {
        // (joint, field, index, range, gene) of each searched parameter.
        let mut params: Vec<(usize, &str, usize, Range, usize)> = Vec::new();
        let scale = match self {
            Encoding::Sfc(e) => {
                for (j, jt) in e.joints.iter().enumerate() {
                    for (field, slots, ranges) in [
                        ("position_error_increments_deg", &jt.x1, &jt.x1_ranges),
                        ("velocity_error_increments_deg_s", &jt.x2, &jt.x2_ranges),
                        ("singleton_increments_nm", &jt.y, &jt.y_ranges),
                    ] {
                        for (k, (s, r)) in slots.iter().zip(ranges).enumerate() {
                            if let Slot::Gene(i) = s {
                                params.push((j + 1, field, k + 1, *r, *i));
                            }
                        }
                    }
                }
                e.scale
            }
            Encoding::Pd(e) => {
                for (i, r) in e.ranges.iter().enumerate() {
                    params.push((i / 2 + 1, if i % 2 == 0 { "kp" } else { "kv" }, 1, *r, i));
                }
                e.scale
            }
        };
        let b = self.bounds();
        params
            .into_iter()
            .filter_map(|(joint, field, index, r, i)| {
                let (lo, hi) = (b.lo()[i], b.hi()[i]);
                let f = (genome[i] - lo) / (hi - lo);
                let bound = if f <= NEAR_BOUND {
                    ("lower", r[0])
                } else if f >= 1.0 - NEAR_BOUND {
                    ("upper", r[1])
                } else {
                    return None;
                };
                Some(NearBound {
                    joint,
                    field: field.to_string(),
                    index,
                    value: from_gene(scale, genome[i], r),
                    bound: bound.0.to_string(),
                    bound_value: bound.1,
                })
            })
            .collect()
    }
}

//! The C feedforward of a serial-chain controller model (`serial_chain`, `urdf`): one recursive
//! Newton-Euler pass plus `Fv qd'` (docs/model.md §1.2.4, docs/export.md §11.4), with the link
//! constants of [`robot::SerialChain::rnea_links`] as `static const` data and the arithmetic of
//! `SerialChain::rnea` repeated operation for operation (same products, same sums in the same
//! order), so that it differs from the simulator's feedforward only by the rounding of `sin`
//! and `cos` (the simulator's `robot::fastmath::sin_cos` against the C library's).

use super::{emit, torque_limits, Gen};
use crate::{num, ExportError};
use robot::{ChainParams, DhConvention, LinkTransform, RneaLink, SerialChain};
use sfc_docs::ScenarioDoc;
use std::fmt::Write;

/// A serial-chain controller model as the C feedforward needs it, and the actuator limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainFeedforward {
    /// Convention of every link (selects the link transform the C source contains).
    pub convention: DhConvention,
    /// Gravitational acceleration in base coordinates, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// Every link's RNEA constants, from the base outwards (their number is the DOF).
    pub links: Vec<RneaLink>,
    /// Actuator limits, N m, one per joint.
    pub torque_limits: Vec<f64>,
}

/// Largest chain the scenarios (and so this export) take.
const MAX_LINKS: usize = sfc_docs::MAX_DOF;

fn built<const N: usize>(params: ChainParams) -> Result<Vec<RneaLink>, ExportError> {
    let chain = SerialChain::<N>::new(params).map_err(|e| {
        let field = match (e.link(), &e) {
            (Some(k), _) => format!("controller_model.chain.links[{k}].{}", e.field()),
            (None, robot::ChainError::Gravity { .. }) => {
                "controller_model.chain.gravity_m_s2".into()
            }
            _ => "controller_model.chain.links".into(),
        };
        ExportError::BadScenario {
            field,
            message: e.to_string(),
        }
    })?;
    Ok(chain.rnea_links().to_vec())
}

impl ChainFeedforward {
    /// The controller model of a scenario whose `controller_model` is a `serial_chain` or a
    /// `urdf` arm (its chain filled in by [`sfc_docs::load_scenario`]), validated as the
    /// simulator builds it, Coulomb friction dropped; and its `torque_limits_nm`.
    pub fn from_scenario(doc: &ScenarioDoc) -> Result<ChainFeedforward, ExportError> {
        let model = &doc.controller_model;
        if model.model != "serial_chain" && model.model != "urdf" {
            return Err(ExportError::BadScenario {
                field: "controller_model.model".into(),
                message: format!(
                    "the chain feedforward needs a serial_chain or urdf model, got {:?}",
                    model.model
                ),
            });
        }
        let Some(c) = &model.chain else {
            return Err(ExportError::BadScenario {
                field: "controller_model.chain".into(),
                message: if model.model == "urdf" {
                    "the urdf model's chain is read from its URDF when the scenario loads: \
                     load the document with load_scenario"
                        .into()
                } else {
                    "required for the serial_chain".into()
                },
            });
        };
        let n = c.links.len();
        if !(1..=MAX_LINKS).contains(&n) {
            return Err(ExportError::BadScenario {
                field: "controller_model.chain.links".into(),
                message: format!("a serial_chain has 1 to {MAX_LINKS} links, got {n}"),
            });
        }
        let limits = torque_limits(doc, n)?;
        let mut params = c.clone();
        for l in &mut params.links {
            l.coulomb_friction_nm = 0.0;
        }
        let convention = params.convention;
        let gravity_m_s2 = params.gravity_m_s2;
        let links = match n {
            1 => built::<1>(params),
            2 => built::<2>(params),
            3 => built::<3>(params),
            4 => built::<4>(params),
            5 => built::<5>(params),
            6 => built::<6>(params),
            7 => built::<7>(params),
            _ => unreachable!("1..=MAX_LINKS checked"),
        }?;
        Ok(ChainFeedforward {
            convention,
            gravity_m_s2,
            links,
            torque_limits: limits,
        })
    }
}

fn convention_words(c: DhConvention) -> &'static str {
    match c {
        DhConvention::StandardDh => "standard DH",
        DhConvention::ModifiedDh => "modified DH",
        DhConvention::Urdf => "URDF joint frames",
    }
}

impl Gen {
    fn list(&self, xs: &[f64]) -> String {
        xs.iter()
            .map(|&x| self.lit(x))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The header's declarations of the chain feedforward and the full law.
    pub(super) fn chain_header(&self, w: &mut String, c: &ChainFeedforward) {
        let (p, up) = (&self.p, &self.up);
        let limits: Vec<String> = c.torque_limits.iter().map(|&x| num(x)).collect();
        let _ = writeln!(w);
        let _ = writeln!(w, "/* Actuator limits, N m: {}. */", limits.join(", "));
        emit(
            w,
            r#"extern const {p}_real {p}_torque_limits[{up}_JOINTS];

/* Feedforward of (11)/(16) with the scenario's controller model by one recursive
 * Newton-Euler pass (docs/export.md §11.4):
 * tau = M(qd) qd'' + C(qd, qd') qd' + g(qd) + Fv qd' (rad, rad/s, rad/s^2 -> N m),
 * the reflected rotor inertias in M, viscous friction only (no Coulomb term).
 * The model: a serial chain of {up}_JOINTS revolute joints, {conv}. */
void {p}_feedforward(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS]);

/* The full law: feedback(qd - q, qd' - q') + feedforward, saturated to the limits. NaN in
 * gives NaN out: prefer {p}_control_guarded on a robot. */
void {p}_control(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    const {p}_real q[{up}_JOINTS],
    const {p}_real q_dot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS]);

/* {p}_control with every input and output checked: returns {up}_OK with the same torques, or a
 * fault code ({up}_FAULT_INPUT, {up}_FAULT_OUTPUT) with every torque 0 N m. */
int {p}_control_guarded(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    const {p}_real q[{up}_JOINTS],
    const {p}_real q_dot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS]);
"#,
            &[
                ("p", p),
                ("up", up),
                ("conv", convention_words(c.convention)),
            ],
        );
    }

    /// The link transform of the chain's convention, as `robot`'s `link_transform`.
    fn chain_transform(&self, w: &mut String, convention: DhConvention) {
        let (p, up) = (&self.p, &self.up);
        let (sin, cos) = if self.float {
            ("(float)sin", "(float)cos")
        } else {
            ("sin", "cos")
        };
        let vars = [("p", p.as_str()), ("up", up), ("sin", sin), ("cos", cos)];
        match convention {
            DhConvention::StandardDh => emit(
                w,
                r#"
/* Frame i in frame i-1 at the joint angle q (standard DH): rot = Rz(theta) Rx(alpha) (axes of
 * frame i as columns, row-major), r = (a cos theta, a sin theta, d), theta = q + offset. */
static void {p}_transform(const {p}_link *l, {p}_real q, {p}_real rot[9], {p}_real r[3])
{
    {p}_real th = q + l->offset;
    {p}_real st = {sin}(th), ct = {cos}(th);
    rot[0] = ct;
    rot[1] = -st * l->ca;
    rot[2] = st * l->sa;
    rot[3] = st;
    rot[4] = ct * l->ca;
    rot[5] = -ct * l->sa;
    rot[6] = 0;
    rot[7] = l->sa;
    rot[8] = l->ca;
    r[0] = l->a * ct;
    r[1] = l->a * st;
    r[2] = l->d;
}
"#,
                &vars,
            ),
            DhConvention::ModifiedDh => emit(
                w,
                r#"
/* Frame i in frame i-1 at the joint angle q (modified DH): rot = Rx(alpha) Rz(theta) (axes of
 * frame i as columns, row-major), r = (a, -d sin alpha, d cos alpha), theta = q + offset. */
static void {p}_transform(const {p}_link *l, {p}_real q, {p}_real rot[9], {p}_real r[3])
{
    {p}_real th = q + l->offset;
    {p}_real st = {sin}(th), ct = {cos}(th);
    rot[0] = ct;
    rot[1] = -st;
    rot[2] = 0;
    rot[3] = l->ca * st;
    rot[4] = l->ca * ct;
    rot[5] = -l->sa;
    rot[6] = l->sa * st;
    rot[7] = l->sa * ct;
    rot[8] = l->ca;
    r[0] = l->a;
    r[1] = -l->sa * l->d;
    r[2] = l->ca * l->d;
}
"#,
                &vars,
            ),
            DhConvention::Urdf => emit(
                w,
                r#"
/* The 3x3 identity, row-major. */
static const {p}_real {p}_eye[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };

/* out = a b for row-major 3x3 matrices (out must not be a or b). */
static void {p}_mat(const {p}_real a[9], const {p}_real b[9], {p}_real out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
}

/* Frame i in frame i-1 at the joint angle q (URDF joint frame): rot = r0 (1 + sin theta [k]
 * + (1 - cos theta) [k]^2) (Rodrigues about the unit axis k = sw; axes of frame i as columns,
 * row-major), r = p0, theta = q + offset. */
static void {p}_transform(const {p}_link *l, {p}_real q, {p}_real rot[9], {p}_real r[3])
{
    {p}_real th = q + l->offset;
    {p}_real st = {sin}(th), ct = {cos}(th), vt = 1 - ct;
    {p}_real k[9], kk[9], e[9];
    int i;
    k[0] = 0;
    k[1] = -l->sw[2];
    k[2] = l->sw[1];
    k[3] = l->sw[2];
    k[4] = 0;
    k[5] = -l->sw[0];
    k[6] = -l->sw[1];
    k[7] = l->sw[0];
    k[8] = 0;
    {p}_mat(k, k, kk);
    for (i = 0; i < 9; ++i) {
        e[i] = {p}_eye[i] + k[i] * st + kk[i] * vt;
    }
    {p}_mat(l->r0, e, rot);
    for (i = 0; i < 3; ++i) {
        r[i] = l->p0[i];
    }
}
"#,
                &vars,
            ),
        }
    }

    /// The source's chain feedforward: constants, helpers, RNEA, full law, guarded law.
    pub(super) fn chain_part(&self, w: &mut String, c: &ChainFeedforward) {
        let (p, up) = (&self.p, &self.up);
        let urdf = c.convention == DhConvention::Urdf;
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "const {p}_real {p}_torque_limits[{up}_JOINTS] = {{ {} }};",
            self.list(&c.torque_limits)
        );
        emit(
            w,
            r#"
/* Controller model (docs/export.md §11.4): a serial chain of {n} revolute joints, {conv}.
 * Gravitational acceleration in base coordinates, m/s^2 (the base accelerates by its
 * opposite in the recursion). */
"#,
            &[
                ("n", &c.links.len().to_string()),
                ("conv", convention_words(c.convention)),
            ],
        );
        let _ = writeln!(
            w,
            "static const {p}_real {p}_gravity[3] = {{ {} }};",
            self.list(&c.gravity_m_s2)
        );
        let frame = if urdf {
            format!(
                "    {p}_real r0[9];    /* joint frame axes in frame i-1, row-major */
    {p}_real p0[3];    /* joint frame origin in frame i-1, m */
"
            )
        } else {
            format!(
                "    {p}_real a;        /* DH a, m */
    {p}_real d;        /* DH d, m */
    {p}_real ca, sa;   /* cos and sin of the DH alpha */
"
            )
        };
        emit(
            w,
            r#"
/* One link's constants in its own frame (docs/model.md §1.2.3). */
typedef struct {
    {p}_real offset;   /* joint angle offset: theta = q + offset, rad */
{frame}    {p}_real m;        /* mass, kg */
    {p}_real h[3];     /* first moment m c about the frame origin, kg m */
    {p}_real i[9];     /* rotational inertia about the frame origin, row-major, kg m^2 */
    {p}_real sw[3];    /* joint axis (unit): angular part of the motion axis S */
    {p}_real sv[3];    /* linear part of S at the frame origin, m/rad */
    {p}_real armature; /* reflected rotor inertia G^2 Jm, kg m^2 */
    {p}_real fv;       /* viscous friction, N m s/rad */
} {p}_link;

static const {p}_link {p}_links[{up}_JOINTS] = {
"#,
            &[("p", p), ("up", up), ("frame", &frame)],
        );
        // One field per line, named in a comment; a 3x3 matrix on three lines.
        let rows = |m: &[[f64; 3]; 3]| {
            let r: Vec<String> = m.iter().map(|r| self.list(r)).collect();
            format!("{{ {} }}", r.join(",\n          "))
        };
        let vec3 = |v: &[f64; 3]| format!("{{ {} }}", self.list(v));
        for (k, l) in c.links.iter().enumerate() {
            let mut fields = vec![(self.lit(l.theta_offset_rad), "offset")];
            match &l.transform {
                LinkTransform::StandardDh {
                    a_m,
                    d_m,
                    cos_alpha,
                    sin_alpha,
                }
                | LinkTransform::ModifiedDh {
                    a_m,
                    d_m,
                    cos_alpha,
                    sin_alpha,
                } => fields.extend([
                    (self.lit(*a_m), "a"),
                    (self.lit(*d_m), "d"),
                    (self.lit(*cos_alpha), "ca"),
                    (self.lit(*sin_alpha), "sa"),
                ]),
                LinkTransform::Urdf { rotation, origin_m } => {
                    fields.extend([(rows(rotation), "r0"), (vec3(origin_m), "p0")])
                }
            }
            fields.extend([
                (self.lit(l.mass_kg), "m"),
                (vec3(&l.first_moment_kg_m), "h"),
                (rows(&l.inertia_kg_m2), "i"),
                (vec3(&l.axis), "sw"),
                (vec3(&l.axis_linear_m), "sv"),
                (self.lit(l.armature_kg_m2), "armature"),
                (self.lit(l.viscous_nm_s_rad), "fv"),
            ]);
            let body: Vec<String> = fields
                .iter()
                .map(|(value, name)| format!("        {value}, /* {name} */"))
                .collect();
            let _ = writeln!(
                w,
                "    {{ /* link {} */\n{}\n    }},",
                k + 1,
                body.join("\n")
            );
        }
        let _ = writeln!(w, "}};");
        emit(
            w,
            r#"
/* out = a x b (out must not be a or b). */
static void {p}_cross(const {p}_real a[3], const {p}_real b[3], {p}_real out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* out = m x for a row-major 3x3 matrix m (out must not be x). */
static void {p}_mul(const {p}_real m[9], const {p}_real x[3], {p}_real out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = m[3 * i] * x[0] + m[3 * i + 1] * x[1] + m[3 * i + 2] * x[2];
    }
}

/* out = m^T x for a row-major 3x3 matrix m (out must not be x). */
static void {p}_mul_t(const {p}_real m[9], const {p}_real x[3], {p}_real out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = m[i] * x[0] + m[3 + i] * x[1] + m[6 + i] * x[2];
    }
}

static {p}_real {p}_dot(const {p}_real a[3], const {p}_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The motion (w, v) of frame i-1 in frame i coordinates: (rot^T w, rot^T (v - r x w)). */
static void {p}_motion_in(const {p}_real rot[9], const {p}_real r[3], const {p}_real w[3],
    const {p}_real v[3], {p}_real wo[3], {p}_real vo[3])
{
    {p}_real x[3], y[3];
    int k;
    {p}_mul_t(rot, w, wo);
    {p}_cross(r, w, x);
    for (k = 0; k < 3; ++k) {
        y[k] = v[k] - x[k];
    }
    {p}_mul_t(rot, y, vo);
}

/* Momentum of link l moving with (w, v): n = I w + h x v (N m s), f = m v - h x w (N s). */
static void {p}_momentum(const {p}_link *l, const {p}_real w[3], const {p}_real v[3],
    {p}_real n[3], {p}_real f[3])
{
    {p}_real x[3], y[3];
    int k;
    {p}_mul(l->i, w, n);
    {p}_cross(l->h, v, x);
    {p}_cross(l->h, w, y);
    for (k = 0; k < 3; ++k) {
        n[k] = n[k] + x[k];
        f[k] = v[k] * l->m - y[k];
    }
}
"#,
            &[("p", p)],
        );
        self.chain_transform(w, c.convention);
        emit(
            w,
            r#"
/* Recursive Newton-Euler (docs/model.md §1.2.4), as robot::SerialChain::rnea: velocities and
 * accelerations of the links from the base outwards, their Newton-Euler forces, then the
 * joint torques from the tip inwards; plus the viscous friction Fv qd'. */
void {p}_feedforward(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    /* frame i in frame i-1: axes (row-major) and origin (m) */
    {p}_real rot[{up}_JOINTS][9], r[{up}_JOINTS][3];
    /* force on link i about its frame origin, link coordinates: moment (N m), force (N) */
    {p}_real fn[{up}_JOINTS][3], ff[{up}_JOINTS][3];
    /* velocity (pw, pv) and acceleration (aw, av) of link i-1; the base's: 0 and -gravity */
    {p}_real pw[3] = { 0, 0, 0 }, pv[3] = { 0, 0, 0 }, aw[3] = { 0, 0, 0 }, av[3];
    int i, k;
    for (k = 0; k < 3; ++k) {
        av[k] = -{p}_gravity[k];
    }
    for (i = 0; i < {up}_JOINTS; ++i) {
        const {p}_link *l = &{p}_links[i];
        {p}_real jw[3], jv[3], w[3], v[3], tw[3], tv[3], x[3], y[3], z[3], nw[3], nv[3];
        {p}_transform(l, qd[i], rot[i], r[i]);
        /* joint motion S qd' and link velocity v = X v(i-1) + S qd' */
        for (k = 0; k < 3; ++k) {
            jw[k] = l->sw[k] * qd_dot[i];
            jv[k] = l->sv[k] * qd_dot[i];
        }
        {p}_motion_in(rot[i], r[i], pw, pv, tw, tv);
        for (k = 0; k < 3; ++k) {
            w[k] = tw[k] + jw[k];
            v[k] = tv[k] + jv[k];
        }
        /* a = X a(i-1) + v x_m (S qd') + S qd'' */
        {p}_motion_in(rot[i], r[i], aw, av, tw, tv);
        {p}_cross(w, jw, x);
        {p}_cross(w, jv, y);
        {p}_cross(v, jw, z);
        for (k = 0; k < 3; ++k) {
            aw[k] = tw[k] + x[k] + l->sw[k] * qd_ddot[i];
            av[k] = tv[k] + (y[k] + z[k]) + l->sv[k] * qd_ddot[i];
        }
        /* f = I a + v x_f (I v), with (w, v) x_f (n, f) = (w x n + v x f, w x f) */
        {p}_momentum(l, aw, av, fn[i], ff[i]);
        {p}_momentum(l, w, v, nw, nv);
        {p}_cross(w, nw, x);
        {p}_cross(v, nv, y);
        {p}_cross(w, nv, z);
        for (k = 0; k < 3; ++k) {
            fn[i][k] = fn[i][k] + (x[k] + y[k]);
            ff[i][k] = ff[i][k] + z[k];
            pw[k] = w[k];
            pv[k] = v[k];
        }
    }
    for (i = {up}_JOINTS - 1; i >= 0; --i) {
        const {p}_link *l = &{p}_links[i];
        /* tau = S . f + G^2 Jm qd'', then f(i-1) += X* f (the force in frame i-1) */
        {p}_real t = {p}_dot(l->sw, fn[i]) + {p}_dot(l->sv, ff[i]) + l->armature * qd_ddot[i];
        if (i > 0) {
            {p}_real fo[3], no[3], x[3];
            {p}_mul(rot[i], ff[i], fo);
            {p}_mul(rot[i], fn[i], no);
            {p}_cross(r[i], fo, x);
            for (k = 0; k < 3; ++k) {
                fn[i - 1][k] = fn[i - 1][k] + (no[k] + x[k]);
                ff[i - 1][k] = ff[i - 1][k] + fo[k];
            }
        }
        tau_nm[i] = t + l->fv * qd_dot[i];
    }
}

void {p}_control(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    const {p}_real q[{up}_JOINTS],
    const {p}_real q_dot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    {p}_real e[{up}_JOINTS], ed[{up}_JOINTS], fb[{up}_JOINTS], ffw[{up}_JOINTS];
    int i;
    for (i = 0; i < {up}_JOINTS; ++i) {
        e[i] = qd[i] - q[i];
        ed[i] = qd_dot[i] - q_dot[i];
    }
    {p}_feedback(e, ed, fb);
    {p}_feedforward(qd, qd_dot, qd_ddot, ffw);
    for (i = 0; i < {up}_JOINTS; ++i) {
        {p}_real u = fb[i] + ffw[i];
        {p}_real lim = {p}_torque_limits[i];
        tau_nm[i] = u > lim ? lim : (u < -lim ? -lim : u);
    }
}

int {p}_control_guarded(const {p}_real qd[{up}_JOINTS],
    const {p}_real qd_dot[{up}_JOINTS],
    const {p}_real qd_ddot[{up}_JOINTS],
    const {p}_real q[{up}_JOINTS],
    const {p}_real q_dot[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    if (!{p}_finite(qd, {up}_JOINTS) || !{p}_finite(qd_dot, {up}_JOINTS)
        || !{p}_finite(qd_ddot, {up}_JOINTS) || !{p}_finite(q, {up}_JOINTS)
        || !{p}_finite(q_dot, {up}_JOINTS)) {
"#,
            &[("p", p), ("up", up)],
        );
        self.guarded_tail(
            w,
            "control(qd, qd_dot, qd_ddot, q, q_dot, tau_nm)",
            &format!("{up}_JOINTS"),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{c_source, COptions, Feedforward};

    fn puma() -> ScenarioDoc {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures/puma560/scenario.json");
        sfc_docs::load_scenario(Some(&path)).unwrap().doc
    }

    fn refused(doc: &ScenarioDoc) -> (String, String) {
        match Feedforward::from_scenario(doc) {
            Err(ExportError::BadScenario { field, message }) => (field, message),
            other => panic!("expected a BadScenario error, got {other:?}"),
        }
    }

    #[test]
    fn the_puma_gives_its_links_limits_and_an_n_joint_source() {
        let doc = puma();
        let Feedforward::Chain(c) = Feedforward::from_scenario(&doc).unwrap() else {
            panic!("the PUMA's controller model is a serial_chain");
        };
        assert_eq!(c.convention, DhConvention::StandardDh);
        assert_eq!(c.links.len(), 6);
        assert_eq!(c.torque_limits, doc.torque_limits_nm);
        assert_eq!(c.gravity_m_s2, [0.0, 0.0, -9.81]);
        // Link 2: a = 0.4318 m, mass 17.4 kg, first moment m c.
        let l = &c.links[1];
        assert!(matches!(l.transform, LinkTransform::StandardDh { a_m, .. } if a_m == 0.4318));
        assert_eq!(l.first_moment_kg_m[0], 17.4 * -0.3638);
        let ctrl: sfc_docs::ControllerDoc = sfc_docs::load_controller(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../fixtures/puma560/pd-ff.json"),
        )
        .unwrap();
        let files = c_source(
            &ctrl,
            &COptions {
                feedforward: Some(Feedforward::Chain(c)),
                ..COptions::default()
            },
        )
        .unwrap();
        assert!(files.header.contains("#define SFC_CONTROLLER_JOINTS 6"));
        assert!(files.header.contains(
            "extern const sfc_controller_real sfc_controller_torque_limits[SFC_CONTROLLER_JOINTS];"
        ));
        assert!(files.source.contains("/* link 6 */") && !files.source.contains("/* link 7 */"));
        assert!(files.source.contains("#include <math.h>"));
        // The paper's two-joint controller does not fit the six-joint model.
        let paper = sfc_docs::fixtures::paper_sfc();
        let e = c_source(
            &paper,
            &COptions {
                feedforward: Feedforward::from_scenario(&doc).ok(),
                ..COptions::default()
            },
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--scenario: the scenario's controller model has 6 joints"),
            "{e}"
        );
    }

    #[test]
    fn unusable_controller_models_name_the_field() {
        let mut doc = puma();
        doc.controller_model.chain.as_mut().unwrap().links[2].mass_kg = -1.0;
        let (field, message) = refused(&doc);
        assert_eq!(field, "controller_model.chain.links[2].mass_kg");
        assert!(message.contains("link 3 (mass_kg)"), "{message}");

        let mut doc = puma();
        doc.controller_model.chain.as_mut().unwrap().gravity_m_s2[2] = f64::NAN;
        assert_eq!(refused(&doc).0, "controller_model.chain.gravity_m_s2");

        let mut doc = puma();
        let links = &mut doc.controller_model.chain.as_mut().unwrap().links;
        links.extend(links.clone());
        let (field, message) = refused(&doc);
        assert_eq!(field, "controller_model.chain.links");
        assert!(message.contains("1 to 7 links, got 12"), "{message}");

        let mut doc = puma();
        doc.controller_model.model = "urdf".into();
        doc.controller_model.chain = None;
        let (field, message) = refused(&doc);
        assert_eq!(field, "controller_model.chain");
        assert!(message.contains("load_scenario"), "{message}");

        let mut doc = puma();
        doc.controller_model.model = "scara".into();
        assert_eq!(refused(&doc).0, "controller_model.model");

        let mut doc = puma();
        doc.torque_limits_nm.pop();
        let (field, message) = refused(&doc);
        assert_eq!(
            (field.as_str(), message.as_str()),
            ("torque_limits_nm", "needs 6 values, got 5")
        );

        let mut doc = puma();
        doc.torque_limits_nm[1] = f64::INFINITY;
        assert_eq!(refused(&doc).0, "torque_limits_nm[1]");
    }
}

//! URDF chains (`robot::urdf`): the paper's 2-DOF arm written as a URDF gives the closed-form
//! model of docs/model.md §1.1; fixed joints merge into their parent without changing the
//! dynamics; joint origins with arbitrary rpy agree with the same chain in modified DH; bad
//! URDFs are refused naming the joint or link.

use rand::{Rng, SeedableRng};
use robot::urdf::{chain_from_urdf, UrdfError};
use robot::{RobotModel, SerialChain, TwoLinkArm, TwoLinkParams, Vector};

/// A URDF `<link>` with a mass at `com` and inertia `izz` about the z axis (ixx = iyy =
/// `other`).
fn link(name: &str, m: f64, com: [f64; 3], izz: f64, other: f64) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{} {} {}" rpy="0 0 0"/><mass value="{m}"/>
<inertia ixx="{other}" ixy="0" ixz="0" iyy="{other}" iyz="0" izz="{izz}"/></inertial></link>"#,
        com[0], com[1], com[2]
    )
}

fn joint(
    name: &str,
    kind: &str,
    parent: &str,
    child: &str,
    xyz: [f64; 3],
    rpy: [f64; 3],
) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
<origin xyz="{} {} {}" rpy="{} {} {}"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="100" velocity="5"/><dynamics damping="0.5" friction="0.25"/></joint>"#,
        xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
    )
}

/// The paper's arm as a URDF: joints about z, link 1 along x from joint 1 to joint 2, q = 0
/// hanging down, so gravity is +x in the base frame.
fn paper_urdf(p: &TwoLinkParams) -> String {
    format!(
        r#"<robot name="paper">{}{}{}{}{}</robot>"#,
        link("base", 0.0, [0.0; 3], 0.0, 0.0),
        link("l1", p.m1, [p.lc1, 0.0, 0.0], p.i1, 0.3),
        link("l2", p.m2, [p.lc2, 0.0, 0.0], p.i2, 0.2),
        joint("j1", "revolute", "base", "l1", [0.0; 3], [0.0; 3]),
        joint("j2", "revolute", "l1", "l2", [p.l1, 0.0, 0.0], [0.0; 3]),
    )
}

fn random_state(rng: &mut rand_chacha::ChaCha8Rng) -> (Vector<2>, Vector<2>) {
    (
        Vector::<2>::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
        Vector::<2>::from_fn(|_, _| rng.gen_range(-5.0..5.0)),
    )
}

#[test]
fn the_paper_arm_as_a_urdf_gives_the_closed_form_model() {
    let p = TwoLinkParams::paper();
    let params = chain_from_urdf(&paper_urdf(&p), "base", "l2", [p.g, 0.0, 0.0]).unwrap();
    assert_eq!(params.links.len(), 2);
    // <dynamics> and <limit> become friction and limits.
    assert_eq!(params.links[0].viscous_friction_nm_s_rad, 0.5);
    assert_eq!(params.links[1].coulomb_friction_nm, 0.25);
    assert_eq!(params.links[1].torque_limit_nm, 100.0);
    assert_eq!(params.links[1].joint_limits_rad, [-3.0, 3.0]);
    let chain = SerialChain::<2>::new(params).unwrap();
    let arm = TwoLinkArm::new(p);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let (q, qd) = random_state(&mut rng);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
        let (m1, m2) = (chain.mass_matrix(&q), arm.mass_matrix(&q));
        let (c1, c2) = (
            chain.coriolis_times_qd(&q, &qd),
            arm.coriolis_times_qd(&q, &qd),
        );
        let (g1, g2) = (chain.gravity(&q), arm.gravity(&q));
        for i in 0..2 {
            assert!(close(g1[i], g2[i]), "g at {q:?}: {g1} vs {g2}");
            assert!(close(c1[i], c2[i]), "C qd at {q:?}: {c1} vs {c2}");
            for j in 0..2 {
                assert!(close(m1[(i, j)], m2[(i, j)]), "M at {q:?}: {m1} vs {m2}");
            }
        }
    }
}

#[test]
fn fixed_joints_merge_into_the_moving_link_without_changing_the_dynamics() {
    let p = TwoLinkParams::paper();
    // Link 2 split in two point-like halves at lc2 -/+ 0.02 m, the second hanging from the
    // first by a fixed joint with a twisted frame; plus a fixed base offset before joint 1.
    let (a, b) = (p.lc2 - 0.02, p.lc2 + 0.02);
    // Half masses at a and b: the COM stays at lc2; the inertia about it gains 2 (m/2) 0.02^2.
    let i_half = (p.i2 - p.m2 * 0.02 * 0.02) / 2.0;
    let text = format!(
        r#"<robot name="split">{}{}{}{}{}{}{}{}{}</robot>"#,
        link("world", 0.0, [0.0; 3], 0.0, 0.0),
        link("base", 0.0, [0.0; 3], 0.0, 0.0),
        link("l1", p.m1, [p.lc1, 0.0, 0.0], p.i1, 0.3),
        link("l2a", p.m2 / 2.0, [a, 0.0, 0.0], i_half, 0.1),
        // In the child's frame, turned by pi about x: the COM (b - a) along x is unchanged,
        // izz is unchanged (a rotation by pi about x maps z to -z).
        link("l2b", p.m2 / 2.0, [0.0, 0.0, 0.0], i_half, 0.1),
        joint("world_fix", "fixed", "world", "base", [0.0; 3], [0.0; 3]),
        joint("j1", "revolute", "base", "l1", [0.0; 3], [0.0; 3]),
        joint("j2", "revolute", "l1", "l2a", [p.l1, 0.0, 0.0], [0.0; 3]),
        joint(
            "glue",
            "fixed",
            "l2a",
            "l2b",
            [b, 0.0, 0.0],
            [std::f64::consts::PI, 0.0, 0.0]
        ),
    );
    let params = chain_from_urdf(&text, "world", "l2b", [p.g, 0.0, 0.0]).unwrap();
    assert_eq!(
        params.links.len(),
        2,
        "fixed joints add no degree of freedom"
    );
    assert!((params.links[1].mass_kg - p.m2).abs() < 1e-15);
    assert!((params.links[1].com_m[0] - p.lc2).abs() < 1e-15);
    let chain = SerialChain::<2>::new(params).unwrap();
    let arm = TwoLinkArm::new(p);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for _ in 0..100 {
        let (q, qd) = random_state(&mut rng);
        let m_err = (chain.mass_matrix(&q) - arm.mass_matrix(&q)).amax();
        let c_err = (chain.coriolis_times_qd(&q, &qd) - arm.coriolis_times_qd(&q, &qd)).amax();
        let g_err = (chain.gravity(&q) - arm.gravity(&q)).amax();
        assert!(
            m_err < 1e-12 && c_err < 1e-11 && g_err < 1e-11,
            "{m_err} {c_err} {g_err}"
        );
    }
}

#[test]
fn joint_origins_with_any_rpy_match_the_modified_dh_chain() {
    // Modified DH link i: Rx(alpha) Tx(a) Rz(theta) Tz(d) = a URDF origin xyz = (a, -sa d, ca d),
    // rpy = (alpha, 0, 0), axis z. Three links with twists, offsets and full inertias.
    let dh = [(0.0, 0.0, 0.3), (0.25, -1.2, 0.0), (0.4, 0.7, 0.15)];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let links: Vec<robot::LinkParams> = dh
        .iter()
        .map(|&(a, alpha, d)| robot::LinkParams {
            a_m: a,
            alpha_rad: alpha,
            d_m: d,
            theta_offset_rad: 0.0,
            mass_kg: rng.gen_range(1.0..5.0),
            com_m: [0.05, -0.02, 0.1],
            inertia_kg_m2: [0.05, 0.06, 0.04, 0.002, -0.001, 0.003],
            motor_inertia_kg_m2: 0.0,
            gear_ratio: 1.0,
            viscous_friction_nm_s_rad: 0.0,
            coulomb_friction_nm: 0.0,
            torque_limit_nm: 50.0,
            joint_limits_rad: [-3.0, 3.0],
            joint_origin: None,
        })
        .collect();
    let md = robot::ChainParams {
        convention: robot::DhConvention::ModifiedDh,
        gravity_m_s2: [0.0, 0.0, -9.81],
        links: links.clone(),
    };
    let mut ur = md.clone();
    ur.convention = robot::DhConvention::Urdf;
    for (l, &(a, alpha, d)) in ur.links.iter_mut().zip(&dh) {
        let (sa, ca) = f64::sin_cos(alpha);
        l.joint_origin = Some(robot::JointOrigin {
            xyz_m: [a, -sa * d, ca * d],
            rpy_rad: [alpha, 0.0, 0.0],
            axis: [0.0, 0.0, 1.0],
        });
        (l.a_m, l.alpha_rad, l.d_m) = (0.0, 0.0, 0.0);
    }
    let (md, ur) = (
        SerialChain::<3>::new(md).unwrap(),
        SerialChain::<3>::new(ur).unwrap(),
    );
    for _ in 0..100 {
        let q = Vector::<3>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let qd = Vector::<3>::from_fn(|_, _| rng.gen_range(-5.0..5.0));
        let qdd = Vector::<3>::from_fn(|_, _| rng.gen_range(-9.0..9.0));
        let t1 = md.inverse_dynamics(&q, &qd, &qdd);
        let t2 = ur.inverse_dynamics(&q, &qd, &qdd);
        assert!(
            (t1 - t2).amax() < 1e-11 * t1.amax().max(1.0),
            "{t1} vs {t2}"
        );
        assert!((md.mass_matrix(&q) - ur.mass_matrix(&q)).amax() < 1e-12);
    }
}

#[test]
fn bad_urdfs_are_refused_naming_the_joint_or_link() {
    let p = TwoLinkParams::paper();
    let good = paper_urdf(&p);
    let err = |text: &str, base: &str, tip: &str| {
        chain_from_urdf(text, base, tip, [0.0, 0.0, -9.81]).unwrap_err()
    };
    assert!(matches!(
        err(&good, "base", "nope"),
        UrdfError::NoLink {
            field: "tip_link",
            ..
        }
    ));
    assert!(matches!(
        err(&good, "l2", "base"),
        UrdfError::NotBelow { .. }
    ));
    let prismatic = good.replacen(
        r#"name="j2" type="revolute""#,
        r#"name="j2" type="prismatic""#,
        1,
    );
    let e = err(&prismatic, "base", "l2");
    assert!(e.to_string().contains("\"j2\" is prismatic"), "{e}");
    assert!(matches!(err("<robot", "base", "l2"), UrdfError::Parse(_)));
    let zero_axis = good.replacen(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#, 1);
    let e = err(&zero_axis, "base", "l2");
    assert!(
        e.to_string().contains("\"j1\"") && e.to_string().contains("axis"),
        "{e}"
    );
}

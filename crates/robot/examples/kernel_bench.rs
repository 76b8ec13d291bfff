//! Timing of the chain dynamics kernels (RNEA, CRBA, Coriolis matrix, ABA, CRBA forward
//! dynamics) on the PUMA 560 and the Franka Panda, and the model files that
//! scripts/bench-pinocchio.sh gives its C++ Pinocchio benchmark.
//!
//! ```text
//! cargo run --release -p robot --example kernel_bench -- [--models DIR] [--rounds R] [--ms T]
//!     [--only MODEL/KERNEL] [--count K]
//! ```
//!
//! `--only MODEL/KERNEL` keeps one kernel; `--count K` calls it K times without timing (for
//! `perf stat -e instructions`). Prints one line per model and kernel, `rust MODEL KERNEL NS`, the median over R rounds
//! (default 31) of the mean time per call (ns) of a batch of calls lasting about T ms
//! (default 20). With `--models DIR` it first writes DIR/MODEL.model: the chain as
//! Pinocchio joints (placement of each joint frame in its parent's, axis, inertia in the joint
//! frame, armature), one state (q, q', q'', tau) and this crate's results at that state, so the
//! C++ side times the same model at the same state and checks that it agrees.

use robot::{ChainParams, DhConvention, Matrix, RobotModel, SerialChain, Vector};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

type M3 = nalgebra::Matrix3<f64>;
type V3 = nalgebra::Vector3<f64>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The PUMA 560 of fixtures/puma560/arm.json (standard DH, armature, friction).
fn puma() -> ChainParams {
    let text = std::fs::read_to_string(root().join("fixtures/puma560/arm.json")).expect("PUMA");
    serde_json::from_str(&text).expect("PUMA JSON")
}

/// The Panda of fixtures/panda/scenario.json: panda.urdf from panda_link0 to panda_link8,
/// gravity -z.
fn panda() -> ChainParams {
    let text = std::fs::read_to_string(root().join("fixtures/panda/panda.urdf")).expect("Panda");
    robot::urdf::chain_from_urdf(&text, "panda_link0", "panda_link8", [0.0, 0.0, -9.81])
        .expect("Panda URDF")
}

fn rx(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rz(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation by `t` about the unit axis `k` (Rodrigues).
fn rot_axis(k: &V3, t: f64) -> M3 {
    let kx = M3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    M3::identity() + kx * t.sin() + kx * kx * (1.0 - t.cos())
}

/// One Pinocchio joint: placement (rotation, translation) of the joint frame in the parent
/// joint's frame, axis in the joint frame, and the link's mass, centre of mass (m) and inertia
/// about it (kg m^2) in the joint frame.
struct PinJoint {
    rot: M3,
    pos: V3,
    axis: V3,
    mass: f64,
    com: V3,
    inertia: M3,
}

/// The chain as Pinocchio joints (the joint frame moves with q; the placement is constant):
/// - urdf: joint frame = link frame; placement = joint origin, then the offset about the axis;
/// - modified DH: link frame = joint frame, placement `Rx(alpha) Tx(a) Tz(d) Rz(offset)`
///   (Tz(d) and Rz(theta) commute);
/// - standard DH: link frame i = joint frame i times `C_i = Tz(d_i) Tx(a_i) Rx(alpha_i)`, so the
///   placement of joint i is `C_{i-1} Rz(offset_i)` and the inertia moves through `C_i`.
fn pin_joints(p: &ChainParams) -> Vec<PinJoint> {
    let mut out = Vec::new();
    let mut prev = (M3::identity(), V3::zeros());
    for l in &p.links {
        let [ixx, iyy, izz, ixy, iyz, ixz] = l.inertia_kg_m2;
        let i_c = M3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let com = V3::from(l.com_m);
        let (rot, pos, axis, body) = match p.convention {
            DhConvention::Urdf => {
                let o = l.joint_origin.expect("urdf joint origin");
                let axis = V3::from(o.axis);
                let r0 = robot::urdf::rpy_matrix(o.rpy_rad);
                let rot = r0 * rot_axis(&axis, l.theta_offset_rad);
                (rot, V3::from(o.xyz_m), axis, (M3::identity(), V3::zeros()))
            }
            DhConvention::ModifiedDh => {
                let rot = rx(l.alpha_rad) * rz(l.theta_offset_rad);
                let pos = V3::new(l.a_m, 0.0, 0.0) + rx(l.alpha_rad) * V3::new(0.0, 0.0, l.d_m);
                (rot, pos, V3::z(), (M3::identity(), V3::zeros()))
            }
            DhConvention::StandardDh => {
                let rot = prev.0 * rz(l.theta_offset_rad);
                let c = (rx(l.alpha_rad), V3::new(l.a_m, 0.0, l.d_m));
                let pos = prev.1;
                prev = c;
                (rot, pos, V3::z(), c)
            }
        };
        out.push(PinJoint {
            rot,
            pos,
            axis,
            mass: l.mass_kg,
            com: body.0 * com + body.1,
            inertia: body.0 * i_c * body.0.transpose(),
        });
    }
    out
}

fn push(s: &mut String, label: &str, xs: impl IntoIterator<Item = f64>) {
    s.push_str(label);
    for x in xs {
        write!(s, " {x:.17e}").unwrap();
    }
    s.push('\n');
}

/// The state at which both sides time and compare.
fn state<const N: usize>() -> [Vector<N>; 4] {
    let f = |a: f64, b: f64| Vector::<N>::from_fn(|i, _| a * ((i as f64 + 1.0) * b).sin());
    [f(1.2, 0.7), f(2.0, 1.3), f(3.0, 0.4), f(20.0, 2.1)]
}

fn write_model<const N: usize>(dir: &Path, name: &str, p: &ChainParams) {
    let chain = SerialChain::<N>::new(p.clone()).expect("valid chain");
    let [q, qd, qdd, tau] = state::<N>();
    let mut s = String::new();
    writeln!(s, "model {name} {N}").unwrap();
    push(&mut s, "gravity", p.gravity_m_s2);
    for (j, a) in pin_joints(p).iter().zip(chain.armature().iter()) {
        let rot: Vec<f64> = (0..9).map(|k| j.rot[(k / 3, k % 3)]).collect();
        let inertia: Vec<f64> = (0..9).map(|k| j.inertia[(k / 3, k % 3)]).collect();
        push(&mut s, "rotation", rot);
        push(&mut s, "translation", j.pos.iter().copied());
        push(&mut s, "axis", j.axis.iter().copied());
        push(&mut s, "mass", [j.mass]);
        push(&mut s, "com", j.com.iter().copied());
        push(&mut s, "inertia", inertia);
        push(&mut s, "armature", [*a]);
    }
    let row_major = |m: &Matrix<N>| (0..N * N).map(|k| m[(k / N, k % N)]).collect::<Vec<_>>();
    push(&mut s, "q", q.iter().copied());
    push(&mut s, "qd", qd.iter().copied());
    push(&mut s, "qdd", qdd.iter().copied());
    push(&mut s, "tau", tau.iter().copied());
    // Pinocchio's ABA knows no friction: it gets tau minus this crate's friction torques.
    push(
        &mut s,
        "tau_net",
        (tau - chain.friction(&qd)).iter().copied(),
    );
    push(
        &mut s,
        "ref_rnea",
        chain.inverse_dynamics(&q, &qd, &qdd).iter().copied(),
    );
    push(&mut s, "ref_crba", row_major(&chain.mass_matrix(&q)));
    push(
        &mut s,
        "ref_coriolis",
        row_major(&chain.coriolis_matrix(&q, &qd)),
    );
    push(
        &mut s,
        "ref_aba",
        chain.forward_dynamics(&q, &qd, &tau).iter().copied(),
    );
    let path = dir.join(format!("{name}.model"));
    std::fs::write(&path, s).expect("write model file");
}

/// Median over `rounds` of the mean ns per call of batches lasting about `ms` milliseconds.
fn time(rounds: usize, ms: f64, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    let mut calls = 0u64;
    while start.elapsed().as_secs_f64() < 0.05 {
        f();
        calls += 1;
    }
    let per = start.elapsed().as_secs_f64() / calls as f64;
    let batch = ((ms * 1e-3 / per) as u64).max(1);
    let mut ns: Vec<f64> = (0..rounds)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / batch as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    ns[rounds / 2]
}

/// A kernel's name and one call of it.
type Kernel<'a> = (&'static str, Box<dyn Fn() + 'a>);

/// Times the kernels of one model (or, with `count`, calls the `only` one that many times, for
/// an instruction count under `perf stat`).
fn bench<const N: usize>(
    name: &str,
    p: &ChainParams,
    (rounds, ms): (usize, f64),
    only: Option<&str>,
    count: Option<u64>,
) {
    let chain = SerialChain::<N>::new(p.clone()).expect("valid chain");
    let [q, qd, qdd, tau] = state::<N>();
    let c = &chain;
    // `name`, calling `method` of the chain on the given states, every value behind black_box.
    macro_rules! kernel {
        ($name:literal, $method:ident($($arg:ident),*)) => {
            (
                $name,
                Box::new(|| {
                    black_box(black_box(c).$method($(black_box(&$arg)),*));
                }) as Box<dyn Fn()>,
            )
        };
    }
    let kernels: [Kernel; 5] = [
        kernel!("rnea", inverse_dynamics(q, qd, qdd)),
        kernel!("crba", mass_matrix(q)),
        kernel!("coriolis", coriolis_matrix(q, qd)),
        kernel!("aba", forward_dynamics_aba(q, qd, tau)),
        kernel!("fd_crba", forward_dynamics(q, qd, tau)),
    ];
    for (kernel, f) in &kernels {
        if only.is_some_and(|o| o != format!("{name}/{kernel}")) {
            continue;
        }
        match count {
            Some(k) => (0..k).for_each(|_| f()),
            None => println!("rust {name} {kernel} {:.1}", time(rounds, ms, f)),
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut models, mut rounds, mut ms) = (None, 31usize, 20.0f64);
    let (mut only, mut count) = (None::<String>, None::<u64>);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--models" => models = Some(PathBuf::from(value())),
            "--rounds" => rounds = value().parse().expect("--rounds: a count"),
            "--ms" => ms = value().parse().expect("--ms: milliseconds"),
            "--only" => only = Some(value()),
            "--count" => count = Some(value().parse().expect("--count: a count")),
            _ => panic!(
                "unknown argument {a} (--models DIR, --rounds R, --ms T, --only MODEL/KERNEL, --count K)"
            ),
        }
    }
    let (puma, panda) = (puma(), panda());
    if let Some(dir) = models {
        std::fs::create_dir_all(&dir).expect("model directory");
        write_model::<6>(&dir, "puma560", &puma);
        write_model::<7>(&dir, "panda", &panda);
    }
    let only = only.as_deref();
    bench::<6>("puma560", &puma, (rounds, ms), only, count);
    bench::<7>("panda", &panda, (rounds, ms), only, count);
}

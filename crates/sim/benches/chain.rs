//! Criterion bench of the DH serial chain: PUMA 560 dynamics kernels, the cost of one full
//! 10 s closed-loop simulation (PD+ff, exp-sine per joint, DP5 at 2.5 ms) for n = 2..7 links,
//! and 10 s PUMA 560 simulations of 8 candidates in lockstep (AVX-512, AVX2) next to one
//! scalar simulation (`chain/puma560_10s`; per candidate: the 8-candidate time / 8).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use robot::{ChainParams, DhConvention, LinkParams, RobotModel, SerialChain, Vector};
use sim::batch::{PlanBatch, Simd};
use sim::testing::{chain_params, chain_plan, chain_sfcs, geared_link};
use sim::{PdFf, SfcFf, SimPlan};
use std::f64::consts::FRAC_PI_2;

#[path = "../../robot/tests/common/mod.rs"]
#[allow(dead_code)] // the fixture reader is for the chain tests
mod common;
use common::puma;

/// A synthetic anthropomorphic chain of `n` links: twists alternating +-90 deg, 0.3 m links
/// getting lighter outwards, geared motors (G = 50, Jm = 1e-4 kg m^2), viscous and Coulomb
/// friction, base z up.
fn synthetic(n: usize) -> ChainParams {
    chain_params(DhConvention::StandardDh, n, |i| {
        let m = 8.0 / (1.0 + i as f64);
        LinkParams {
            a_m: 0.3,
            alpha_rad: if i % 2 == 0 { FRAC_PI_2 } else { -FRAC_PI_2 },
            d_m: 0.05,
            mass_kg: m,
            com_m: [-0.15, 0.01, 0.02],
            inertia_kg_m2: [0.02 * m, 0.08 * m, 0.08 * m, 0.001, 0.0, 0.002],
            gear_ratio: 50.0,
            viscous_friction_nm_s_rad: 1.0,
            coulomb_friction_nm: 0.5,
            torque_limit_nm: 1e3,
            ..geared_link()
        }
    })
}

/// The synthetic chain of N links with exp-sine references (w_i = 2 + i rad/s), 10 s of DP5
/// at 2.5 ms from rest at zero, its torque limits, and a PD+ff law scaled to its inertia.
fn plan<const N: usize>() -> (SimPlan<SerialChain<N>, N>, PdFf<N>) {
    let chain = SerialChain::<N>::new(synthetic(N)).expect("synthetic chain");
    let m0 = chain.mass_matrix(&Vector::<N>::zeros()).diagonal();
    let pd = PdFf::new(m0 * 400.0, m0 * 40.0);
    let lim = chain.torque_limits();
    (chain_plan(chain, |i| 2.0 + i as f64, 10.0, lim, 0.0), pd)
}

fn puma_kernels(c: &mut Criterion) {
    let chain = puma();
    let q = Vector::<6>::from_column_slice(&[0.3, 0.8, -1.9, 0.5, 1.0, -0.4]);
    let qd = Vector::<6>::from_column_slice(&[1.0, -1.5, 2.0, 3.0, -2.0, 4.0]);
    let tau = Vector::<6>::from_column_slice(&[10.0, 40.0, 5.0, 1.0, 0.5, 0.2]);
    let mut g = c.benchmark_group("chain/puma560");
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            black_box(&chain).forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau))
        })
    });
    g.bench_function("forward_dynamics_aba", |b| {
        b.iter(|| {
            black_box(&chain).forward_dynamics_aba(black_box(&q), black_box(&qd), black_box(&tau))
        })
    });
    g.bench_function("inverse_dynamics_rnea", |b| {
        b.iter(|| {
            black_box(&chain).inverse_dynamics(black_box(&q), black_box(&qd), black_box(&tau))
        })
    });
    g.bench_function("mass_matrix_crba", |b| {
        b.iter(|| black_box(&chain).mass_matrix(black_box(&q)))
    });
    g.bench_function("coriolis_matrix", |b| {
        b.iter(|| black_box(&chain).coriolis_matrix(black_box(&q), black_box(&qd)))
    });
    g.finish();
}

fn sweep_one<const N: usize>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
) {
    let (plan, pd) = plan::<N>();
    g.bench_with_input(BenchmarkId::from_parameter(N), &N, |b, _| {
        b.iter(|| black_box(plan.metrics(black_box(&pd)).expect("simulation")))
    });
}

fn sim_sweep(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain/full_sim_10s_pd_ff");
    g.sample_size(10);
    sweep_one::<2>(&mut g);
    sweep_one::<3>(&mut g);
    sweep_one::<4>(&mut g);
    sweep_one::<6>(&mut g);
    sweep_one::<7>(&mut g);
    g.finish();
}

/// The PUMA 560 with Coulomb friction, exp-sine on every joint, 10 s of DP5 at 2.5 ms, its
/// torque limits, starting 0.1 rad off.
fn puma_plan() -> SimPlan<SerialChain<6>, 6> {
    let chain = puma();
    let lim = chain.torque_limits();
    chain_plan(chain, |i| 1.5 + 0.25 * i as f64, 10.0, lim, 0.1)
}

fn puma_lockstep(c: &mut Criterion) {
    let plan = puma_plan();
    let m0 = plan.plant().mass_matrix(&Vector::<6>::zeros()).diagonal();
    let pds: Vec<PdFf<6>> = (0..8)
        .map(|i| PdFf::new(m0 * (300.0 + 40.0 * i as f64), m0 * 30.0))
        .collect();
    // Eight SFC+ff laws of the paper's trapezoidal form, scaled per candidate and joint.
    let sfcs = chain_sfcs::<6>(8);
    let pd_refs: Vec<&PdFf<6>> = pds.iter().collect();
    let sfc_refs: Vec<&SfcFf<6>> = sfcs.iter().collect();
    let mut g = c.benchmark_group("chain/puma560_10s");
    g.sample_size(10);
    g.bench_function("scalar_pd_ff_1", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&pds[0])).expect("simulation")))
    });
    g.bench_function("scalar_sfc_ff_1", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&sfcs[0])).expect("simulation")))
    });
    for simd in [Simd::Avx512, Simd::Avx2] {
        if Simd::detected() < simd {
            continue;
        }
        let batch = PlanBatch::new(&plan).with_simd(simd);
        g.bench_function(format!("lockstep_{simd:?}_pd_ff_8"), |b| {
            b.iter(|| black_box(batch.metrics_batch(black_box(&pd_refs))))
        });
        g.bench_function(format!("lockstep_{simd:?}_sfc_ff_8"), |b| {
            b.iter(|| black_box(batch.metrics_batch(black_box(&sfc_refs))))
        });
    }
    g.finish();
}

criterion_group!(benches, puma_kernels, sim_sweep, puma_lockstep);
criterion_main!(benches);

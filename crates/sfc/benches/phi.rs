//! Criterion benchmark of `Sfc::phi` on the paper's joint-1 SFC (docs/paper-values.md §6) over a spread of
//! points covering every interval of both inputs and both signs, and of `SfcLanes::phi_v`
//! (eight or four maps at once in AVX-512 / AVX2) against eight scalar calls on the same
//! points: `phi_sweep/*` evaluate all 64 points, so divide by 64 for one evaluation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sfc::{paper_rule_table, Family, Inference, Sfc, SfcSpec};

fn joint1(inference: Inference) -> Sfc {
    Sfc::new(SfcSpec {
        family: Family::Trapezoidal,
        inference,
        x1_supports: vec![6.518, 53.77, 125.5],
        x2_supports: vec![122.2, 138.5, 871.8],
        singletons: vec![82.29, 204.5],
        rules: paper_rule_table(),
    })
    .expect("paper SFC is valid")
}

/// 64 points: 8 x1 values (one per signed interval) times 8 x2 values, shuffled so the
/// branch predictor cannot learn the interval sequence.
fn points() -> Vec<(f64, f64)> {
    let x1 = [3.2, 30.0, 80.0, 300.0, -1.1, -40.0, -100.0, -1000.0];
    let x2 = [50.0, 130.0, 500.0, 2000.0, -10.0, -125.0, -300.0, -900.0];
    let mut pts = Vec::new();
    for (i, a) in x1.iter().enumerate() {
        for (j, b) in x2.iter().enumerate() {
            pts.push(((i * 37 + j * 11) % 64, (*a, *b)));
        }
    }
    pts.sort_by_key(|p| p.0);
    pts.into_iter().map(|p| p.1).collect()
}

fn bench_phi(c: &mut Criterion) {
    let pts = points();
    for (name, inference) in [
        ("phi_product", Inference::Product),
        ("phi_minimum", Inference::Minimum),
    ] {
        let sfc = joint1(inference);
        let mut i = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                let (x1, x2) = pts[i & 63];
                i = i.wrapping_add(1);
                black_box(sfc.phi(black_box(x1), black_box(x2)))
            })
        });
    }
}

/// The harness alone (point lookup, black boxes, a trivial sum), to read phi's own cost.
fn bench_baseline(c: &mut Criterion) {
    let pts = points();
    let mut i = 0usize;
    c.bench_function("baseline_sum", |b| {
        b.iter(|| {
            let (x1, x2) = pts[i & 63];
            i = i.wrapping_add(1);
            black_box(black_box(x1) + black_box(x2))
        })
    });
}

/// Sum of `Sfc::phi` over every point, as eight maps (one per lane) would see them.
fn sweep_scalar(maps: &[Sfc; 8], x1: &[[f64; 8]; 8], x2: &[[f64; 8]; 8]) -> f64 {
    let mut acc = 0.0;
    for (a, b) in x1.iter().zip(x2) {
        for l in 0..8 {
            acc += maps[l].phi(a[l], b[l]);
        }
    }
    acc
}

#[cfg(target_arch = "x86_64")]
mod simd {
    use lanes::{Avx2, Avx512, Isa, Vf64};
    use sfc::SfcLanes;

    /// The same sum, eight lanes per AVX-512 register.
    #[target_feature(enable = "avx512f,avx2")]
    pub unsafe fn sweep_avx512(
        t: Avx512,
        l: &SfcLanes<'_, 8>,
        x1: &[[f64; 8]; 8],
        x2: &[[f64; 8]; 8],
    ) -> f64 {
        let mut acc = t.splat(0.0);
        for (a, b) in x1.iter().zip(x2) {
            acc = acc.add(l.phi_v(t, t.load(a), t.load(b)));
        }
        acc.to_array().iter().sum()
    }

    /// The same sum, two AVX2 registers of four lanes.
    #[target_feature(enable = "avx2")]
    pub unsafe fn sweep_avx2(
        t: Avx2,
        l: [&SfcLanes<'_, 4>; 2],
        x1: &[[f64; 8]; 8],
        x2: &[[f64; 8]; 8],
    ) -> f64 {
        let mut acc = t.splat(0.0);
        for (a, b) in x1.iter().zip(x2) {
            for (h, lanes) in l.iter().enumerate() {
                let half = |x: &[f64; 8]| -> [f64; 4] {
                    [x[4 * h], x[4 * h + 1], x[4 * h + 2], x[4 * h + 3]]
                };
                acc = acc.add(lanes.phi_v(t, t.load(&half(a)), t.load(&half(b))));
            }
        }
        acc.to_array().iter().sum()
    }
}

fn bench_lanes(c: &mut Criterion) {
    // Eight maps (the paper's joint-1 SFC scaled), the 64 points dealt out to the lanes.
    let maps: [Sfc; 8] = std::array::from_fn(|l| {
        let s = 0.7 + 0.1 * l as f64;
        let m = |v: &[f64]| v.iter().map(|x| x * s).collect::<Vec<_>>();
        Sfc::new(SfcSpec {
            family: Family::Trapezoidal,
            inference: Inference::Product,
            x1_supports: m(&[6.518, 53.77, 125.5]),
            x2_supports: m(&[122.2, 138.5, 871.8]),
            singletons: m(&[82.29, 204.5]),
            rules: paper_rule_table(),
        })
        .expect("scaled paper SFC is valid")
    });
    let pts = points();
    let x1: [[f64; 8]; 8] = std::array::from_fn(|r| std::array::from_fn(|l| pts[8 * r + l].0));
    let x2: [[f64; 8]; 8] = std::array::from_fn(|r| std::array::from_fn(|l| pts[8 * r + l].1));
    c.bench_function("phi_sweep/scalar", |b| {
        b.iter(|| black_box(sweep_scalar(black_box(&maps), &x1, &x2)))
    });
    #[cfg(target_arch = "x86_64")]
    {
        let refs: [&Sfc; 8] = std::array::from_fn(|l| &maps[l]);
        if let Some(t) = lanes::Avx512::new() {
            let lanes = sfc::SfcLanes::new(refs);
            c.bench_function("phi_sweep/avx512_x8", |b| {
                // SAFETY: the token proves AVX-512F and AVX2.
                b.iter(|| black_box(unsafe { simd::sweep_avx512(t, black_box(&lanes), &x1, &x2) }))
            });
        }
        if let Some(t) = lanes::Avx2::new() {
            let lo = sfc::SfcLanes::new([refs[0], refs[1], refs[2], refs[3]]);
            let hi = sfc::SfcLanes::new([refs[4], refs[5], refs[6], refs[7]]);
            c.bench_function("phi_sweep/avx2_x4x2", |b| {
                // SAFETY: the token proves AVX2.
                b.iter(|| {
                    black_box(unsafe { simd::sweep_avx2(t, black_box([&lo, &hi]), &x1, &x2) })
                })
            });
        }
    }
}

criterion_group!(benches, bench_phi, bench_baseline, bench_lanes);
criterion_main!(benches);

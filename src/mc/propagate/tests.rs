//! Unit tests of the propagation: chunks, kernels, bands and the delta method.

use super::super::{Dist, CHUNK};
use super::*;
use super::{chunk::*, prepared::*};
use crate::b0::B0Law;
use crate::b0::LawLibrary;
use crate::nose::Ogive;
use crate::solver::Stop;

/// Lf and tf columns per grid speed, and the counts.
type Columns = (Vec<Vec<f64>>, Vec<Vec<f64>>, ChunkCounts);

/// One chunk run into fresh columns.
fn chunk_columns(inputs: &McInputs, prep: &Prepared, seed: u64, chunk: usize, w: &mut Scratch) -> Columns {
    let g = inputs.speeds.len();
    let (mut depth, mut time) = (vec![vec![0.0; CHUNK]; g], vec![vec![0.0; CHUNK]; g]);
    let counts = run_chunk(
        inputs,
        prep,
        seed,
        chunk,
        CHUNK,
        w,
        &mut ChunkOut {
            depth: depth.iter_mut().map(Vec::as_mut_slice).collect(),
            time: time.iter_mut().map(Vec::as_mut_slice).collect(),
        },
    );
    (depth, time, counts)
}

/// Every sample of a chunk, taken one by one on the checked scalar path.
fn scalar_chunk(inputs: &McInputs, prep: &Prepared, w: &Scratch, count: usize) -> Columns {
    let g = inputs.speeds.len();
    let (mut depth, mut time) = (vec![vec![f64::NAN; count]; g], vec![vec![f64::NAN; count]; g]);
    let mut counts = ChunkCounts {
        invalid: vec![0; g],
        never: vec![0; g],
        kernel: vec![0; g],
    };
    for (k, &v) in inputs.speeds.iter().enumerate() {
        for s in 0..count {
            let mut x: [f64; 8] = std::array::from_fn(|i| w.cols[i][s]);
            x[0] += v;
            let th: Vec<f64> = match prep.chol {
                Some(_) => w.theta.iter().map(|c| c[s]).collect(),
                None => prep.theta.clone(),
            };
            match evaluate(inputs, prep, &x, &th) {
                Some(Stop::At { depth: d, time: t }) => (depth[k][s], time[k][s]) = (d, t),
                Some(Stop::Never) => {
                    counts.never[k] += 1;
                    (depth[k][s], time[k][s]) = (f64::INFINITY, f64::INFINITY);
                }
                None => counts.invalid[k] += 1,
            }
        }
    }
    (depth, time, counts)
}

fn assert_same(inputs: &McInputs) {
    let prep = prepare(inputs).unwrap();
    let mut w = Scratch::default();
    let (fast_depth, fast_time, fast) = chunk_columns(inputs, &prep, 11, 3, &mut w);
    let (slow_depth, slow_time, slow) = scalar_chunk(inputs, &prep, &w, CHUNK);
    let kernel_path = fast.kernel[inputs.speeds.len() - 1];
    let strength = !matches!(inputs.yield_stress, Dist::Fixed(0.0));
    let inertia = !matches!(&inputs.law, LawDraw::Fixed(NamedLaw { law: B0Law::Constant(c), .. }) if c.value() == 0.0);
    assert_eq!(
        kernel_path > CHUNK / 2,
        strength && inertia,
        "{kernel_path} samples took the column kernel at the top speed"
    );
    assert_eq!(fast.invalid, slow.invalid);
    assert_eq!(fast.never, slow.never);
    for (what, fast, slow) in [("Lf", &fast_depth, &slow_depth), ("tf", &fast_time, &slow_time)] {
        for (a, b) in fast.iter().flatten().zip(slow.iter().flatten()) {
            assert!(
                a == b || (a.is_nan() && b.is_nan()) || ((a - b) / b).abs() < 1e-14,
                "{what} {a:e} vs {b:e}"
            );
        }
    }
}

fn base(law: &str) -> McInputs {
    McInputs {
        speeds: vec![1e-3, 300.0, 1500.0, 3000.0],
        v0_scatter: Dist::Normal { mean: 0.0, sd: 5.0 },
        mass: Dist::Normal { mean: 3.6e-3, sd: 2e-3 },
        diameter: Dist::Fixed(6.4e-3),
        density: Dist::Fixed(2710.0),
        youngs_modulus: Dist::Fixed(68.9e9),
        poisson_ratio: Dist::Uniform { low: 0.2, high: 0.45 },
        yield_stress: Dist::Uniform { low: 0.0, high: 0.6e9 },
        friction: Dist::Uniform { low: -0.02, high: 0.2 },
        nose: Nose::Ogive(Ogive::new(3.0).unwrap()),
        a0: A0Law::Bishop,
        law: LawDraw::Fixed(LawLibrary::shipped().resolve(law, Some("aluminium-1")).unwrap()),
        model_error: super::ModelErrorDraw::None,
    }
}

#[test]
fn the_column_kernel_equals_the_checked_scalar_path_sample_by_sample() {
    // Wide spreads on purpose: negative masses and friction (outside the
    // domain), v0 near and below 0, a quartic that goes negative at low speed,
    // per-sample nose factors, and then no strength at all (never stops),
    // no inertia (b0 = 0) and a Tate A0.
    let mut cases = vec![base("quartic"), base("linear")];
    let mut none = base("quartic");
    none.yield_stress = Dist::Fixed(0.0);
    cases.push(none);
    let mut zero_b0 = base("quartic");
    zero_b0.law = LawDraw::Fixed(NamedLaw {
        name: "zero".into(),
        source: String::new(),
        target: None,
        law: B0Law::Constant(crate::b0::Constant::new(0.0).unwrap()),
    });
    zero_b0.a0 = A0Law::Tate;
    cases.push(zero_b0);
    for inputs in &cases {
        assert_same(inputs);
    }
    // E and nu fixed and a lognormal Y0: A0's logarithm comes from the
    // draws (ln Y0 = ln median + sigma z), for Bishop and Tate. (A spread
    // that reaches A0 near 0 would test only A0's own conditioning there:
    // d A0/A0 = -(2/3) (dY0/Y0)/A0.)
    for a0 in [A0Law::Bishop, A0Law::Tate] {
        let mut logs = base("quartic");
        logs.a0 = a0;
        logs.poisson_ratio = Dist::Fixed(0.33);
        logs.yield_stress = Dist::LogNormal {
            median: 0.4e9,
            sigma: 1.0,
        };
        assert_same(&logs);
        let mut w = Scratch::default();
        let (_, _, chunk) = chunk_columns(&logs, &prepare(&logs).unwrap(), 1, 0, &mut w);
        assert_eq!(w.ln_yield.len(), CHUNK, "the kernel took ln Y0 from the draws");
        assert!(chunk.invalid.iter().all(|&n| n > 0));
    }
    let prep = prepare(&cases[2]).unwrap();
    let (_, _, chunk) = chunk_columns(&cases[2], &prep, 1, 0, &mut Scratch::default());
    assert!(chunk.never.iter().all(|&n| n > 0), "no strength: samples never stop");
    let prep = prepare(&cases[0]).unwrap();
    let (depth, time, chunk) = chunk_columns(&cases[0], &prep, 1, 0, &mut Scratch::default());
    assert!(
        chunk.invalid.iter().all(|&n| n > 0),
        "negative masses are outside the domain"
    );
    for k in 0..cases[0].speeds.len() {
        let marked = depth[k]
            .iter()
            .zip(&time[k])
            .filter(|(d, t)| d.is_nan() && t.is_nan())
            .count();
        assert_eq!(
            marked, chunk.invalid[k],
            "each invalid draw leaves NaN in its slots, and only it"
        );
    }
}

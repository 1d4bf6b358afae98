//! One grasp reflex decision (paper 000): the joint distances, the model's terms, the
//! multinomial logit, Eq. 2, the p* rule and Eq. 3, on a model trained on synthetic readings
//! (8 states, 6 joints, every candidate term offered).
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tactus_grasp::reflex::{LabelledReading, ReflexModel, ReflexParams, State};

const REF: [f64; 6] = [1.0, 1.1, 1.2, 1.0, 0.9, 1.5];

fn model() -> ReflexModel {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut normal = move || {
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let mut data = Vec::new();
    for (k, &state) in State::PAPER.iter().enumerate() {
        for placement in 0..10 {
            let mut q = REF;
            match state {
                State::SecureGrasp => {}
                State::NoContact => q[..4].iter_mut().for_each(|v| *v += 0.25),
                _ => q[k - 1] += 0.12,
            }
            let pose: Vec<f64> = q.iter().map(|v| v + 0.03 * normal()).collect();
            for _ in 0..10 {
                data.push(LabelledReading {
                    tool: "synthetic".into(),
                    state,
                    placement,
                    joints: pose.iter().map(|v| v + 0.005 * normal()).collect(),
                    pressure: vec![0.0; 5],
                    reference: REF.to_vec(),
                });
            }
        }
    }
    let joints = [
        "index",
        "middle",
        "ring",
        "pinky",
        "thumb_flexor",
        "thumb_rotator",
    ];
    let arrays = ["index", "middle", "ring", "pinky", "thumb"];
    ReflexModel::train(
        &data,
        &State::PAPER,
        joints.map(String::from).to_vec(),
        arrays.map(String::from).to_vec(),
        ReflexParams::default(),
        0.7,
    )
    .expect("the synthetic model trains")
}

fn bench(c: &mut Criterion) {
    let m = model();
    let mut scratch = m.scratch();
    let mut p = vec![0.0; m.states.len()];
    let q = [1.05, 1.1, 1.3, 1.0, 0.92, 1.5];
    let pressure = [0.0; 5];
    c.bench_function(&format!("reflex_decision ({} terms)", m.terms.len()), |b| {
        b.iter(|| {
            m.decide_into(black_box(&q), &pressure, &REF, &mut scratch, &mut p)
                .expect("a decision")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

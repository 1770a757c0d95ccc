//! The neighbour grid and its sums on the GPU against brute force: for
//! 2^12 particles in four configurations (uniform, clustered, all in one
//! cell, on a lattice of cell boundaries, each with particles outside the
//! grid's bounds, where cells are hashed), every sum a `Neighbors` node
//! computes matches an O(N²) CPU evaluation in f64; and a symmetric pair
//! force conserves momentum.
//!
//! The sums reach the readback through `Set` nodes that copy them into
//! attributes in the step that computed them; with zero velocity and no
//! force the positions read back are those the grid was built from.

mod common;

use common::*;
use snowdrift::ir::kernels;

const N: usize = 1 << 12;

/// An effect of `N` particles placed by `position` (an init expression),
/// each with a random weight `w`, whose update copies four sums into
/// attributes: the count, a poly6 density of the weights, the weighted
/// offsets and the spiky gradient of the others.
fn sums_effect(position: &str, radius: f32, bounds: f32) -> String {
    format!(
        r#"Effect(
    name: "sums",
    capacity: {N},
    seed: 11,
    attributes: {{ "w": F32, "n": F32, "dens": F32, "pull": Vec3, "grad": Vec3 }},
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: {N})],
            shape: Point((0.0, 0.0, 0.0)),
            init: {{
                "position": "{position}",
                "velocity": (0.0, 0.0, 0.0),
                "lifetime": 100.0,
                "w": Uniform(0.5, 2.0),
            }},
        ),
        "crowd": Neighbors(
            radius: {radius:?},
            bounds: ((-{bounds:?}, -{bounds:?}, -{bounds:?}), ({bounds:?}, {bounds:?}, {bounds:?})),
            sums: {{
                "n": 1.0,
                "dens": "other.w * poly6(distance, {radius:?})",
                "pull": "offset * other.w",
                "grad": "spiky_grad(offset, {radius:?})",
            }},
        ),
        "set_n": Set(attr: "n", value: "crowd.n"),
        "set_dens": Set(attr: "dens", value: "crowd.dens"),
        "set_pull": Set(attr: "pull", value: "crowd.pull"),
        "set_grad": Set(attr: "grad", value: "crowd.grad"),
    }},
    update: ["set_n", "set_dens", "set_pull", "set_grad"],
)"#
    )
}

/// One particle's sums by brute force: the value of each of the 8 sum
/// components (n, dens, pull xyz, grad xyz) and the sum of their terms'
/// magnitudes (the scale a relative error is measured against), over the
/// pairs certainly inside the radius; and the terms of the pairs whose
/// squared distance is within `band` (relative) of the radius's, which the
/// GPU's f32 rounding may count or not (`band` 0: offsets are exact, and a
/// pair counts when its squared distance is below the radius's).
struct Brute {
    sum: [f64; 8],
    scale: [f64; 8],
    edge: Vec<[f64; 8]>,
}

fn brute(pos: &[[f32; 3]], w: &[f32], i: usize, r: f32, band: f64) -> Brute {
    let mut b = Brute {
        sum: [0.0; 8],
        scale: [0.0; 8],
        edge: Vec::new(),
    };
    let r2 = (r * r) as f64;
    for j in 0..pos.len() {
        if j == i {
            continue;
        }
        // The offset as the GPU computes it (one f32 subtraction each).
        let o = [0, 1, 2].map(|k| pos[j][k] - pos[i][k]);
        let d2 = o.iter().map(|x| *x as f64 * *x as f64).sum::<f64>();
        if d2 >= r2 * (1.0 + band) {
            continue;
        }
        let d = d2.sqrt() as f32;
        let g = kernels::spiky_grad(o, r);
        let wj = w[j] as f64;
        let term = [
            1.0,
            wj * kernels::poly6(d, r) as f64,
            o[0] as f64 * wj,
            o[1] as f64 * wj,
            o[2] as f64 * wj,
            g[0] as f64,
            g[1] as f64,
            g[2] as f64,
        ];
        if band > 0.0 && d2 >= r2 * (1.0 - band) {
            b.edge.push(term);
            continue;
        }
        for (k, t) in term.iter().enumerate() {
            b.sum[k] += t;
            b.scale[k] += t.abs();
        }
    }
    b
}

/// Runs one step of `position`'s configuration and compares every
/// particle's sums with brute force: within 1e-4 of the sum of the terms'
/// magnitudes (so sums whose terms cancel are held to the same absolute
/// rounding as those that add up). A particle with pairs on the radius
/// itself matches with some subset of them, checked for zero or one such
/// pair; more are counted and must be rare.
fn check_configuration(label: &str, position: &str, radius: f32, bounds: f32, band: f64) -> f64 {
    let c = compile(&sums_effect(position, radius, bounds));
    let mut s = sim(&c);
    step(&mut s, 1.0 / 60.0);
    let p = particles(&mut s);
    assert_eq!(p.len(), N, "{label}: every particle is born");
    let col = |name: &str| {
        p.column(name)
            .unwrap_or_else(|| panic!("no column {name}: {:?}", p.columns))
    };
    let cols = [
        col("n"),
        col("dens"),
        col("pull.x"),
        col("pull.y"),
        col("pull.z"),
        col("grad.x"),
        col("grad.y"),
        col("grad.z"),
    ];
    let wcol = col("w");
    let pos: Vec<[f32; 3]> = (0..N).map(|i| p.position(i)).collect();
    let w: Vec<f32> = (0..N).map(|i| p.row(i)[wcol]).collect();
    let mut worst = 0.0f64;
    let mut undecided = 0;
    let mut neighbours = 0.0;
    for i in 0..N {
        let b = brute(&pos, &w, i, radius, band);
        let gpu: Vec<f64> = cols.iter().map(|&c| p.row(i)[c] as f64).collect();
        let err = |extra: &[f64; 8]| {
            (0..8)
                .map(|k| {
                    let want = b.sum[k] + extra[k];
                    let scale = (b.scale[k] + extra[k].abs()).max(1e-6);
                    (gpu[k] - want).abs() / scale
                })
                .fold(0.0, f64::max)
        };
        let e = match b.edge.len() {
            0 => err(&[0.0; 8]),
            1 => err(&[0.0; 8]).min(err(&b.edge[0])),
            _ => {
                undecided += 1;
                continue;
            }
        };
        neighbours += b.sum[0];
        assert!(
            e <= 1e-4,
            "{label}: particle {i} at {:?}: GPU sums {gpu:?}, brute force {:?} (scale {:?}): relative error {e:e}",
            pos[i],
            b.sum,
            b.scale
        );
        worst = worst.max(e);
    }
    assert!(
        undecided <= N / 1000,
        "{label}: {undecided} particles have several pairs on the radius itself"
    );
    eprintln!(
        "{label}: {N} particles, {:.1} neighbours each on average, worst relative error {worst:.2e}, {undecided} undecided",
        neighbours / N as f64
    );
    worst
}

#[test]
fn uniform_particles_sum_as_brute_force_does() {
    // About 30 neighbours each; a quarter of the cube lies outside the
    // bounds, in hashed cells.
    let pos = "vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0))";
    check_configuration("uniform", pos, 0.24, 0.8, 1e-5);
}

#[test]
fn clustered_particles_sum_as_brute_force_does() {
    // 16 tight clusters of about 256: crowded cells, hundreds of
    // neighbours each, some clusters outside the bounds.
    let pos = "floor(vec3(uniform(0.0, 4.0), uniform(0.0, 2.0), uniform(0.0, 2.0))) * 0.6 - vec3(1.0, 0.5, 0.5) + vec3(uniform(-0.06, 0.06), uniform(-0.06, 0.06), uniform(-0.06, 0.06))";
    check_configuration("clustered", pos, 0.2, 0.7, 1e-5);
}

#[test]
fn particles_all_in_one_cell_sum_as_brute_force_does() {
    // Every particle in one cell: 4095 neighbours each, no cap on a cell.
    let pos = "vec3(uniform(0.01, 0.2), uniform(0.01, 0.2), uniform(0.01, 0.2))";
    check_configuration("one cell", pos, 0.25, 1.0, 1e-5);
}

#[test]
fn particles_on_cell_boundaries_sum_as_brute_force_does() {
    // A lattice of spacing r / 2 from the bounds' corner: every
    // coordinate on or halfway between cell walls, offsets exact in f32,
    // so pairs at exactly the radius are excluded on both sides.
    let pos = "floor(vec3(uniform(0.0, 16.0), uniform(0.0, 16.0), uniform(0.0, 16.0))) * 0.125 - vec3(1.0)";
    check_configuration("cell boundaries", pos, 0.25, 0.75, 0.0);
}

#[test]
fn a_symmetric_pair_force_conserves_momentum() {
    // Soft repulsion between every pair closer than 0.2, from random
    // velocities: each pair's pushes are equal and opposite, so the total
    // momentum (equal masses) stays what it was while each particle's
    // changes.
    let text = format!(
        r#"Effect(
    name: "push",
    capacity: {N},
    seed: 5,
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: {N})],
            shape: Point((0.0, 0.0, 0.0)),
            init: {{
                "position": "vec3(uniform(-0.8, 0.8), uniform(-0.8, 0.8), uniform(-0.8, 0.8))",
                "velocity": "vec3(uniform(-0.5, 1.0), uniform(-0.5, 0.5), uniform(-0.5, 0.5))",
                "lifetime": 100.0,
            }},
        ),
        "crowd": Neighbors(
            radius: 0.2,
            bounds: ((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)),
            sums: {{ "push": "-offset / max(distance, 1e-4) * (0.2 - distance) * 30.0" }},
        ),
        "apart": Force("crowd.push"),
    }},
    update: ["apart"],
)"#
    );
    let c = compile(&text);
    let mut s = sim(&c);
    step(&mut s, 1.0 / 60.0);
    let before = particles(&mut s);
    steps(&mut s, 20, 1.0 / 60.0);
    let after = particles(&mut s);
    assert_eq!(after.len(), N);
    let total = |p: &snowdrift::runtime::Particles| {
        let mut m = [0.0f64; 3];
        for i in 0..p.len() {
            let v = p.velocity(i);
            for k in 0..3 {
                m[k] += v[k] as f64;
            }
        }
        m
    };
    let (m0, m1) = (total(&before), total(&after));
    let changed: f64 = (0..N)
        .map(|i| {
            let (a, b) = (before.velocity(i), after.velocity(i));
            (0..3).map(|k| (b[k] - a[k]).abs() as f64).sum::<f64>()
        })
        .sum();
    let drift = (0..3).map(|k| (m1[k] - m0[k]).abs()).fold(0.0, f64::max);
    eprintln!(
        "momentum {m0:?} -> {m1:?}: drift {drift:.3e} against {changed:.3e} of velocity changed"
    );
    assert!(changed > 10.0, "the force did nothing: {changed}");
    assert!(
        drift <= 1e-5 * changed,
        "momentum drifted by {drift:e} (velocities changed by {changed:e} in all)"
    );
}

#[test]
fn the_same_effect_gives_the_same_particles_every_run() {
    // Each cell's particles are put in slot order before the sums, so the
    // terms add in one order however the GPU's threads ran the counts.
    let text = replace_once(
        &sums_effect(
            "vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0))",
            0.24,
            0.8,
        ),
        "\"velocity\": (0.0, 0.0, 0.0)",
        "\"velocity\": \"rand_dir()\"",
    );
    let text = replace_once(&text, "update: [", "update: [\"mix\", ");
    let text = replace_once(
        &text,
        "\"set_n\":",
        "\"mix\": Force(\"crowd.grad * 0.01 + crowd.pull\"),\n        \"set_n\":",
    );
    let c = compile(&text);
    let run = || {
        let mut s = sim(&c);
        steps(&mut s, 30, 1.0 / 60.0);
        particles(&mut s)
    };
    let (a, b) = (run(), run());
    assert_eq!(a.len(), N);
    assert!(a == b, "two runs of one effect and seed differ");
}

#[test]
fn a_flock_keeps_under_its_max_speed() {
    // The shipped flock: every bird's speed at most `max_speed` (2.6 m/s;
    // the collisions after it only slow birds down), and the flock flying.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/flock.ron"))
        .expect("pipelines/flock.ron");
    let file = snowdrift::SourceFile::new("pipelines/flock.ron", text);
    let c = snowdrift::compile(&file)
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled;
    let mut s = sim(&c);
    let mut fastest: f64 = 0.0;
    let mut mean = 0.0;
    for _ in 0..4 {
        steps(&mut s, 30, 1.0 / 60.0);
        let p = particles(&mut s);
        assert_eq!(p.len(), 3000);
        let speeds: Vec<f64> = (0..p.len()).map(|i| length(p.velocity(i))).collect();
        fastest = speeds.iter().copied().fold(fastest, f64::max);
        mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    }
    eprintln!("flock: fastest {fastest:.4} m/s, mean {mean:.3} m/s (max_speed 2.6)");
    assert!(
        fastest <= 2.6 * (1.0 + 1e-5),
        "a bird flies at {fastest} m/s"
    );
    assert!(mean > 1.0, "the flock hardly flies: mean speed {mean}");
}

#[test]
fn a_flock_is_the_neighbors_node_and_set_the_readme_gives() {
    // pipelines/flock.ron with its `Flock` written out as the README's
    // expansion: the same particles, bit for bit.
    let (text, expanded) = expand_node(
        "flock.ron",
        "\"flock\": Flock(",
        r#""flock": Neighbors(radius: 0.35, bounds: ((-3.5, 0.0, -3.5), (3.5, 3.5, 3.5)), sums: {
            "n": 1.0,
            "away": "-offset / max(distance * distance, 1e-6)",
            "heading": "other.velocity",
            "mid": "offset",
        }),
        "steer": Set(attr: "velocity", value: "clamp_length(velocity + (0.015 * flock.away + (flock.n > 0.0 ? 1.2 * (flock.heading / flock.n - velocity) + 0.6 * flock.mid / flock.n : vec3(0.0))) * dt, 2.6)"),
"#,
    );
    let expanded = replace_once(&expanded, "\"flock\", \"statue\"", "\"steer\", \"statue\"");
    let run = |text: &str| particles_after("pipelines/flock.ron", text, 40, 1.0 / 60.0);
    let (a, b) = (run(&text), run(&expanded));
    assert_eq!(a.len(), 3000);
    assert!(a == b, "the Flock and its expansion differ");
}

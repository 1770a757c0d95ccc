//! Sums in two passes and the SPH fluid built on them: a `then` sum that
//! reads both particles' first-pass sums matches an O(N²) CPU evaluation
//! in f64 at 2^12 particles; a fluid left to settle in a tank rests at its
//! rest density (measured from the positions read back, by brute force on
//! the CPU); and `Fluid` is the `Neighbors` node and `Force` the README
//! writes out.

mod common;

use common::*;
use snowdrift::ir::kernels;

const N: usize = 1 << 12;
const RADIUS: f32 = 0.24;

/// `N` uniform particles with random weights `w`; a first pass sums a
/// weighted density, a second (`then`) a vector and a scalar that read
/// this particle's density and the other's; the update copies all three
/// into attributes.
fn two_pass_effect() -> String {
    let r = RADIUS;
    format!(
        r#"Effect(
    name: "two_pass",
    capacity: {N},
    seed: 13,
    attributes: {{ "w": F32, "dens": F32, "mix": Vec3, "both": F32 }},
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: {N})],
            shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 1.0, 1.0)),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0, "w": Uniform(0.5, 2.0) }},
        ),
        "crowd": Neighbors(
            radius: {r:?},
            bounds: ((-0.8, -0.8, -0.8), (0.8, 0.8, 0.8)),
            sums: {{ "dens": "other.w * poly6(distance, {r:?})" }},
            then: {{
                "mix": "(crowd.dens - 2.0 * other.crowd.dens) * offset * poly6(distance, {r:?})",
                "both": "crowd.dens * other.crowd.dens * other.w",
            }},
        ),
        "set_dens": Set(attr: "dens", value: "crowd.dens"),
        "set_mix": Set(attr: "mix", value: "crowd.mix"),
        "set_both": Set(attr: "both", value: "crowd.both"),
    }},
    update: ["set_dens", "set_mix", "set_both"],
)"#
    )
}

/// The pairs of `i` inside the radius by the GPU's f32 offsets, and
/// whether any pair lies within `band` (relative) of the radius, where
/// f32 rounding may count it or not.
fn pairs(pos: &[[f32; 3]], i: usize, band: f64) -> (Vec<(usize, [f32; 3])>, bool) {
    let r2 = (RADIUS * RADIUS) as f64;
    let mut near = Vec::new();
    let mut edge = false;
    for (j, q) in pos.iter().enumerate() {
        if j == i {
            continue;
        }
        let o = [0, 1, 2].map(|k| q[k] - pos[i][k]);
        let d2 = o.iter().map(|x| *x as f64 * *x as f64).sum::<f64>();
        edge |= (d2 - r2).abs() < r2 * band;
        if d2 < r2 {
            near.push((j, o));
        }
    }
    (near, edge)
}

#[test]
fn then_sums_read_both_particles_first_pass_sums_as_brute_force_does() {
    let c = compile(&two_pass_effect());
    let mut s = sim(&c);
    step(&mut s, 1.0 / 60.0);
    let p = particles(&mut s);
    assert_eq!(p.len(), N, "every particle is born");
    let col = |name: &str| p.column(name).unwrap_or_else(|| panic!("no column {name}"));
    let (wc, dc, bc) = (col("w"), col("dens"), col("both"));
    let mc = [col("mix.x"), col("mix.y"), col("mix.z")];
    let pos: Vec<[f32; 3]> = (0..N).map(|i| p.position(i)).collect();
    let w: Vec<f64> = (0..N).map(|i| p.row(i)[wc] as f64).collect();
    let near: Vec<_> = (0..N).map(|i| pairs(&pos, i, 1e-5)).collect();
    // The first pass, in f64 on the CPU.
    let dens: Vec<f64> = (0..N)
        .map(|i| {
            near[i]
                .0
                .iter()
                .map(|&(j, o)| {
                    let d = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
                    w[j] * kernels::poly6(d, RADIUS) as f64
                })
                .sum()
        })
        .collect();
    let (mut worst, mut undecided, mut neighbours) = (0.0f64, 0, 0usize);
    for i in 0..N {
        // A pair on the radius leaves `both` undecided (its term has no
        // kernel that vanishes there, as poly6 does in the densities).
        if near[i].1 {
            undecided += 1;
            continue;
        }
        neighbours += near[i].0.len();
        let (mut want, mut scale) = ([0.0f64; 5], [0.0f64; 5]);
        for &(j, o) in &near[i].0 {
            let d = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
            let k = (dens[i] - 2.0 * dens[j]) * kernels::poly6(d, RADIUS) as f64;
            let terms = [
                k * o[0] as f64,
                k * o[1] as f64,
                k * o[2] as f64,
                dens[i] * dens[j] * w[j],
                0.0,
            ];
            for t in 0..4 {
                want[t] += terms[t];
                scale[t] += terms[t].abs();
            }
        }
        want[4] = dens[i];
        scale[4] = dens[i].abs();
        let row = p.row(i);
        let gpu = [
            row[mc[0]] as f64,
            row[mc[1]] as f64,
            row[mc[2]] as f64,
            row[bc] as f64,
            row[dc] as f64,
        ];
        for t in 0..5 {
            let e = (gpu[t] - want[t]).abs() / scale[t].max(1e-6);
            assert!(
                e <= 1e-4,
                "particle {i}: component {t} is {} on the GPU, {} by brute force (scale {}): relative error {e:e}",
                gpu[t],
                want[t],
                scale[t]
            );
            worst = worst.max(e);
        }
    }
    eprintln!(
        "two passes: {N} particles, {:.1} neighbours each, worst relative error {worst:.2e}, {undecided} undecided",
        neighbours as f64 / (N - undecided) as f64
    );
    assert!(undecided <= N / 1000, "{undecided} particles undecided");
    assert!(
        neighbours > 20 * (N - undecided),
        "too few neighbours to test"
    );
}

/// A tank 0.4 m square of water 5 cm in radius, filled to about 25 cm:
/// 2560 particles (at rest, `radius / 2` = 2.5 cm apart) born at random in
/// the lower part of the tank, left 1.5 s to settle.
const TANK: &str = r#"Effect(
    name: "tank",
    capacity: 2560,
    seed: 8,
    time_step: 0.002,
    nodes: {
        "fill": Spawn(
            bursts: [Burst(at: 0.0, count: 2560)],
            shape: Box(center: (0.0, 0.125, 0.0), half: (0.2, 0.125, 0.2)),
            init: { "velocity": (0.0, 0.0, 0.0), "lifetime": 1000.0 },
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "water": Fluid(
            radius: 0.05,
            bounds: ((-0.2, 0.0, -0.2), (0.2, 0.5, 0.2)),
            rest_density: 1000.0,
            stiffness: 30.0,
            viscosity: 0.01,
        ),
        "tank": Collide(
            shape: Box(center: (0.0, 0.25, 0.0), half: (0.2, 0.25, 0.2), inside: true),
            restitution: 0.0,
        ),
    },
    update: ["gravity", "water", "tank"],
)"#;

#[test]
fn a_resting_fluid_is_within_five_percent_of_its_rest_density() {
    let (h, rest) = (0.05f32, 1000.0f64);
    let c = compile(TANK);
    let mut s = sim(&c);
    steps(&mut s, 750, 0.002);
    let p = particles(&mut s);
    assert_eq!(p.len(), 2560, "no particle is lost");
    let pos: Vec<[f32; 3]> = (0..p.len()).map(|i| p.position(i)).collect();
    let speed = (0..p.len()).map(|i| length(p.velocity(i))).sum::<f64>() / p.len() as f64;
    // The density by brute force from the positions, in f64: the mass the
    // README gives times poly6 over every particle within h, itself too.
    let m = kernels::lattice_mass(rest as f32, h) as f64;
    let density = |i: usize| -> f64 {
        pos.iter()
            .map(|q| {
                let d = ((0..3)
                    .map(|k| (q[k] - pos[i][k]) as f64)
                    .map(|x| x * x)
                    .sum::<f64>())
                .sqrt();
                m * kernels::poly6(d as f32, h) as f64
            })
            .sum()
    };
    // Inside: at least h from the walls and the floor, and h below the
    // surface (the height under which 98% of the particles lie), where no
    // kernel is cut short.
    let mut ys: Vec<f32> = pos.iter().map(|q| q[1]).collect();
    ys.sort_by(f32::total_cmp);
    let surface = ys[ys.len() * 98 / 100];
    let inside: Vec<f64> = (0..pos.len())
        .filter(|&i| {
            let q = pos[i];
            q[0].abs() < 0.2 - h && q[2].abs() < 0.2 - h && q[1] > h && q[1] < surface - h
        })
        .map(density)
        .collect();
    assert!(
        inside.len() > 100,
        "only {} particles inside the fluid",
        inside.len()
    );
    let mean = inside.iter().sum::<f64>() / inside.len() as f64;
    let lo = inside.iter().copied().fold(f64::MAX, f64::min);
    let hi = inside.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "tank after 1.5 s: surface {surface:.3} m, mean speed {speed:.4} m/s, {} particles inside: density mean {mean:.1}, min {lo:.1}, max {hi:.1} (rest {rest})",
        inside.len()
    );
    assert!(
        speed < 0.05,
        "the fluid is not at rest: mean speed {speed} m/s"
    );
    assert!(
        (mean - rest).abs() <= 0.05 * rest,
        "the resting density is {mean}, not within 5% of {rest}"
    );
}

#[test]
fn a_fluid_is_the_neighbors_node_and_force_the_readme_gives() {
    // pipelines/splash.ron with its `Fluid` written out as the README's
    // expansion: the same particles, bit for bit. `m` is the mass that
    // gives a lattice `radius / 2` apart the rest density, `own` its
    // share of its own density (m poly6(0, radius)).
    let (h, rho, k, nu) = (0.05f32, 1000.0f32, 30.0f32, 0.005f32);
    let m = kernels::lattice_mass(rho, h);
    let own = m * kernels::poly6(0.0, h);
    let rho_i = format!("(water.density + {own:?})");
    let rho_j = format!("(other.water.density + {own:?})");
    let expansion = format!(
        r#""water": Neighbors(radius: {h:?}, bounds: ((-0.3, 0.0, -0.2), (0.3, 0.8, 0.2)),
            sums: {{ "density": "{m:?} * poly6(distance, {h:?})" }},
            then: {{
                "pressure": "-{k:?} * {m:?} * (max({rho_i} - {rho:?}, 0.0) / ({rho_i} * {rho_i}) + max({rho_j} - {rho:?}, 0.0) / ({rho_j} * {rho_j})) * spiky_grad(offset, {h:?})",
                "viscosity": "{nu:?} * {m:?} * (other.velocity - velocity) * visc_lap(distance, {h:?}) / {rho_j}",
            }},
        ),
        "flow": Force("water.pressure + water.viscosity"),
"#
    );
    let (text, expanded) = expand_node("splash.ron", "\"water\": Fluid(", &expansion);
    let expanded = replace_once(&expanded, "\"water\", \"tank\"", "\"flow\", \"tank\"");
    let run = |text: &str| particles_after("pipelines/splash.ron", text, 60, 0.002);
    let (a, b) = (run(&text), run(&expanded));
    assert_eq!(a.len(), 3072);
    assert!(a == b, "the Fluid and its expansion differ");
}

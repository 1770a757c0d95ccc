// The fountain's update written by hand, for `snowdrift bench`: the same
// arithmetic and the same particle layout as the generated update pass of
// pipelines/fountain.ron (gravity, drag 0.1, ground plane with restitution
// 0.3 and friction 0.2, semi-implicit Euler, kill by age), with no
// generality at all. The generated kernel should come close to it.

struct Particle {
    l0: vec4<f32>, // position.xyz, age
    l1: vec4<f32>, // velocity.xyz, lifetime
}

struct Frame {
    gravity: vec3<f32>,
    dt: f32,
    range: u32,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> src: array<Particle>;
@group(0) @binding(2) var<storage, read_write> dst: array<Particle>;

// The bench sets this to the generated passes' workgroup size.
override workgroup: u32 = 64u;

// Structured as the generated pass is: the step is a function whose every
// exit returns the particle (dead ones with lifetime 0) and the entry point
// stores it once, so the comparison measures the same memory traffic.
fn step_particle(p: Particle) -> Particle {
    if (!(p.l1.w > 0.0)) {
        return p;
    }
    let dt = frame.dt;
    var v = (p.l1.xyz + frame.gravity * dt) * exp(-0.1 * dt);
    var x = p.l0.xyz;
    let pred = x + v * dt;
    if (pred.y < 0.0) {
        if (v.y < 0.0) {
            v = vec3<f32>(0.8 * v.x, -0.3 * v.y, 0.8 * v.z);
        }
        // Reflect the penetration (x 1.3), then back off so integration lands there.
        x = vec3<f32>(pred.x, -0.3 * pred.y, pred.z) - v * dt;
    }
    x += v * dt;
    let age = p.l0.w + dt;
    if (age > p.l1.w) {
        return Particle(p.l0, vec4<f32>(p.l1.xyz, 0.0));
    }
    return Particle(vec4<f32>(x, age), vec4<f32>(v, p.l1.w));
}

@compute @workgroup_size(workgroup)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * workgroup;
    if (i >= frame.range) {
        return;
    }
    dst[i] = step_particle(src[i]);
}

//! The structs shared by Rust and WGSL, one `#[repr(C)]` Pod type each,
//! declared once with `gpu_struct!`: the Rust type the runtime and the
//! renderer write or read, and the WGSL `struct` text generated from the
//! same list ([`GpuStruct::wgsl`]), which the code generator emits. The
//! two whose WGSL lives in `shaders/` (the sort's `SortPass`, the lookup's
//! `DmMap`) are held against naga's layout of those files in this
//! module's tests, as every generated one is against a module that uses
//! it. GPU-free: the codegen, the runtime and the
//! renderer all read the layout from here.

/// One member of a shared struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    /// The field's name, the same in Rust and WGSL.
    pub name: &'static str,
    /// Its WGSL type (`atomic<u32>` where the shaders count with it).
    pub wgsl: &'static str,
    /// Its byte offset in the Rust struct (`offset_of!`).
    pub offset: u32,
}

/// A struct laid out the same in Rust and WGSL.
pub trait GpuStruct: bytemuck::Pod {
    /// Its WGSL name.
    const NAME: &'static str;
    /// Its members in order, with their Rust offsets.
    fn members() -> Vec<Member>;
    /// WGSL lines after the members (a runtime-sized array), or nothing.
    fn tail() -> &'static str {
        ""
    }
    /// The `struct` declaration the shaders use.
    fn wgsl() -> String {
        let mut s = format!("struct {} {{\n", Self::NAME);
        for m in Self::members() {
            s.push_str(&format!("    {}: {},\n", m.name, m.wgsl));
        }
        s.push_str(Self::tail());
        s.push_str("}\n");
        s
    }
    /// Its size in bytes (the Rust size; WGSL's must be the same).
    fn size() -> u32 {
        std::mem::size_of::<Self>() as u32
    }
    /// The offset of member `name` (`None`: no such member).
    fn offset(name: &str) -> Option<u32> {
        Self::members()
            .into_iter()
            .find(|m| m.name == name)
            .map(|m| m.offset)
    }
}

/// A shared struct as data: what the layout test holds against naga's
/// layout of a module that declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct StructInfo {
    /// Its WGSL name.
    pub name: &'static str,
    /// Its members in order, with their WGSL types and Rust offsets.
    pub members: Vec<Member>,
    /// Its Rust size in bytes.
    pub size: u32,
    /// WGSL lines after the members (a runtime-sized array), or nothing.
    pub tail: &'static str,
    /// The `struct` declaration [`GpuStruct::wgsl`] writes.
    pub wgsl: String,
}

impl StructInfo {
    /// The description of `T`.
    pub fn of<T: GpuStruct>() -> StructInfo {
        StructInfo {
            name: T::NAME,
            members: T::members(),
            size: T::size(),
            tail: T::tail(),
            wgsl: T::wgsl(),
        }
    }
}

/// Declares every [`GpuStruct`] at once: `struct Name as "WgslName" {
/// field: RustType = "wgsl type", .. }`, each optionally followed by
/// `tail "..."` for WGSL lines with no Rust counterpart (a trailing
/// runtime-sized array); and [`all`], the list of them.
macro_rules! gpu_structs {
    ($(
        $(#[$meta:meta])*
        struct $name:ident as $wgsl_name:literal {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty = $wgsl:literal ),* $(,)?
        }
        $(tail $tail:literal)?
    )*) => {
        $(
            $(#[$meta])*
            #[repr(C)]
            #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
            pub struct $name {
                $( $(#[$fmeta])* pub $field: $ty, )*
            }

            impl GpuStruct for $name {
                const NAME: &'static str = $wgsl_name;
                fn members() -> Vec<Member> {
                    vec![$(Member {
                        name: stringify!($field),
                        wgsl: $wgsl,
                        offset: std::mem::offset_of!($name, $field) as u32,
                    }),*]
                }
                $(fn tail() -> &'static str {
                    $tail
                })?
            }
        )*

        /// Every shared struct, in declaration order: the list the layout
        /// test walks (made by the same macro that declares them, so none
        /// can be left out).
        pub fn all() -> Vec<StructInfo> {
            vec![$(StructInfo::of::<$name>()),*]
        }
    };
}

gpu_structs! {
    /// The camera uniform the sprite, splat and solid shaders read
    /// (`struct Camera`), 112 bytes: `right` and `up` span the sprite plane.
    struct CameraUniform as "Camera" {
        /// Clip from world.
        view_proj: [[f32; 4]; 4] = "mat4x4<f32>",
        /// The camera's right vector (xyz).
        right: [f32; 4] = "vec4<f32>",
        /// The camera's up vector (xyz).
        up: [f32; 4] = "vec4<f32>",
        /// The last row of `view_proj`'s inverse: a point at depth `z`
        /// (NDC) lies `1 / (depth.z * z + depth.w)` in front of the camera
        /// (its x and y parts are 0 for every perspective camera), what
        /// soft sprites compare the scene's depth with their own by.
        depth: [f32; 4] = "vec4<f32>",
    }

    /// One emitter's entry in the globals (`struct Emitter`): where it is,
    /// where it was a step ago, and which of the step's births are its.
    struct Emitter as "Emitter" {
        /// World from emitter, at the end of the step.
        transform: [[f32; 4]; 4] = "mat4x4<f32>",
        /// World from emitter at the start of the step: births are spread
        /// between the two, and `emitter.velocity` is their difference.
        prev_transform: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Its first birth this step (an index into the step's births).
        start: u32 = "u32",
        /// Its births this step.
        count: u32 = "u32",
        /// Padding to 144 bytes.
        pad0: u32 = "u32",
        /// Padding to 144 bytes.
        pad1: u32 = "u32",
    }

    /// A movable collider's entry in the globals (`struct Collider`): where
    /// the app last placed it.
    struct Collider as "Collider" {
        /// World from the collider's own coordinates.
        world_from_local: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Its inverse.
        local_from_world: [[f32; 4]; 4] = "mat4x4<f32>",
        /// The placement's uniform scale.
        scale: f32 = "f32",
        /// Padding to 144 bytes.
        pad0: u32 = "u32",
        /// Padding to 144 bytes.
        pad1: u32 = "u32",
        /// Padding to 144 bytes.
        pad2: u32 = "u32",
    }

    /// Per-step counts (`struct Counters`), cleared before each step and
    /// read back by the CPU at the start of the step's readback.
    struct Counters as "Counters" {
        /// Slots the GPU killed (CPU heap: how many of `dead_list` are set).
        dead_count: u32 = "atomic<u32>",
        /// Births the GPU made (GPU free list).
        spawned: u32 = "atomic<u32>",
        /// Births the GPU could not make: the free list was empty.
        dropped: u32 = "atomic<u32>",
        /// Deaths the GPU counted (GPU free list).
        died: u32 = "atomic<u32>",
        /// Events recorded for the effect's `SubEmitter`s.
        events: u32 = "atomic<u32>",
        /// Events past a sub-emitter's event capacity, not recorded (none:
        /// a sub-emitter holds a record per slot of its parent, and a
        /// parent records at most one a step).
        events_dropped: u32 = "atomic<u32>",
        /// Particles whose loop over a grid cell the adapter ended early
        /// (llvmpipe ends a shader invocation's loops after 65535
        /// iterations in all): an error, never a silent loss.
        neighbors_cut: u32 = "atomic<u32>",
    }

    /// One `SubEmitter`'s events of a step (`struct EventHead`, in the
    /// `Events` buffer before the records), and the choice of the births
    /// that fit when more are asked for than slots are free. Its passes'
    /// dispatches are in `EventArgs`.
    struct EventHead as "EventHead" {
        /// Events appended this step (a parent records at most one a step,
        /// so they never pass the capacity).
        count: u32 = "atomic<u32>",
        /// Records the births read (the count `event_prepare` took).
        n: u32 = "u32",
        /// Newborns the records ask for, summed as they are appended.
        births: u32 = "atomic<u32>",
        /// The births kept: those whose key is below it, and `ties` of
        /// those whose key is equal (all: `u32::MAX` and `u32::MAX`); set
        /// by `event_select` and the picks.
        threshold: u32 = "u32",
        /// Free slots still to give at the pick being made.
        quota: u32 = "u32",
        /// The key's bits the picks so far fixed (its top 12, then 24).
        bucket: u32 = "u32",
        /// Births whose key is the threshold that are kept.
        ties: u32 = "u32",
        /// Births whose key is the threshold that took a slot so far.
        tied: u32 = "atomic<u32>",
    }

    /// The GPU free list's header (`struct FreeList`, whose `slots` array
    /// follows): `count` free slots are `slots[0..count]`.
    struct FreeListHeader as "FreeList" {
        /// Free slots on the stack (signed, as the shaders compare it; it
        /// never goes below 0: births take no more than it).
        count: i32 = "atomic<i32>",
        /// The highest slot ever handed out, plus one.
        high_water: u32 = "atomic<u32>",
        /// Padding to 16 bytes.
        pad0: u32 = "u32",
        /// Padding to 16 bytes.
        pad1: u32 = "u32",
    }
    tail "    slots: array<u32>,\n"

    /// Indirect dispatch arguments written by `prepare` (wgpu's
    /// `DispatchIndirectArgs`).
    struct DispatchArgs as "DispatchArgs" {
        /// Workgroups in x.
        x: u32 = "u32",
        /// Workgroups in y.
        y: u32 = "u32",
        /// Workgroups in z.
        z: u32 = "u32",
    }

    /// Indirect draw arguments the splat's large-sprite list counts into
    /// (wgpu's `DrawIndirectArgs`).
    struct DrawArgs as "DrawArgs" {
        /// Vertices per instance (a quad: 6).
        vertex_count: u32 = "u32",
        /// Instances, counted by the splat.
        instance_count: u32 = "atomic<u32>",
        /// Always 0.
        first_vertex: u32 = "u32",
        /// Always 0.
        first_instance: u32 = "u32",
    }

    /// The key pass's uniform (`struct SortView`): the camera's eye for
    /// distance keys and the network's size.
    struct SortView as "SortView" {
        /// The eye (xyz; w unused).
        eye: [f32; 4] = "vec4<f32>",
        /// Positions of the network this frame (a power of two).
        size: u32 = "u32",
        /// Padding to 32 bytes.
        pad0: u32 = "u32",
        /// Padding to 32 bytes.
        pad1: u32 = "u32",
        /// Padding to 32 bytes.
        pad2: u32 = "u32",
    }

    /// The splat's target (`struct SplatTarget`), set by the renderer per
    /// view.
    struct SplatTarget as "SplatTarget" {
        /// Target width in pixels.
        width: u32 = "u32",
        /// Target height in pixels.
        height: u32 = "u32",
        /// Fixed-point units per 1.0 of premultiplied colour.
        scale: f32 = "f32",
        /// Sprites up to this projected radius (pixels) are splatted.
        max_radius: f32 = "f32",
        /// Floats per row of `scene_depth` (rows are padded for the copy).
        depth_stride: u32 = "u32",
        /// 0: nothing was drawn before the sprites, every depth is 1.
        depth_test: u32 = "u32",
        /// `order: Weighted`: the view depth at which a sample's weight
        /// has fallen to its least (the renderer's: twice the camera's
        /// distance to its target).
        weight_depth: f32 = "f32",
        /// Padding to 32 bytes.
        pad1: u32 = "u32",
    }

    /// The tile compositor's grid (`struct TileGrid`), set by the renderer
    /// per view (`tiles_x`, `tiles_y`, `runs`) and per draw (`positions`,
    /// `run_len`).
    struct TileGrid as "TileGrid" {
        /// Tiles across the target.
        tiles_x: u32 = "u32",
        /// Tiles down the target.
        tiles_y: u32 = "u32",
        /// Runs of draw positions the binning passes walk, one invocation
        /// each (the histogram has `runs` counters per tile).
        runs: u32 = "u32",
        /// Draw positions per run (the last run may be shorter).
        run_len: u32 = "u32",
        /// Draw positions this draw (the sort's size, else the slot range).
        positions: u32 = "u32",
        /// Pixels a tile is wide and high (the composite form's: its
        /// workgroup is one tile).
        tile_px: u32 = "u32",
        /// Pairs the pair buffer holds: lists longer in all draw the frame
        /// by the quads.
        pair_room: u32 = "u32",
    }

    /// The tile compositor's counts of one draw (`struct TileState`),
    /// cleared before it: sprites too large to composite (any: the frame is
    /// drawn by the quads), (tile, sprite) pairs listed, the longest tile's
    /// list, and whether the pairs overflowed the pair buffer (the frame is
    /// drawn by the quads too).
    struct TileState as "TileState" {
        /// Visible sprites larger than the compositor's radius.
        large: u32 = "atomic<u32>",
        /// (tile, sprite) pairs listed.
        pairs: u32 = "u32",
        /// The longest tile list.
        longest: u32 = "u32",
        /// 1 when the pairs are more than the pair buffer holds.
        overflow: u32 = "u32",
    }

    /// One pass of the sort network (`struct SortPass` of
    /// `shaders/sort.wgsl`), bound at a dynamic offset.
    struct SortPass as "SortPass" {
        /// Global pass: its stage; local dispatch: the first pass's stage
        /// in the workgroup's coordinates.
        p: u32 = "u32",
        /// Global pass: its distance; local: the first pass's.
        k: u32 = "u32",
        /// The network's size, or the end of the positions covered.
        n: u32 = "u32",
        /// Local dispatch: the stride of a workgroup's positions.
        stride: u32 = "u32",
        /// Local dispatch: how many passes it runs.
        count: u32 = "u32",
        /// `sort_init`: the first position set to the identity.
        first: u32 = "u32",
        /// 1: larger keys first.
        descending: u32 = "u32",
        /// Padding to 32 bytes.
        pad: u32 = "u32",
    }

    /// One baked depth map as the lookup reads it (`struct DmMap` of
    /// `shaders/depthmap_lookup.wgsl`).
    struct DmMap as "DmMap" {
        /// Orthographic: T (object to map coordinates). Cube: unused.
        t: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Orthographic: direction xyz, z_scale. Cube: centre xyz, 0.
        a: [f32; 4] = "vec4<f32>",
        /// Orthographic: 0, 0, 0, resolution. Cube: half extents xyz,
        /// resolution.
        b: [f32; 4] = "vec4<f32>",
        /// The silhouette thresholds, the texel size, 0 ortho or 1 cube.
        c: [f32; 4] = "vec4<f32>",
    }

    /// A collider's shading (`struct Solid`, generated in front of
    /// `shaders/solids.wgsl`).
    struct Solid as "Solid" {
        /// rgb: the surface colour; a: ambient light.
        color: [f32; 4] = "vec4<f32>",
        /// xyz: direction towards the light (world space, unit length).
        light: [f32; 4] = "vec4<f32>",
    }

    /// One layer of a depth-map bake (`struct Bake`, generated in front of
    /// `shaders/depthmap.wgsl`).
    struct Bake as "Bake" {
        /// Object to clip space of this layer (T for orthographic maps, the
        /// face's perspective times the cube's scale for cube faces).
        clip_from_object: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Object to map coordinates P' (the cube's (P - c) / s).
        map_from_object: [[f32; 4]; 4] = "mat4x4<f32>",
        /// xyz: the projection direction (orthographic) or the centre
        /// (cube); w: 0 front layer, 1 back layer, 2 cube face.
        info: [f32; 4] = "vec4<f32>",
    }

    /// One post-processing pass's uniform (`struct Post`, generated in
    /// front of `shaders/post.wgsl`): the bloom's bright pass, downsamples
    /// and blurs, and the tone map.
    struct Post as "Post" {
        /// The size of one texel of the pass's target in UV units.
        target_texel: [f32; 2] = "vec2<f32>",
        /// The size of one texel of the pass's source in UV units.
        source_texel: [f32; 2] = "vec2<f32>",
        /// The blur's direction in source texels ((1, 0) or (0, 1)).
        direction: [f32; 2] = "vec2<f32>",
        /// The blur's standard deviation in source texels.
        sigma: f32 = "f32",
        /// Light whose brightest channel is above this blooms.
        threshold: f32 = "f32",
        /// How much of the blurred light the tone map adds back.
        strength: f32 = "f32",
        /// Where the tone curve leaves the identity (below: unchanged).
        knee: f32 = "f32",
        /// Padding to 48 bytes.
        pad0: f32 = "f32",
        /// Padding to 48 bytes.
        pad1: f32 = "f32",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::validate::Validated;

    /// A type of naga's module as WGSL writes it (`vec4<f32>`,
    /// `atomic<u32>`, `array<u32>`, a struct's name).
    fn type_text(module: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
        use naga::{ArraySize, ScalarKind, TypeInner, VectorSize};
        let scalar = |s: naga::Scalar| match (s.kind, s.width) {
            (ScalarKind::Float, 4) => "f32".to_string(),
            (ScalarKind::Uint, 4) => "u32".to_string(),
            (ScalarKind::Sint, 4) => "i32".to_string(),
            (ScalarKind::Bool, _) => "bool".to_string(),
            other => format!("{other:?}"),
        };
        let n = |v: VectorSize| v as u8;
        let t = &module.types[ty];
        match &t.inner {
            TypeInner::Scalar(s) => scalar(*s),
            TypeInner::Vector { size, scalar: s } => format!("vec{}<{}>", n(*size), scalar(*s)),
            TypeInner::Matrix {
                columns,
                rows,
                scalar: s,
            } => format!("mat{}x{}<{}>", n(*columns), n(*rows), scalar(*s)),
            TypeInner::Atomic(s) => format!("atomic<{}>", scalar(*s)),
            TypeInner::Array { base, size, .. } => match size {
                ArraySize::Constant(k) => format!("array<{}, {k}>", type_text(module, *base)),
                _ => format!("array<{}>", type_text(module, *base)),
            },
            TypeInner::Struct { .. } => t.name.clone().unwrap_or_default(),
            other => format!("{other:?}"),
        }
    }

    /// Each declaration of `info`'s struct in `v` (by name): its members'
    /// names, types and offsets and its size against the Rust struct's.
    /// Whether `v` declares it.
    fn check(info: &StructInfo, what: &str, v: &Validated) -> bool {
        let module = &v.module;
        let mut found = false;
        for (_, ty) in module.types.iter() {
            if ty.name.as_deref() != Some(info.name) {
                continue;
            }
            let naga::TypeInner::Struct { members, span } = &ty.inner else {
                panic!("{what}: `{}` is not a struct", info.name);
            };
            found = true;
            let tail = info.tail.matches(':').count();
            assert_eq!(
                members.len(),
                info.members.len() + tail,
                "{what}: `{}` has {} members in WGSL, {} in Rust (+{tail} tail)",
                info.name,
                members.len(),
                info.members.len()
            );
            for (m, r) in members.iter().zip(&info.members) {
                let name = m.name.as_deref().unwrap_or_default();
                assert_eq!(name, r.name, "{what}: a member of `{}`", info.name);
                assert_eq!(
                    m.offset, r.offset,
                    "{what}: `{}.{name}` at {} in WGSL, {} in Rust",
                    info.name, m.offset, r.offset
                );
                let wgsl = type_text(module, m.ty);
                assert_eq!(
                    wgsl.replace(' ', ""),
                    r.wgsl.replace(' ', ""),
                    "{what}: `{}.{name}` is {wgsl} in WGSL, declared {}",
                    info.name,
                    r.wgsl
                );
            }
            if tail == 0 {
                assert_eq!(*span, info.size, "{what}: the size of `{}`", info.name);
            } else {
                // The runtime-sized array starts where the header ends.
                let at = members[info.members.len()].offset;
                assert_eq!(at, info.size, "{what}: the header of `{}`", info.name);
            }
        }
        found
    }

    /// Every module snowdrift hands a device, as validated: every pass of
    /// every shipped effect, the hand-written modules, the sort's, the
    /// bake's and the lookup kernel's, and one module of every generated
    /// struct's text.
    fn corpus() -> Vec<(String, Validated)> {
        let mut out = Vec::new();
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines");
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .expect("pipelines/")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        files.sort();
        assert!(files.len() >= 5, "the shipped effects: {files:?}");
        for path in files {
            let file = crate::SourceFile::read(&path).expect("effect");
            let c = crate::compile(&file).unwrap_or_else(|d| panic!("{path:?}: {d:?}"));
            for sys in &c.compiled.systems {
                for p in &sys.passes {
                    out.push((p.desc.file.clone(), p.validated.clone()));
                }
            }
        }
        for (name, m) in [
            ("post", crate::codegen::post::module()),
            ("solids", crate::codegen::solids::module()),
            ("blit", crate::codegen::blit::module()),
        ] {
            out.push((name.into(), m.unwrap_or_else(|e| panic!("{e}")).validated));
        }
        let sort = crate::codegen::sort::module().unwrap_or_else(|d| panic!("{}", d.message));
        out.push(("sort".into(), sort.validated));
        let bake = crate::codegen::bake::bake_module().unwrap_or_else(|d| panic!("{}", d.message));
        out.push(("bake".into(), bake));
        let specs = [crate::depthmap::MapSpec::Cube {
            resolution: 16,
            format: crate::depthmap::Format::Float,
        }];
        let lookup = crate::codegen::bake::lookup_module(
            &specs,
            crate::depthmap::lookup::DEFAULT_DISTANCE,
            crate::depthmap::Normals::Alu,
        )
        .unwrap_or_else(|d| panic!("{}", d.message));
        out.push(("lookup".into(), lookup));
        // Every struct's generated text, also of the two `shaders/`
        // declares itself (held against the modules above).
        let text: String = all().iter().map(|i| i.wgsl.as_str()).collect::<String>()
            + "@compute @workgroup_size(1)\nfn main() {}\n";
        let v = crate::codegen::validate::parse_and_validate(
            &text,
            "structs.wgsl",
            naga::valid::Capabilities::default(),
        )
        .unwrap_or_else(|e| panic!("{}", e.message));
        out.push(("the generated structs".into(), v));
        out
    }

    /// Every shared struct ([`all`], made by the macro that declares them)
    /// is declared by some module snowdrift validates, and every
    /// declaration of it has the Rust layout: the same members, in order,
    /// of the same WGSL types at the same offsets, and the same size.
    #[test]
    fn every_shared_struct_has_its_rust_layout_wherever_it_is_declared() {
        let corpus = corpus();
        for info in all() {
            let seen: Vec<&str> = corpus
                .iter()
                .filter(|(what, v)| check(&info, what, v))
                .map(|(what, _)| what.as_str())
                .collect();
            assert!(!seen.is_empty(), "no module declares `{}`", info.name);
        }
    }

    /// The check fails where a layout differs: a member of another type or
    /// at another offset.
    #[test]
    fn the_layout_check_sees_a_wrong_type_and_a_wrong_offset() {
        let v = |text: &str| {
            crate::codegen::validate::parse_and_validate(
                &(text.to_string() + "@compute @workgroup_size(1)\nfn main() {}\n"),
                "t.wgsl",
                naga::valid::Capabilities::default(),
            )
            .unwrap_or_else(|e| panic!("{}", e.message))
        };
        let info = StructInfo::of::<DispatchArgs>();
        assert!(check(&info, "right", &v(&DispatchArgs::wgsl())));
        for wrong in [
            "struct DispatchArgs {\n    x: u32,\n    y: i32,\n    z: u32,\n}\n",
            "struct DispatchArgs {\n    x: u32,\n    y: vec2<u32>,\n    z: u32,\n}\n",
        ] {
            let m = v(wrong);
            let failed = std::panic::catch_unwind(|| check(&info, "wrong", &m));
            assert!(failed.is_err(), "not caught: {wrong}");
        }
    }

    /// The `Events` buffer's records start where codegen's heads end.
    #[test]
    fn the_events_records_start_after_the_heads() {
        let corpus = corpus();
        let mut seen = 0;
        for (what, v) in &corpus {
            if let Some(l) = crate::codegen::validate::struct_layout(v, "Events") {
                assert_eq!(
                    l.offset("records").map(u64::from),
                    Some(crate::codegen::wgsl::HEADS_BYTES),
                    "{what}"
                );
                seen += 1;
            }
        }
        assert!(seen > 0, "no shipped effect binds the events");
    }

    #[test]
    fn a_missing_member_has_no_offset() {
        assert_eq!(Counters::offset("dropped"), Some(8));
        assert_eq!(Counters::offset("no_such"), None);
    }
}

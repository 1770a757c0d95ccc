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

/// Declares a [`GpuStruct`]: `Name as "WgslName" { field: RustType =
/// "wgsl type", .. }`, optionally followed by `tail "..."` for WGSL lines
/// with no Rust counterpart (a trailing runtime-sized array).
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        $name:ident as $wgsl_name:literal {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty = $wgsl:literal ),* $(,)?
        }
        $(tail $tail:literal)?
    ) => {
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
    };
}

gpu_struct! {
    /// The camera uniform the sprite, splat and solid shaders read
    /// (`struct Camera`), 96 bytes: `right` and `up` span the sprite plane.
    CameraUniform as "Camera" {
        /// Clip from world.
        view_proj: [[f32; 4]; 4] = "mat4x4<f32>",
        /// The camera's right vector (xyz).
        right: [f32; 4] = "vec4<f32>",
        /// The camera's up vector (xyz).
        up: [f32; 4] = "vec4<f32>",
    }
}

gpu_struct! {
    /// One emitter's entry in the globals (`struct Emitter`): where it is
    /// and which of the step's births are its.
    Emitter as "Emitter" {
        /// World from emitter.
        transform: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Its first birth this step (an index into the step's births).
        start: u32 = "u32",
        /// Its births this step.
        count: u32 = "u32",
        /// Padding to 80 bytes.
        pad0: u32 = "u32",
        /// Padding to 80 bytes.
        pad1: u32 = "u32",
    }
}

gpu_struct! {
    /// A movable collider's entry in the globals (`struct Collider`): where
    /// the app last placed it.
    Collider as "Collider" {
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
}

gpu_struct! {
    /// Per-step counts (`struct Counters`), cleared before each step and
    /// read back by the CPU at the start of the step's readback.
    Counters as "Counters" {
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
        /// Events past a sub-emitter's event capacity, not recorded.
        events_dropped: u32 = "atomic<u32>",
    }
}

gpu_struct! {
    /// One `SubEmitter`'s events of a step (`struct EventHead`, in the
    /// `Events` buffer before the records): the append counter and the
    /// records the births read. Their dispatch is in `EventArgs`.
    EventHead as "EventHead" {
        /// Events appended this step (may pass the capacity: those past it
        /// are counted dropped, not written).
        count: u32 = "atomic<u32>",
        /// Records the births read (the count, capped).
        n: u32 = "u32",
        /// Padding to 16 bytes.
        pad0: u32 = "u32",
        /// Padding to 16 bytes.
        pad1: u32 = "u32",
    }
}

gpu_struct! {
    /// The GPU free list's header (`struct FreeList`, whose `slots` array
    /// follows): `count` free slots are `slots[0..count]`.
    FreeListHeader as "FreeList" {
        /// Free slots on the stack (signed: a pop may take it below 0, and
        /// undoes that).
        count: i32 = "atomic<i32>",
        /// The highest slot ever handed out, plus one.
        high_water: u32 = "atomic<u32>",
        /// Padding to 16 bytes.
        pad0: u32 = "u32",
        /// Padding to 16 bytes.
        pad1: u32 = "u32",
    }
    tail "    slots: array<u32>,\n"
}

gpu_struct! {
    /// Indirect dispatch arguments written by `prepare` (wgpu's
    /// `DispatchIndirectArgs`).
    DispatchArgs as "DispatchArgs" {
        /// Workgroups in x.
        x: u32 = "u32",
        /// Workgroups in y.
        y: u32 = "u32",
        /// Workgroups in z.
        z: u32 = "u32",
    }
}

gpu_struct! {
    /// Indirect draw arguments the splat's large-sprite list counts into
    /// (wgpu's `DrawIndirectArgs`).
    DrawArgs as "DrawArgs" {
        /// Vertices per instance (a quad: 6).
        vertex_count: u32 = "u32",
        /// Instances, counted by the splat.
        instance_count: u32 = "atomic<u32>",
        /// Always 0.
        first_vertex: u32 = "u32",
        /// Always 0.
        first_instance: u32 = "u32",
    }
}

gpu_struct! {
    /// The key pass's uniform (`struct SortView`): the camera's eye for
    /// distance keys and the network's size.
    SortView as "SortView" {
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
}

gpu_struct! {
    /// The splat's target (`struct SplatTarget`), set by the renderer per
    /// view.
    SplatTarget as "SplatTarget" {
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
}

gpu_struct! {
    /// The tile compositor's grid (`struct TileGrid`), set by the renderer
    /// per view (`tiles_x`, `tiles_y`, `runs`) and per draw (`positions`,
    /// `run_len`).
    TileGrid as "TileGrid" {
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
        /// Padding to 32 bytes.
        pad0: u32 = "u32",
        /// Padding to 32 bytes.
        pad1: u32 = "u32",
        /// Padding to 32 bytes.
        pad2: u32 = "u32",
    }
}

gpu_struct! {
    /// The tile compositor's counts of one draw (`struct TileState`),
    /// cleared before it: sprites too large to composite (any: the frame is
    /// drawn by the quads), (tile, sprite) pairs listed and the longest
    /// tile's list.
    TileState as "TileState" {
        /// Visible sprites larger than the compositor's radius.
        large: u32 = "atomic<u32>",
        /// (tile, sprite) pairs listed.
        pairs: u32 = "u32",
        /// The longest tile list.
        longest: u32 = "u32",
        /// Padding to 16 bytes.
        pad0: u32 = "u32",
    }
}

gpu_struct! {
    /// One pass of the sort network (`struct SortPass` of
    /// `shaders/sort.wgsl`), bound at a dynamic offset.
    SortPass as "SortPass" {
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
}

gpu_struct! {
    /// One baked depth map as the lookup reads it (`struct DmMap` of
    /// `shaders/depthmap_lookup.wgsl`).
    DmMap as "DmMap" {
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
}

gpu_struct! {
    /// A collider's shading (`struct Solid`, generated in front of
    /// `shaders/solids.wgsl`).
    Solid as "Solid" {
        /// rgb: the surface colour; a: ambient light.
        color: [f32; 4] = "vec4<f32>",
        /// xyz: direction towards the light (world space, unit length).
        light: [f32; 4] = "vec4<f32>",
    }
}

gpu_struct! {
    /// One layer of a depth-map bake (`struct Bake`, generated in front of
    /// `shaders/depthmap.wgsl`).
    Bake as "Bake" {
        /// Object to clip space of this layer (T for orthographic maps, the
        /// face's perspective times the cube's scale for cube faces).
        clip_from_object: [[f32; 4]; 4] = "mat4x4<f32>",
        /// Object to map coordinates P' (the cube's (P - c) / s).
        map_from_object: [[f32; 4]; 4] = "mat4x4<f32>",
        /// xyz: the projection direction (orthographic) or the centre
        /// (cube); w: 0 front layer, 1 back layer, 2 cube face.
        info: [f32; 4] = "vec4<f32>",
    }
}

gpu_struct! {
    /// One post-processing pass's uniform (`struct Post`, generated in
    /// front of `shaders/post.wgsl`): the bloom's bright pass, downsamples
    /// and blurs, and the tone map.
    Post as "Post" {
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
    use crate::codegen::validate::{Validated, struct_layout};

    /// `T`'s Rust layout is naga's layout of its namesake in `v`.
    fn same_layout<T: GpuStruct>(v: &Validated) {
        let Some(naga) = struct_layout(v, T::NAME) else {
            panic!("no struct {} in the module", T::NAME);
        };
        let rust: Vec<(String, u32)> = T::members()
            .iter()
            .map(|m| (m.name.to_string(), m.offset))
            .collect();
        let tail = T::tail().matches(':').count();
        assert_eq!(
            &naga.members[..naga.members.len() - tail],
            &rust[..],
            "{} members",
            T::NAME
        );
        if tail == 0 {
            assert_eq!(naga.size, T::size(), "{} size", T::NAME);
        } else {
            // The runtime-sized array starts where the header ends.
            assert_eq!(naga.members[rust.len()].1, T::size(), "{} header", T::NAME);
        }
    }

    fn validated(name: &str, source: String) -> Validated {
        crate::codegen::validate::validate(&crate::codegen::wgsl::Module {
            pass: name.into(),
            entry_point: "main".into(),
            source,
            regions: Vec::new(),
        })
        .unwrap_or_else(|d| panic!("{name}: {d:?}"))
    }

    /// Every generated struct, used in one module: what naga makes of the
    /// text [`GpuStruct::wgsl`] writes is the Rust layout.
    #[test]
    fn generated_structs_match_their_rust_layout() {
        let mut s = String::new();
        s.push_str(&CameraUniform::wgsl());
        s.push_str(&Counters::wgsl());
        s.push_str(&FreeListHeader::wgsl());
        s.push_str(&DispatchArgs::wgsl());
        s.push_str(&EventHead::wgsl());
        s.push_str(&DrawArgs::wgsl());
        s.push_str(&SortView::wgsl());
        s.push_str(&SplatTarget::wgsl());
        s.push_str(&TileGrid::wgsl());
        s.push_str(&TileState::wgsl());
        s.push_str(&Bake::wgsl());
        s.push_str(&Emitter::wgsl());
        s.push_str(&Collider::wgsl());
        s.push_str(
            "@group(0) @binding(0) var<uniform> camera: Camera;\n\
             @group(0) @binding(1) var<storage, read_write> counters: Counters;\n\
             @group(0) @binding(2) var<storage, read_write> free_list: FreeList;\n\
             @group(0) @binding(3) var<storage, read_write> args: DispatchArgs;\n\
             @group(0) @binding(4) var<storage, read_write> draw: DrawArgs;\n\
             @group(0) @binding(5) var<uniform> view: SortView;\n\
             @group(0) @binding(6) var<uniform> splat: SplatTarget;\n\
             @group(0) @binding(7) var<uniform> bake: Bake;\n\
             @group(0) @binding(8) var<uniform> emitters: array<Emitter, 2>;\n\
             @group(0) @binding(9) var<uniform> colliders: array<Collider, 2>;\n\
             @group(0) @binding(10) var<storage, read_write> heads: array<EventHead, 2>;\n\
             @group(0) @binding(11) var<uniform> grid: TileGrid;\n\
             @group(0) @binding(12) var<storage, read_write> tiles: TileState;\n\
             @compute @workgroup_size(1)\nfn main() {\n\
             atomicAdd(&counters.died, u32(camera.view_proj[0].x + view.eye.x + splat.scale + bake.info.x + emitters[1].transform[0].x + colliders[1].scale));\n\
             atomicAdd(&free_list.count, 1);\n\
             args.x = free_list.slots[0] + heads[1].n;\n\
             atomicAdd(&heads[0].count, 1u);\n\
             atomicAdd(&draw.instance_count, 1u);\n\
             atomicAdd(&tiles.large, grid.positions);\n}\n",
        );
        let v = validated("structs", s);
        same_layout::<CameraUniform>(&v);
        same_layout::<Counters>(&v);
        same_layout::<FreeListHeader>(&v);
        same_layout::<DispatchArgs>(&v);
        same_layout::<EventHead>(&v);
        same_layout::<DrawArgs>(&v);
        same_layout::<SortView>(&v);
        same_layout::<SplatTarget>(&v);
        same_layout::<TileGrid>(&v);
        same_layout::<TileState>(&v);
        same_layout::<Bake>(&v);
        same_layout::<Emitter>(&v);
        same_layout::<Collider>(&v);
    }

    #[test]
    fn sort_pass_matches_sort_wgsl() {
        let m = crate::codegen::sort::module().unwrap_or_else(|d| panic!("{}", d.message));
        same_layout::<SortPass>(&m.validated);
    }

    #[test]
    fn dm_map_matches_the_lookup() {
        let specs = [crate::depthmap::MapSpec::Cube {
            resolution: 16,
            format: crate::depthmap::Format::Float,
        }];
        let v = crate::codegen::bake::lookup_module(
            &specs,
            crate::depthmap::lookup::DEFAULT_DISTANCE,
            crate::depthmap::Normals::Alu,
        )
        .unwrap_or_else(|d| panic!("{}", d.message));
        same_layout::<DmMap>(&v);
    }

    #[test]
    fn solid_and_camera_match_solids_wgsl() {
        let source = crate::codegen::solids::source();
        let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{e}"));
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{e}"));
        let v = Validated { module, info };
        same_layout::<Solid>(&v);
        same_layout::<CameraUniform>(&v);
    }

    #[test]
    fn post_matches_post_wgsl() {
        let module = crate::codegen::post::module().unwrap_or_else(|e| panic!("{e}"));
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{e}"));
        same_layout::<Post>(&Validated { module, info });
    }

    #[test]
    fn a_missing_member_has_no_offset() {
        assert_eq!(Counters::offset("dropped"), Some(8));
        assert_eq!(Counters::offset("no_such"), None);
    }
}

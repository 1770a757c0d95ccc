//! The writer: indented text, regions naming the node behind each line, the
//! building blocks a module needs, and the module's header (the uniform and
//! allocator structs, bindings from the registry, entry-point heads).

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;

use super::super::blocks::Block;
use super::super::desc::ParticleLayout;
use super::super::registry::{self, Resource};
use super::*;
use crate::ir::{AttrRole, Attribute, Handle, System, Ty, ValueNode};

pub(crate) struct CachedValue {
    pub(crate) name: String,
    pub(crate) versions: Vec<(Handle<Attribute>, u32)>,
}

pub(crate) struct Writer<'a> {
    /// The effect's name.
    pub(crate) effect: &'a str,
    pub(crate) fx: &'a System,
    /// Where the effect's events go.
    pub(crate) events: &'a crate::ir::EventLayout,
    pub(crate) layout: &'a ParticleLayout,
    pub(crate) out: String,
    pub(crate) indent: usize,
    pub(crate) regions: Vec<Region>,
    pub(crate) blocks: BTreeSet<Block>,
    pub(crate) math: BTreeSet<Ty>,
    pub(crate) values: HashMap<Handle<ValueNode>, CachedValue>,
    pub(crate) value_count: HashMap<Handle<ValueNode>, u32>,
    pub(crate) attr_version: HashMap<Handle<Attribute>, u32>,
    pub(crate) temp: u32,
    /// Depth maps the colliders written so far looked up (the next mesh
    /// collider's first map).
    pub(crate) depth_maps_used: u32,
    /// The module binds the neighbour sums (the update's passes); elsewhere
    /// (the birth pass's Verlet start, before the grid is built this step)
    /// a sum reads as zero.
    pub(crate) neighbor_sums_bound: bool,
    /// In a later pass of sums: this particle's earlier sums are read once,
    /// before the loop over its neighbours, into `own_sumK`.
    pub(crate) own_sums_hoisted: bool,
}

impl<'a> Writer<'a> {
    pub(crate) fn new(s: SystemRef<'a>, layout: &'a ParticleLayout) -> Self {
        Writer {
            effect: s.effect,
            fx: s.fx,
            events: s.events,
            layout,
            out: String::new(),
            indent: 0,
            regions: Vec::new(),
            blocks: BTreeSet::new(),
            math: BTreeSet::new(),
            values: HashMap::new(),
            value_count: HashMap::new(),
            attr_version: HashMap::new(),
            temp: 0,
            depth_maps_used: 0,
            neighbor_sums_bound: false,
            own_sums_hoisted: false,
        }
    }

    pub(crate) fn line(&mut self, text: impl AsRef<str>) {
        for _ in 0..self.indent {
            self.out.push_str("    ");
        }
        self.out.push_str(text.as_ref());
        self.out.push('\n');
    }

    pub(crate) fn blank(&mut self) {
        self.out.push('\n');
    }

    pub(crate) fn open(&mut self, text: impl AsRef<str>) {
        self.line(text);
        self.indent += 1;
    }

    pub(crate) fn close(&mut self) {
        self.indent -= 1;
        self.line("}");
    }

    pub(crate) fn fresh(&mut self, stem: &str) -> String {
        self.temp += 1;
        format!("{stem}{}", self.temp)
    }

    pub(crate) fn use_block(&mut self, b: Block) {
        for r in b.requires() {
            self.blocks.insert(*r);
        }
        self.blocks.insert(b);
    }

    pub(crate) fn attr_name(&self, h: Handle<Attribute>) -> String {
        format!("a_{}", self.fx.attributes[h].name)
    }

    pub(crate) fn attr_role(&self, role: AttrRole) -> String {
        self.attr_name(self.fx.builtin_attr(role))
    }

    pub(crate) fn wrote(&mut self, h: Handle<Attribute>) {
        *self.attr_version.entry(h).or_insert(0) += 1;
    }

    pub(crate) fn wrote_role(&mut self, role: AttrRole) {
        if let Some(h) = self.fx.attr(role) {
            self.wrote(h);
        }
    }

    pub(crate) fn reset_values(&mut self) {
        self.values.clear();
        self.attr_version.clear();
    }

    pub(crate) fn header(&mut self, pass: &str) {
        self.line(format!(
            "// snowdrift: effect \"{}\", pass \"{pass}\". Generated; do not edit.",
            self.effect.escape_default()
        ));
        self.blank();
    }
    pub(crate) fn globals_struct(&mut self) {
        self.gpu_struct::<crate::structs::Emitter>();
        let colliders = self.fx.movable_colliders.len();
        if colliders > 0 {
            self.gpu_struct::<crate::structs::Collider>();
        }
        self.open("struct Globals {");
        for f in [
            "time: f32",
            "dt: f32",
            "dt_prev: f32",
            "step: u32",
            "seed: u32",
            "range: u32",
            "spawn_total: u32",
            "capacity: u32",
        ] {
            self.line(format!("{f},"));
        }
        self.line(format!(
            "emitters: array<Emitter, {}>,",
            self.fx.emitters.len().max(1)
        ));
        if colliders > 0 {
            self.line(format!("colliders: array<Collider, {colliders}>,"));
        }
        self.close();
        self.blank();
    }

    pub(crate) fn params_struct(&mut self) {
        if self.fx.params.is_empty() {
            return;
        }
        self.open("struct Params {");
        let lines: Vec<String> = self
            .fx
            .params
            .iter()
            .map(|(_, p)| format!("p_{}: {},", p.name, p.ty.wgsl()))
            .collect();
        for l in lines {
            self.line(l);
        }
        self.close();
        self.blank();
    }

    pub(crate) fn bindings(&mut self, list: &[Resource]) {
        for r in list {
            if *r == Resource::Params && self.fx.params.is_empty() {
                continue;
            }
            self.line(registry::declaration(*r));
        }
        self.blank();
    }

    /// The depth maps of the effect's mesh colliders and their `DmMap`s.
    pub(crate) fn depth_map_bindings(&mut self) {
        let maps = self.fx.depth_maps();
        if maps.is_empty() {
            return;
        }
        self.line(registry::declaration(Resource::DepthMapInfo));
        if self.fx.uses_normal_table() {
            self.line(registry::declaration(Resource::NormalTable));
        }
        for (n, spec) in maps.iter().enumerate() {
            let uint = spec.format() != crate::depthmap::Format::Float;
            self.line(registry::depth_map_declaration(n as u32, uint));
        }
        self.blank();
    }

    pub(crate) fn alloc_structs(&mut self, list: &[Resource]) {
        if list.contains(&Resource::Counters) {
            self.line("// Per-step counts, cleared before each step and read back by the CPU.");
            self.gpu_struct::<crate::structs::Counters>();
        }
        if list.contains(&Resource::FreeList) {
            self.line("// A stack of free slot indices; `count` of them are free.");
            self.gpu_struct::<crate::structs::FreeListHeader>();
        }
        if list.contains(&Resource::Indirect) || list.contains(&Resource::EventArgs) {
            self.gpu_struct::<crate::structs::DispatchArgs>();
        }
        if list.contains(&Resource::Events) {
            self.events_struct();
        }
    }

    /// A shared struct's declaration ([`crate::structs`]), then a blank line.
    pub(crate) fn gpu_struct<T: crate::structs::GpuStruct>(&mut self) {
        for l in T::wgsl().lines() {
            self.line(l);
        }
        self.blank();
    }

    /// The entry point's head: the invocation's linear index as `var`, and
    /// an early return past `guard`.
    pub(crate) fn entry_point(&mut self, name: &str, var: &str, guard: &str) {
        self.line(format!("const WORKGROUP: u32 = {WORKGROUP}u;"));
        self.blank();
        self.line(format!("@compute @workgroup_size({WORKGROUP})"));
        self.open(format!(
            "fn {name}(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {{"
        ));
        // Two dimensions, so a dispatch can pass the 65535-workgroup limit.
        self.line(format!("let {var} = gid.x + gid.y * groups.x * WORKGROUP;"));
        self.line(format!("if ({var} >= {guard}) {{"));
        self.line("    return;");
        self.line("}");
    }

    /// Loads `p` and leaves early for a dead slot.
    pub(crate) fn skip_dead(&mut self) {
        let lane = self.lifetime_lane();
        self.line("let p = src[slot];");
        self.line("// A dead slot stays dead in the buffer this step writes.");
        self.open(format!("if (!(p.{lane} > 0.0)) {{"));
        self.line(format!("dst[slot].{lane} = 0.0;"));
        self.line("return;");
        self.close();
    }

    pub(crate) fn finish(mut self, pass: &str, entry: &str) -> Module {
        self.blank();
        if !self.math.is_empty() {
            self.blocks.insert(Block::Math);
        }
        let blocks: Vec<Block> = self.blocks.iter().copied().collect();
        for b in blocks {
            let _ = writeln!(self.out, "// ---- shaders/{} ----", b.file());
            self.out.push_str(b.source());
            self.out.push('\n');
        }
        Module {
            pass: pass.into(),
            entry_point: entry.into(),
            source: self.out,
            regions: self.regions,
        }
    }
}

//! The GPU free list's bookkeeping after births: the step's births taken
//! off the free count, and the indirect dispatch of the per-slot passes.

use super::super::*;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::Resource;

/// After the birth pass: takes the births that found a slot (the first
/// `free` of `globals.spawn_total`, see `shaders/free_list_birth.wgsl`) off
/// the free count, and covers slots up to the highest ever used.
pub fn prepare_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let mut w = Writer::new(s, layout);
    let binds = [Resource::Globals, Resource::FreeList, Resource::Indirect];
    w.header("prepare");
    w.globals_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.line(format!("const WORKGROUP: u32 = {WORKGROUP}u;"));
    w.blank();
    w.line("@compute @workgroup_size(1)");
    w.open("fn prepare() {");
    w.line("let free = max(atomicLoad(&free_list.count), 0);");
    w.line("let born = min(globals.spawn_total, u32(free));");
    w.line("atomicSub(&free_list.count, i32(born));");
    w.line("let n = atomicLoad(&free_list.high_water);");
    w.line("let groups = (n + WORKGROUP - 1u) / WORKGROUP;");
    w.line("let x = min(groups, 65535u);");
    w.line("indirect.x = x;");
    w.line("indirect.y = select(1u, (groups + 65534u) / 65535u, groups > 65535u);");
    w.line("indirect.z = 1u;");
    w.close();
    w.finish("prepare", "prepare")
}

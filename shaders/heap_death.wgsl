// CPU heap allocator, death side: deaths the GPU decides are appended to
// `dead_list`; the CPU reads it back a few steps later and frees the slots.

// Records a death for the CPU. The list has a place for every slot, so it
// is never full; were it short, the death would wait a step (false: the
// particle lives on) rather than leak its slot.
fn report_death(slot: u32) -> bool {
    let i = atomicAdd(&counters.dead_count, 1u);
    if (i >= arrayLength(&dead_list)) {
        return false;
    }
    dead_list[i] = slot;
    return true;
}

// CPU heap allocator, death side: deaths the GPU decides are appended to
// `dead_list`; the CPU reads it back a few steps later and frees the slots.

// Records a death for the CPU. When the list is full the death waits a step
// (returns false, the particle lives on) rather than leaking its slot.
fn report_death(slot: u32) -> bool {
    let i = atomicAdd(&counters.dead_count, 1u);
    if (i >= arrayLength(&dead_list)) {
        return false;
    }
    dead_list[i] = slot;
    return true;
}

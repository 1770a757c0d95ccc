// GPU free list, birth side: pop a free slot off the stack. Births pop and
// deaths push in different passes, so the stack is never both at once.

const NO_SLOT: u32 = 0xffffffffu;

fn acquire_slot(index: u32) -> u32 {
    let top = atomicSub(&free_list.count, 1);
    if (top <= 0) {
        // Nothing free: undo, and count the particle as dropped.
        atomicAdd(&free_list.count, 1);
        atomicAdd(&counters.dropped, 1u);
        return NO_SLOT;
    }
    let slot = free_list.slots[top - 1];
    atomicMax(&free_list.high_water, slot + 1u);
    atomicAdd(&counters.spawned, 1u);
    return slot;
}

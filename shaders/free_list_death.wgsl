// GPU free list, death side: push the slot back on the stack at once.

fn report_death(slot: u32) -> bool {
    let i = atomicAdd(&free_list.count, 1);
    free_list.slots[i] = slot;
    atomicAdd(&counters.died, 1u);
    return true;
}

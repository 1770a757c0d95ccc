// GPU free list, birth side: births take free slots off the stack. Births
// pop and deaths push in different passes, so the stack is never both at
// once, and which births are kept never depends on the order the GPU's
// threads run in.

const NO_SLOT: u32 = 0xffffffffu;

// An emitter's birth `index` (the CPU numbers the step's births): the
// first `free` births take the top `free` slots, one each, the rest are
// dropped. Nothing changes the count during the birth pass; `prepare` takes
// the births off it afterwards.
fn acquire_slot(index: u32) -> u32 {
    let free = u32(max(atomicLoad(&free_list.count), 0));
    if (index >= free) {
        atomicAdd(&counters.dropped, 1u);
        return NO_SLOT;
    }
    let slot = free_list.slots[free - 1u - index];
    atomicMax(&free_list.high_water, slot + 1u);
    atomicAdd(&counters.spawned, 1u);
    return slot;
}

// A birth from events that `event_select` kept (they are at most the free
// slots): pops a slot.
fn pop_slot() -> u32 {
    let top = atomicSub(&free_list.count, 1);
    let slot = free_list.slots[u32(top - 1)];
    atomicMax(&free_list.high_water, slot + 1u);
    atomicAdd(&counters.spawned, 1u);
    return slot;
}

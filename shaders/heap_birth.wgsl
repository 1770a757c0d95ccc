// CPU heap allocator, birth side: the CPU chose this step's slots (lowest
// free first) and uploaded them to `spawn_slots`, one per newborn.

const NO_SLOT: u32 = 0xffffffffu;

fn acquire_slot(index: u32) -> u32 {
    return spawn_slots[index];
}

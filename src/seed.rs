//! Seeds. Every seed a user gives is any `u64`; what needs a narrower or an
//! independent seed derives one here by hashing, never by arithmetic that can
//! overflow or collide (a run's episode k must not share SUMO's seed with
//! another run's episode j).

/// SUMO's `--seed` is a C `int`: seeds go into it as 0..=i32::MAX.
pub const SUMO_SEED_MAX: u32 = i32::MAX as u32;

/// splitmix64's finaliser: a bijection on u64 that mixes every input bit into
/// every output bit.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of stream `stream` (an episode, a worker, a network) of a run seeded `seed`.
pub fn derive(seed: u64, stream: u64) -> u64 {
    mix(mix(seed).wrapping_add(stream.wrapping_mul(0x9e37_79b9_7f4a_7c15)))
}

/// The seed SUMO gets for a simulation seeded `seed`, in SUMO's range.
pub fn sumo(seed: u64) -> u32 {
    (mix(seed) % (SUMO_SEED_MAX as u64 + 1)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_u64_gives_a_seed_sumo_accepts() {
        for s in [0, 1, 2_147_483, 2_147_484, i32::MAX as u64, u32::MAX as u64, u64::MAX - 1, u64::MAX] {
            assert!(sumo(s) <= SUMO_SEED_MAX);
            assert!(sumo(derive(s, u64::MAX)) <= SUMO_SEED_MAX);
        }
    }

    #[test]
    fn derived_seeds_are_distinct_across_runs_and_episodes() {
        let mut seen = std::collections::HashSet::new();
        for run in 0..50u64 {
            for episode in 0..200u64 {
                assert!(seen.insert(derive(run, episode)), "run {run} episode {episode} repeats a seed");
            }
        }
        // the old scheme collided: run 1's episode 1000 was run 2's episode 0
        assert_ne!(derive(1, 1000), derive(2, 0));
        assert_eq!(derive(7, 3), derive(7, 3));
    }
}

//! The neighbour lists of a pair pass, kept for a later pass over the same pairs.
//!
//! The force loop already decides, for every particle it sums, which candidates are
//! neighbours (r_ij < max(support_i, support_j)). A pass that needs only that relation at the
//! same positions and smoothing lengths (the timestep limiter's exchange of levels, run before
//! the next drift) can read the lists instead of walking the tree and testing the candidates
//! again.
//!
//! Layout: one buffer per worker thread, each a sequence of records
//! `[i, count, j_1, ..., j_count]` (slot numbers as u32). The order of the records depends on
//! the thread schedule; a reader must only use them in order-independent ways (maxima,
//! counts). A record lists i's neighbours among the real particles (no mirror images), i
//! itself excluded, coincident particles included.

use std::sync::Mutex;

/// Neighbour lists recorded by `pair_loop` (see the module doc), stamped with the particle
/// layout they refer to.
#[derive(Debug, Default)]
pub struct NeighbourLists {
    buffers: Vec<Mutex<Vec<u32>>>,
    /// The layout the slot numbers refer to (whatever the caller uses to tell layouts apart:
    /// the driver passes its tree-build count and the particle number); `None` when nothing
    /// valid is recorded.
    stamp: Option<(u64, usize)>,
}

impl NeighbourLists {
    /// Empties the lists for a new recording at layout `stamp`, with one buffer per thread of
    /// the current pool.
    pub(crate) fn start(&mut self, stamp: (u64, usize)) {
        let threads = rayon::current_num_threads().max(1);
        self.buffers.resize_with(threads, Default::default);
        for b in &mut self.buffers {
            b.get_mut().unwrap_or_else(|e| e.into_inner()).clear();
        }
        self.stamp = Some(stamp);
    }

    /// Forgets what was recorded.
    pub fn invalidate(&mut self) {
        self.stamp = None;
    }

    /// The buffer of the calling worker thread, locked (each thread only ever locks its own,
    /// so the lock is never contended). The holder must not wait on other rayon work while it
    /// holds the guard: a job stolen meanwhile on the same thread would lock it again.
    pub(crate) fn buffer(&self) -> std::sync::MutexGuard<'_, Vec<u32>> {
        let t = rayon::current_thread_index().unwrap_or(0) % self.buffers.len();
        self.buffers[t].lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Calls `f(i, neighbours of i)` for every recorded particle, in no particular order; or
    /// returns false (and calls nothing) when the lists were not recorded at layout `stamp`.
    pub fn for_each(&mut self, stamp: (u64, usize), mut f: impl FnMut(usize, &[u32])) -> bool {
        if self.stamp != Some(stamp) {
            return false;
        }
        for b in &mut self.buffers {
            let b = b.get_mut().unwrap_or_else(|e| e.into_inner());
            let mut k = 0;
            while k < b.len() {
                let (i, count) = (b[k] as usize, b[k + 1] as usize);
                f(i, &b[k + 2..k + 2 + count]);
                k += 2 + count;
            }
        }
        true
    }
}

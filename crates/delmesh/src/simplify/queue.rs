//! The simplification queue: an indexed binary min-heap (PMP's decimation heap) with one entry
//! per vertex, re-keyed in place. A lazy-deletion heap (libigl's timestamps) was used first; a
//! removal re-keys about seven vertices, so six stale entries were popped and skipped for every
//! live one, a tenth of a run's time on a 1M-face mesh. Re-checking legality after each pop is
//! the caller's job.

use super::cost::Priority;
use std::cmp::Ordering;

/// Sentinel position: not in the heap.
const ABSENT: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
struct Entry {
    priority: Priority,
    vertex: u32,
}

impl Entry {
    /// The order: priority, ties to the smaller vertex id (deterministic runs).
    #[inline]
    fn less(&self, other: &Self) -> bool {
        self.priority
            .cmp_key(&other.priority)
            .then_with(|| self.vertex.cmp(&other.vertex))
            == Ordering::Less
    }
}

/// A min-heap of vertices keyed by [`Priority`], at most one entry per vertex.
#[derive(Clone, Debug, Default)]
pub struct VertexQueue {
    heap: Vec<Entry>,
    /// The heap position of each vertex, or `ABSENT`.
    pos: Vec<u32>,
}

impl VertexQueue {
    /// An empty queue for vertex ids below `capacity` (it grows as needed).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            heap: Vec::with_capacity(capacity),
            pos: vec![ABSENT; capacity],
        }
    }

    #[inline]
    fn place(&mut self, i: usize, e: Entry) {
        self.pos[e.vertex as usize] = i as u32;
        self.heap[i] = e;
    }

    fn sift_up(&mut self, mut i: usize) {
        let e = self.heap[i];
        while i > 0 {
            let parent = (i - 1) / 2;
            let p = self.heap[parent];
            if !e.less(&p) {
                break;
            }
            self.place(i, p);
            i = parent;
        }
        self.place(i, e);
    }

    fn sift_down(&mut self, mut i: usize) {
        let e = self.heap[i];
        let n = self.heap.len();
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && self.heap[r].less(&self.heap[l]) {
                r
            } else {
                l
            };
            if !self.heap[c].less(&e) {
                break;
            }
            let child = self.heap[c];
            self.place(i, child);
            i = c;
        }
        self.place(i, e);
    }

    /// Inserts `v` with `priority`, or re-keys it when it is queued already.
    pub fn push(&mut self, v: u32, priority: Priority) {
        let vi = v as usize;
        if vi >= self.pos.len() {
            self.pos.resize(vi + 1, ABSENT);
        }
        let e = Entry {
            priority,
            vertex: v,
        };
        match self.pos[vi] {
            ABSENT => {
                self.heap.push(e);
                let i = self.heap.len() - 1;
                self.sift_up(i);
            }
            i => {
                let i = i as usize;
                let up = e.less(&self.heap[i]);
                self.heap[i] = e;
                if up {
                    self.sift_up(i);
                } else {
                    self.sift_down(i);
                }
            }
        }
    }

    /// Takes `v` out of the queue (the vertex was removed or refused); no-op when absent.
    pub fn remove(&mut self, v: u32) {
        let Some(&i) = self.pos.get(v as usize) else {
            return;
        };
        if i == ABSENT {
            return;
        }
        self.take(i as usize);
    }

    /// Removes the entry at heap position `i` and returns it.
    fn take(&mut self, i: usize) -> Entry {
        let e = self.heap[i];
        self.pos[e.vertex as usize] = ABSENT;
        let last = self.heap.len() - 1;
        if i != last {
            let moved = self.heap[last];
            self.heap.pop();
            self.place(i, moved);
            if i > 0 && moved.less(&self.heap[(i - 1) / 2]) {
                self.sift_up(i);
            } else {
                self.sift_down(i);
            }
        } else {
            self.heap.pop();
        }
        e
    }

    /// Pops the vertex with the smallest priority; it is no longer in the queue.
    pub fn pop(&mut self) -> Option<(u32, Priority)> {
        if self.heap.is_empty() {
            return None;
        }
        let e = self.take(0);
        Some((e.vertex, e.priority))
    }

    /// Whether `v` is queued.
    pub fn contains(&self, v: u32) -> bool {
        self.pos.get(v as usize).is_some_and(|&i| i != ABSENT)
    }

    /// Vertices queued.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether no vertex is queued.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(nld: u32, volume: f64) -> Priority {
        Priority {
            nld,
            volume,
            height: 1.0,
        }
    }

    #[test]
    fn pops_in_priority_order_after_rekeys_and_removals() {
        let mut q = VertexQueue::with_capacity(4);
        q.push(0, p(0, 3.0));
        q.push(1, p(0, 1.0));
        q.push(2, p(1, 0.5));
        q.push(3, p(0, 2.0));
        q.push(1, p(0, 5.0)); // re-keyed in place
        q.remove(3);
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|(v, _)| v)).collect();
        assert_eq!(order, vec![2, 0, 1]);
        assert!(q.pop().is_none());
        assert!(q.is_empty());
    }

    #[test]
    fn a_popped_vertex_is_gone_until_pushed_again() {
        let mut q = VertexQueue::default();
        q.push(7, p(0, 1.0));
        assert_eq!(q.pop().map(|(v, _)| v), Some(7));
        assert!(q.pop().is_none());
        q.push(7, p(0, 2.0));
        assert_eq!(q.pop().map(|(v, x)| (v, x.volume)), Some((7, 2.0)));
    }

    #[test]
    fn rekeying_keeps_one_entry_and_the_order() {
        let mut q = VertexQueue::with_capacity(10);
        for round in 0..2000u32 {
            for v in 0..10u32 {
                q.push(v, p(0, f64::from((v * 7 + round) % 10)));
            }
        }
        assert_eq!(q.len(), 10, "one entry per vertex");
        q.remove(3);
        q.remove(3);
        assert!(!q.contains(3));
        assert_eq!(q.len(), 9);
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|(v, _)| v)).collect();
        // Last round 1999: key (7 v + 1999) % 10 = (7 v + 9) % 10.
        let mut want: Vec<u32> = (0..10).filter(|&v| v != 3).collect();
        want.sort_by_key(|&v| (7 * v + 9) % 10);
        assert_eq!(order, want);
        assert!(q.is_empty());
    }
}

#[cfg(test)]
mod heap_property {
    use super::*;

    #[test]
    fn random_pushes_rekeys_and_removals_pop_sorted() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut r = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut q = VertexQueue::default();
        let mut model = std::collections::BTreeMap::new();
        for _ in 0..20_000 {
            let v = (r() % 300) as u32;
            if r() % 4 == 0 {
                q.remove(v);
                model.remove(&v);
            } else {
                let vol = (r() % 1000) as f64;
                q.push(
                    v,
                    Priority {
                        nld: 0,
                        volume: vol,
                        height: 1.0,
                    },
                );
                model.insert(v, vol);
            }
        }
        let mut want: Vec<(u64, u32)> = model.iter().map(|(&v, &c)| (c as u64, v)).collect();
        want.sort();
        let got: Vec<(u64, u32)> =
            std::iter::from_fn(|| q.pop().map(|(v, p)| (p.volume as u64, v))).collect();
        assert_eq!(got, want);
    }
}

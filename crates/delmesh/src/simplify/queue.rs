//! The simplification queue: an indexed min-heap (PMP's decimation heap, here 4-ary with packed
//! integer keys) with one entry per vertex, re-keyed in place. A lazy-deletion heap (libigl's timestamps) was used first; a
//! removal re-keys about seven vertices, so six stale entries were popped and skipped for every
//! live one, a tenth of a run's time on a 1M-face mesh. Re-checking legality after each pop is
//! the caller's job.

use super::cost::Priority;

/// Sentinel position: not in the heap.
const ABSENT: u32 = u32::MAX;

/// The children of a heap node: a 4-ary heap is half as deep as a binary one, and a node's
/// four children (16 bytes each) share one cache line.
const ARITY: usize = 4;

/// A heap entry: the whole order packed into one `u128`, compared as an integer. From the high
/// bits: the key's `f64::total_cmp` order as an unsigned integer, a deferral bit (a deferred
/// entry after every plain entry of the same key, [`VertexQueue::push_deferred`]), the NLD
/// count inverted in 31 bits (more NLD edges first; a star has far fewer than `2^31` edges),
/// the vertex id (ties to the smaller id: deterministic runs). Between plain entries this is
/// the order of [`Priority::cmp_key`] then the vertex, exactly.
type Entry = u128;

#[inline]
fn entry(key: f64, nld: u32, deferred: bool, vertex: u32) -> Entry {
    let bits = key.to_bits();
    // total_cmp's map to a signed integer, then shifted to unsigned order.
    let signed = (bits as i64) ^ ((((bits as i64) >> 63) as u64) >> 1) as i64;
    let ordered = (signed as u64) ^ (1 << 63);
    let tier = u32::from(deferred) << 31;
    (u128::from(ordered) << 64)
        | (u128::from(tier | (!nld & 0x7FFF_FFFF)) << 32)
        | u128::from(vertex)
}

#[inline]
fn vertex_of(e: Entry) -> u32 {
    e as u32
}

/// A min-heap of vertices keyed by [`Priority`], at most one entry per vertex.
#[derive(Clone, Debug, Default)]
pub struct VertexQueue {
    heap: Vec<Entry>,
    /// The heap position of each vertex, or `ABSENT`.
    pos: Vec<u32>,
    /// The priority of each queued vertex (what `pop` returns).
    priority: Vec<Priority>,
}

impl VertexQueue {
    /// An empty queue for vertex ids below `capacity` (it grows as needed).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            heap: Vec::with_capacity(capacity),
            pos: vec![ABSENT; capacity],
            priority: vec![NO_PRIORITY; capacity],
        }
    }

    #[inline]
    fn place(&mut self, i: usize, e: Entry) {
        self.pos[vertex_of(e) as usize] = i as u32;
        self.heap[i] = e;
    }

    fn sift_up(&mut self, mut i: usize) {
        let e = self.heap[i];
        while i > 0 {
            let parent = (i - 1) / ARITY;
            let p = self.heap[parent];
            if e >= p {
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
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let last = (first + ARITY).min(n);
            let mut c = first;
            for k in first + 1..last {
                if self.heap[k] < self.heap[c] {
                    c = k;
                }
            }
            let child = self.heap[c];
            if child >= e {
                break;
            }
            self.place(i, child);
            i = c;
        }
        self.place(i, e);
    }

    /// Inserts `v` with `priority`, or re-keys it when it is queued already.
    pub fn push(&mut self, v: u32, priority: Priority) {
        self.push_entry(v, priority, entry(priority.key(), priority.nld, false, v));
    }

    /// Inserts (or re-keys) `v` *deferred*: ordered as if its key were `key` (the caller's
    /// penalised key, instead of [`Priority::key`]), and after every plain entry of that same
    /// key (so a deferred key of 0 still comes after the plain zeros). [`VertexQueue::pop`]
    /// returns `priority` itself. The simplifier defers a removal that breaks the soft quality
    /// floor this way.
    pub fn push_deferred(&mut self, v: u32, priority: Priority, key: f64) {
        self.push_entry(v, priority, entry(key, priority.nld, true, v));
    }

    fn push_entry(&mut self, v: u32, priority: Priority, e: Entry) {
        let vi = v as usize;
        if vi >= self.pos.len() {
            self.pos.resize(vi + 1, ABSENT);
            self.priority.resize(vi + 1, NO_PRIORITY);
        }
        self.priority[vi] = priority;
        match self.pos[vi] {
            ABSENT => {
                self.heap.push(e);
                let i = self.heap.len() - 1;
                self.sift_up(i);
            }
            i => {
                let i = i as usize;
                let up = e < self.heap[i];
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
        self.pos[vertex_of(e) as usize] = ABSENT;
        let last = self.heap.len() - 1;
        if i != last {
            let moved = self.heap[last];
            self.heap.pop();
            self.place(i, moved);
            if i > 0 && moved < self.heap[(i - 1) / ARITY] {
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
        let v = vertex_of(self.take(0));
        Some((v, self.priority[v as usize]))
    }

    /// The priority `v` is queued with, `None` when it is not queued.
    pub fn priority_of(&self, v: u32) -> Option<Priority> {
        if self.contains(v) {
            self.priority.get(v as usize).copied()
        } else {
            None
        }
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

/// Filler of the priority slots of vertices never queued.
const NO_PRIORITY: Priority = Priority {
    nld: 0,
    volume: f64::INFINITY,
    height: 0.0,
};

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
        let mut r = crate::test_rng::bits(0x9e37_79b9_7f4a_7c15);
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

    #[test]
    fn packed_entries_order_as_cmp_key_then_vertex() {
        let keys = [
            f64::NEG_INFINITY,
            -2.0,
            -0.0,
            0.0,
            1e-300,
            0.5,
            3.0,
            f64::INFINITY,
        ];
        let mut all = Vec::new();
        for &k in &keys {
            for nld in [0u32, 1, 7] {
                for v in [0u32, 5] {
                    all.push((
                        Priority {
                            nld,
                            volume: k,
                            height: 1.0,
                        },
                        v,
                    ));
                }
            }
        }
        for (pa, va) in &all {
            for (pb, vb) in &all {
                let want = pa.cmp_key(pb).then_with(|| va.cmp(vb));
                let (ea, eb) = (
                    entry(pa.key(), pa.nld, false, *va),
                    entry(pb.key(), pb.nld, false, *vb),
                );
                assert_eq!(ea.cmp(&eb), want, "{pa:?} {pb:?}");
            }
        }
    }

    #[test]
    fn a_deferred_entry_orders_at_its_penalised_key_after_plain_ties() {
        let mut q = VertexQueue::with_capacity(8);
        let p = |volume: f64| Priority {
            nld: 0,
            volume,
            height: 1.0,
        };
        q.push_deferred(0, p(0.0), 0.0); // key 0 deferred: after the plain zeros
        q.push(1, p(0.0));
        q.push_deferred(2, Priority { nld: 5, ..p(1.0) }, 100.0); // ordered at 100
        q.push(3, p(50.0));
        q.push(4, p(150.0));
        q.push(5, p(0.0));
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|(v, _)| v)).collect();
        assert_eq!(order, vec![1, 5, 0, 3, 2, 4]);
        // Re-keying plainly takes the deferral back, and pop returns the plain priority.
        q.push_deferred(6, p(1.0), 100.0);
        q.push(7, p(50.0));
        q.push(6, p(1.0));
        assert_eq!(q.pop().map(|(v, x)| (v, x.volume)), Some((6, 1.0)));
        assert_eq!(q.pop().map(|(v, _)| v), Some(7));
    }
}

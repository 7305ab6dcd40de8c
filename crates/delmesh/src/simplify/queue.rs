//! The simplification queue: a binary min-heap with lazy deletion (libigl's and PMP's
//! timestamped queue). Each vertex has a generation; pushing a vertex bumps it, so its older
//! entries become stale and are skipped when popped. Re-checking legality after each pop is the
//! caller's job.

use super::cost::Priority;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Clone, Copy, Debug)]
struct Entry {
    priority: Priority,
    vertex: u32,
    generation: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Reversed, so that `BinaryHeap` (a max-heap) pops the smallest priority; ties go to the
    /// smaller vertex id, which makes runs deterministic.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .priority
            .cmp_key(&self.priority)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

/// A min-heap of vertices keyed by [`Priority`], with lazy deletion by generation.
#[derive(Clone, Debug, Default)]
pub struct VertexQueue {
    heap: BinaryHeap<Entry>,
    generation: Vec<u32>,
    /// Whether each vertex has a live entry, and how many do.
    queued: Vec<bool>,
    live: usize,
}

impl VertexQueue {
    /// An empty queue for vertex ids below `capacity` (it grows as needed).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            heap: BinaryHeap::with_capacity(capacity),
            generation: vec![0; capacity],
            queued: vec![false; capacity],
            live: 0,
        }
    }

    fn bump(&mut self, v: u32) -> u32 {
        let i = v as usize;
        if i >= self.generation.len() {
            self.generation.resize(i + 1, 0);
            self.queued.resize(i + 1, false);
        }
        self.generation[i] = self.generation[i].wrapping_add(1);
        self.generation[i]
    }

    /// Pushes `v` with `priority`, making every earlier entry of `v` stale.
    pub fn push(&mut self, v: u32, priority: Priority) {
        let generation = self.bump(v);
        self.set_queued(v, true);
        self.heap.push(Entry {
            priority,
            vertex: v,
            generation,
        });
        // Drop the stale entries once they outnumber the live ones 3 to 1: pops stay
        // O(log live), and the heap's memory bounded by a multiple of the vertex count.
        if self.heap.len() > 4 * self.live + 1024 {
            let generation = &self.generation;
            self.heap
                .retain(|e| generation.get(e.vertex as usize) == Some(&e.generation));
        }
    }

    fn set_queued(&mut self, v: u32, on: bool) {
        let q = &mut self.queued[v as usize];
        if *q != on {
            *q = on;
            if on {
                self.live += 1;
            } else {
                self.live -= 1;
            }
        }
    }

    /// Makes every entry of `v` stale (the vertex was removed or refused).
    pub fn remove(&mut self, v: u32) {
        self.bump(v);
        self.set_queued(v, false);
    }

    /// Pops the live entry with the smallest priority, skipping stale ones. The popped vertex
    /// is no longer in the queue.
    pub fn pop(&mut self) -> Option<(u32, Priority)> {
        while let Some(e) = self.heap.pop() {
            if self.generation.get(e.vertex as usize) == Some(&e.generation) {
                self.bump(e.vertex);
                self.set_queued(e.vertex, false);
                return Some((e.vertex, e.priority));
            }
        }
        None
    }

    /// Vertices with a live entry.
    pub fn live(&self) -> usize {
        self.live
    }

    /// Entries held, stale ones included.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether no entry (live or stale) is held.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(nld: u32, volume: f64) -> Priority {
        Priority { nld, volume }
    }

    #[test]
    fn pops_in_priority_order_and_skips_stale_entries() {
        let mut q = VertexQueue::with_capacity(4);
        q.push(0, p(0, 3.0));
        q.push(1, p(0, 1.0));
        q.push(2, p(1, 0.5));
        q.push(3, p(0, 2.0));
        q.push(1, p(0, 5.0)); // re-keyed: the 1.0 entry is stale now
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
    fn stale_entries_are_dropped_and_the_order_kept() {
        let mut q = VertexQueue::with_capacity(10);
        for round in 0..2000u32 {
            for v in 0..10u32 {
                q.push(v, p(0, f64::from((v * 7 + round) % 10)));
            }
        }
        assert_eq!(q.live(), 10);
        assert!(q.len() <= 4 * 10 + 1024 + 1, "{} entries", q.len());
        q.remove(3);
        assert_eq!(q.live(), 9);
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|(v, _)| v)).collect();
        // Last round 1999: key (7 v + 1999) % 10 = (7 v + 9) % 10.
        let mut want: Vec<u32> = (0..10).filter(|&v| v != 3).collect();
        want.sort_by_key(|&v| (7 * v + 9) % 10);
        assert_eq!(order, want);
        assert_eq!(q.live(), 0);
    }
}

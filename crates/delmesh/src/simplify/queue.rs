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
}

impl VertexQueue {
    /// An empty queue for vertex ids below `capacity` (it grows as needed).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            heap: BinaryHeap::with_capacity(capacity),
            generation: vec![0; capacity],
        }
    }

    fn bump(&mut self, v: u32) -> u32 {
        let i = v as usize;
        if i >= self.generation.len() {
            self.generation.resize(i + 1, 0);
        }
        self.generation[i] = self.generation[i].wrapping_add(1);
        self.generation[i]
    }

    /// Pushes `v` with `priority`, making every earlier entry of `v` stale.
    pub fn push(&mut self, v: u32, priority: Priority) {
        let generation = self.bump(v);
        self.heap.push(Entry {
            priority,
            vertex: v,
            generation,
        });
    }

    /// Makes every entry of `v` stale (the vertex was removed or refused).
    pub fn remove(&mut self, v: u32) {
        self.bump(v);
    }

    /// Pops the live entry with the smallest priority, skipping stale ones. The popped vertex
    /// is no longer in the queue.
    pub fn pop(&mut self) -> Option<(u32, Priority)> {
        while let Some(e) = self.heap.pop() {
            if self.generation.get(e.vertex as usize) == Some(&e.generation) {
                self.bump(e.vertex);
                return Some((e.vertex, e.priority));
            }
        }
        None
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
}

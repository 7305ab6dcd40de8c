//! The lazy-deletion priority queue of Algorithm 1 (paper section 3.2): NLD edges keyed on
//! their opposite-angle sum, largest first.
//!
//! Each edge slot carries a generation counter; pushing an edge bumps it, so every older entry
//! of that edge becomes stale and is dropped when it surfaces (libigl's timestamps). Nothing is
//! ever removed from the middle of the heap.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Clone, Copy, Debug)]
struct Entry {
    key: f64,
    edge: u32,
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
    fn cmp(&self, other: &Self) -> Ordering {
        // Largest sum first; ties broken by the smaller edge id, so runs are deterministic.
        self.key
            .total_cmp(&other.key)
            .then_with(|| other.edge.cmp(&self.edge))
    }
}

/// A max-queue of edge slots with lazy deletion.
#[derive(Debug, Default)]
pub struct EdgeQueue {
    heap: BinaryHeap<Entry>,
    generation: Vec<u32>,
}

impl EdgeQueue {
    /// An empty queue with room for `edges` edge slots.
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn with_capacity(edges: usize) -> Self {
        Self {
            heap: BinaryHeap::with_capacity(edges / 8 + 16),
            generation: vec![0; edges],
        }
    }

    /// A queue holding `entries` (edge, key), each edge at most once: heapified in O(n).
    pub fn from_entries(edges: usize, entries: Vec<(u32, f64)>) -> Self {
        let mut generation = vec![0; edges];
        let mut heap = Vec::with_capacity(entries.len());
        for (edge, key) in entries {
            let e = edge as usize;
            if e >= generation.len() {
                generation.resize(e + 1, 0);
            }
            generation[e] += 1;
            heap.push(Entry {
                key,
                edge,
                generation: generation[e],
            });
        }
        Self {
            heap: BinaryHeap::from(heap),
            generation,
        }
    }

    /// Pushes `edge` with `key`, superseding every earlier entry of it.
    pub fn push(&mut self, edge: u32, key: f64) {
        let generation = self.bump(edge);
        self.heap.push(Entry {
            key,
            edge,
            generation,
        });
    }

    /// Makes every queued entry of `edge` stale (the edge was removed or changed).
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn invalidate(&mut self, edge: u32) {
        self.bump(edge);
    }

    fn bump(&mut self, edge: u32) -> u32 {
        let e = edge as usize;
        if e >= self.generation.len() {
            self.generation
                .resize((e + 1).max(2 * self.generation.len()), 0);
        }
        self.generation[e] = self.generation[e].wrapping_add(1);
        self.generation[e]
    }

    /// Pops the live entry with the largest key, skipping stale ones.
    pub fn pop(&mut self) -> Option<(u32, f64)> {
        while let Some(entry) = self.heap.pop() {
            if self.generation.get(entry.edge as usize) == Some(&entry.generation) {
                // Consumed: a later push of the same edge is a fresh entry.
                self.bump(entry.edge);
                return Some((entry.edge, entry.key));
            }
        }
        None
    }

    /// How many entries the heap holds, stale ones included (an upper bound on live ones).
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether the heap holds no entries at all.
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_largest_first_and_skips_superseded_entries() {
        let mut q = EdgeQueue::with_capacity(4);
        q.push(0, 3.2);
        q.push(1, 3.5);
        q.push(2, 3.3);
        q.push(1, 3.15); // supersedes 3.5
        q.invalidate(2);
        q.push(9, 3.4); // beyond the initial capacity
        assert_eq!(q.pop(), Some((9, 3.4)));
        assert_eq!(q.pop(), Some((0, 3.2)));
        assert_eq!(q.pop(), Some((1, 3.15)));
        assert_eq!(q.pop(), None);
        assert!(q.is_empty());
    }

    #[test]
    fn heapified_entries_pop_in_order() {
        let mut q = EdgeQueue::from_entries(3, vec![(2, 3.3), (0, 3.9), (1, 3.6)]);
        q.push(5, 3.7);
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|(e, _)| e)).collect();
        assert_eq!(order, vec![0, 5, 1, 2]);
    }

    #[test]
    fn a_popped_edge_can_be_pushed_again() {
        let mut q = EdgeQueue::with_capacity(1);
        q.push(0, 4.0);
        assert_eq!(q.pop(), Some((0, 4.0)));
        q.push(0, 3.5);
        assert_eq!(q.len(), 1);
        assert_eq!(q.pop(), Some((0, 3.5)));
    }
}

//! Every state's predecessors ranked for the BPA: by decreasing `q(state | predecessor)`, ties
//! by predecessor, each `q` the one `Chain::for_each_predecessor` forms. A node's children come
//! out of such a list in decreasing path probability (the parent's path times `q` does not
//! increase along it), so the search reads a list only up to the first predecessor below the
//! truncation and rarely has to sort siblings.

use rayon::prelude::*;

use super::Chain;

/// States ranked per parallel task.
const CHUNK: usize = 4096;

/// The list lengths of a chunk's states, and their entries `(predecessor, q)` one after the
/// other.
type RankedChunk = (Vec<u32>, Vec<(u32, f64)>);

/// The ranked predecessor lists of every state, in one array.
pub struct RankedPredecessors {
    /// The list of state `s` is `start[s]..start[s + 1]`.
    start: Vec<usize>,
    predecessor: Vec<u32>,
    q: Vec<f64>,
}

impl RankedPredecessors {
    pub(super) fn build(chain: &Chain<'_>) -> Self {
        let n = chain.state_count();
        assert!(
            u32::try_from(n).is_ok(),
            "the chain has {n} states; the BPA numbers them in 32 bits (at most {})",
            u32::MAX
        );
        // Each chunk ranks its states' lists into its own buffer; the buffers are then joined
        // in state order.
        let chunks: Vec<RankedChunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let states = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut lengths = Vec::with_capacity(states.len());
                let mut entries: Vec<(u32, f64)> = Vec::new();
                for s in states {
                    let first = entries.len();
                    chain.for_each_predecessor(s, |p, q| entries.push((p as u32, q)));
                    entries[first..]
                        .sort_unstable_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                    lengths.push((entries.len() - first) as u32);
                }
                (lengths, entries)
            })
            .collect();
        let total: usize = chunks.iter().map(|(_, e)| e.len()).sum();
        let mut start = Vec::with_capacity(n + 1);
        let mut predecessor = Vec::with_capacity(total);
        let mut q = Vec::with_capacity(total);
        start.push(0);
        for (lengths, entries) in chunks {
            for len in lengths {
                start.push(start.last().copied().unwrap_or(0) + len as usize);
            }
            predecessor.extend(entries.iter().map(|e| e.0));
            q.extend(entries.iter().map(|e| e.1));
        }
        Self {
            start,
            predecessor,
            q,
        }
    }

    /// The predecessors of `state` and their `q(state | predecessor)`, highest `q` first.
    #[inline]
    pub fn of(&self, state: usize) -> (&[u32], &[f64]) {
        let range = self.start[state]..self.start[state + 1];
        (&self.predecessor[range.clone()], &self.q[range])
    }

    /// Entries over all states.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Memory the lists take, bytes.
    pub fn bytes(&self) -> usize {
        self.start.len() * std::mem::size_of::<usize>() + self.q.len() * 12
    }
}

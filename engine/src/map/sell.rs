//! Rows of arrival counts in the sliced ELLPACK layout (SELL-C-σ): rows are sorted by length
//! within windows of `SIGMA` rows and stored `LANES` at a time, column by column, padded to the
//! longest row of their slice. A sparse product then runs `LANES` independent sums side by side
//! with no data-dependent branch, where compressed rows of uneven length stall on every row end.
//! The transposed map is kept this way for forward evolution and for the BPA's predecessors.

use super::csr::Csr;

/// Rows per slice.
pub const LANES: usize = 4;
/// Rows sorted by length together.
const SIGMA: usize = 4096;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sell {
    rows: usize,
    /// Start of each slice's entries; slice `c` holds `LANES × len_c` entries.
    offset: Vec<u32>,
    /// The row of each lane of each slice (`u32::MAX` for the padding lanes of the last).
    row_of: Vec<u32>,
    /// Slice and lane of each row: `slice · LANES + lane`.
    place: Vec<u32>,
    /// Column `k` of slice `c`, lane `l` is at `offset[c] + k · LANES + l`; padding has count 0.
    index: Vec<u32>,
    /// Counts, or 0 for padding; 16 bits when the map's cells have at most 65 535 points.
    count: SellCounts,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum SellCounts {
    Small(Vec<u16>),
    Large(Vec<u32>),
}

impl Sell {
    pub fn from_csr(m: &Csr) -> Self {
        let small = (0..m.rows()).all(|r| m.row(r).counts().all(|c| c <= u32::from(u16::MAX)));
        let rows = m.rows();
        let mut order: Vec<u32> = (0..rows as u32).collect();
        for window in order.chunks_mut(SIGMA) {
            window.sort_by_key(|&r| std::cmp::Reverse(m.row(r as usize).len()));
        }
        let slices = rows.div_ceil(LANES);
        let mut offset = Vec::with_capacity(slices + 1);
        let mut row_of = vec![u32::MAX; slices * LANES];
        let mut place = vec![0u32; rows];
        let mut index = Vec::new();
        let mut count: Vec<u32> = Vec::new();
        offset.push(0);
        for c in 0..slices {
            let members = &order[c * LANES..((c + 1) * LANES).min(rows)];
            for (lane, &r) in members.iter().enumerate() {
                row_of[c * LANES + lane] = r;
                place[r as usize] = (c * LANES + lane) as u32;
            }
            let len = members
                .iter()
                .map(|&r| m.row(r as usize).len())
                .max()
                .unwrap_or(0);
            for k in 0..len {
                for lane in 0..LANES {
                    let entry = members
                        .get(lane)
                        .map(|&r| m.row(r as usize))
                        .filter(|row| k < row.len())
                        .map(|row| (row.targets[k], row.count(k)));
                    let (i, n) = entry.unwrap_or((0, 0));
                    index.push(i);
                    count.push(n);
                }
            }
            offset.push(index.len() as u32);
        }
        let count = if small {
            SellCounts::Small(count.into_iter().map(|c| c as u16).collect())
        } else {
            SellCounts::Large(count)
        };
        Self {
            rows,
            offset,
            row_of,
            place,
            index,
            count,
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Stored entries, padding included.
    pub fn stored(&self) -> usize {
        self.index.len()
    }

    pub fn memory_bytes(&self) -> usize {
        let count = match &self.count {
            SellCounts::Small(c) => c.len() * 2,
            SellCounts::Large(c) => c.len() * 4,
        };
        (self.offset.len() + self.row_of.len() + self.place.len()) * 4
            + self.index.len() * 4
            + count
    }

    /// Adds `scale · Σ_k x[column_k] · count_k` of every row `r` to `y[r - first]`, for the rows
    /// of `first .. first + y.len()`.
    pub fn gather_add(&self, x: &[f64], scale: f64, first: usize, y: &mut [f64]) {
        let end = first + y.len();
        // The slices that hold these rows: rows are only permuted within windows of SIGMA,
        // so a range of whole windows maps to a range of whole slices.
        let c0 = first / LANES;
        let c1 = end.div_ceil(LANES);
        for c in c0..c1 {
            let (a, b) = (self.offset[c] as usize, self.offset[c + 1] as usize);
            let acc = match &self.count {
                SellCounts::Small(counts) => slice_sums(&self.index[a..b], &counts[a..b], x),
                SellCounts::Large(counts) => slice_sums(&self.index[a..b], &counts[a..b], x),
            };
            for (lane, &sum) in acc.iter().enumerate() {
                let r = self.row_of[c * LANES + lane] as usize;
                if r >= first && r < end {
                    y[r - first] += sum * scale;
                }
            }
        }
    }

    /// Calls `f(column, count)` for every entry of row `r`, in column order.
    #[inline]
    /// Calls `f(column, count)` for each entry of row `r`; returns the number of entries.
    pub fn for_each_in_row(&self, r: usize, mut f: impl FnMut(u32, u32)) -> usize {
        let p = self.place[r] as usize;
        let (c, lane) = (p / LANES, p % LANES);
        let (a, b) = (self.offset[c] as usize, self.offset[c + 1] as usize);
        let start = a + lane;
        let mut k = start;
        match &self.count {
            SellCounts::Small(counts) => {
                while k < b && counts[k] > 0 {
                    f(self.index[k], u32::from(counts[k]));
                    k += LANES;
                }
            }
            SellCounts::Large(counts) => {
                while k < b && counts[k] > 0 {
                    f(self.index[k], counts[k]);
                    k += LANES;
                }
            }
        }
        (k - start) / LANES
    }

    /// `(column, count)` of row `r`.
    pub fn row(&self, r: usize) -> impl Iterator<Item = (u32, u32)> + '_ {
        let p = self.place[r] as usize;
        let (c, lane) = (p / LANES, p % LANES);
        let (a, b) = (self.offset[c] as usize, self.offset[c + 1] as usize);
        (a..b)
            .step_by(LANES)
            .map(move |k| {
                let n = match &self.count {
                    SellCounts::Small(c) => u32::from(c[k + lane]),
                    SellCounts::Large(c) => c[k + lane],
                };
                (self.index[k + lane], n)
            })
            .take_while(|&(_, n)| n > 0)
    }
}

/// The `LANES` sums of one slice, side by side.
#[inline]
fn slice_sums<C: Copy + Into<f64>>(index: &[u32], count: &[C], x: &[f64]) -> [f64; LANES] {
    let mut acc = [0.0f64; LANES];
    for (idx, cnt) in index.chunks_exact(LANES).zip(count.chunks_exact(LANES)) {
        for lane in 0..LANES {
            acc[lane] += x[idx[lane] as usize] * cnt[lane].into();
        }
    }
    acc
}

/// Rows of a range that a worker handles whole: a multiple of the sorting window, so that the
/// permuted rows of its slices all lie inside it.
pub const BLOCK: usize = SIGMA * 16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_rows_match_the_compressed_rows() {
        // Rows of uneven length, some empty, across several windows.
        let rows: Vec<Vec<(u32, u32)>> = (0..1000u32)
            .map(|r| {
                (0..(r * 7919 % 13))
                    .map(|k| ((r + k * 37) % 1000, 1 + (r + k) % 5))
                    .collect()
            })
            .collect();
        let csr = Csr::from_rows(rows.iter().map(Vec::as_slice), 10).unwrap();
        let sell = Sell::from_csr(&csr);
        let x: Vec<f64> = (0..1000).map(|i| 1.0 + f64::from(i % 17)).collect();
        let mut y = vec![0.0; 1000];
        for first in (0..1000).step_by(BLOCK) {
            let end = (first + BLOCK).min(1000);
            sell.gather_add(&x, 0.5, first, &mut y[first..end]);
        }
        for r in 0..1000 {
            assert_eq!(y[r], 0.5 * csr.gather(r, &x), "row {r}");
            assert_eq!(sell.row(r).collect::<Vec<_>>(), rows[r], "row {r}");
            let mut each = Vec::new();
            sell.for_each_in_row(r, |i, n| each.push((i, n)));
            assert_eq!(each, rows[r], "row {r}");
        }
        assert!(sell.stored() >= csr.entries());
    }
}

//! Compressed sparse rows of arrival counts: `u32` row pointers and column indices, and counts
//! as `u16` whenever a cell has at most 65 535 sample points, `u32` otherwise. `g = count / samples` stays exact, and a transition costs 6 bytes plus its share
//! of the row pointers.

/// Arrival counts, each at least 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Counts {
    /// For cells of at most 65 535 sample points.
    Small(Vec<u16>),
    Large(Vec<u32>),
}

impl Counts {
    fn with_capacity(max_count: u32, n: usize) -> Self {
        if max_count <= u32::from(u16::MAX) {
            Counts::Small(Vec::with_capacity(n))
        } else {
            Counts::Large(Vec::with_capacity(n))
        }
    }

    fn push(&mut self, count: u32) {
        debug_assert!(count >= 1);
        match self {
            Counts::Small(v) => v.push(count as u16),
            Counts::Large(v) => v.push(count),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Counts::Small(v) => v.len(),
            Counts::Large(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[inline]
    pub fn get(&self, k: usize) -> u32 {
        match self {
            Counts::Small(v) => u32::from(v[k]),
            Counts::Large(v) => v[k],
        }
    }

    fn bytes_per_entry(&self) -> usize {
        match self {
            Counts::Small(_) => 2,
            Counts::Large(_) => 4,
        }
    }
}

/// A row: column indices and counts.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    pub targets: &'a [u32],
    counts: CountSlice<'a>,
}

#[derive(Debug, Clone, Copy)]
enum CountSlice<'a> {
    Small(&'a [u16]),
    Large(&'a [u32]),
}

impl<'a> Row<'a> {
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    #[inline]
    pub fn count(&self, k: usize) -> u32 {
        match self.counts {
            CountSlice::Small(c) => u32::from(c[k]),
            CountSlice::Large(c) => c[k],
        }
    }

    /// `(column, count)` pairs.
    #[inline]
    pub fn entries(&self) -> impl Iterator<Item = (u32, u32)> + 'a {
        let targets = self.targets;
        let small = match self.counts {
            CountSlice::Small(c) => c,
            CountSlice::Large(_) => &[],
        };
        let large = match self.counts {
            CountSlice::Large(c) => c,
            CountSlice::Small(_) => &[],
        };
        (0..targets.len()).map(move |k| {
            let c = if large.is_empty() {
                u32::from(small[k])
            } else {
                large[k]
            };
            (targets[k], c)
        })
    }

    /// The counts alone.
    pub fn counts(&self) -> impl Iterator<Item = u32> + 'a {
        self.entries().map(|(_, c)| c)
    }
}

/// Rows of `(column, count)` pairs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Csr {
    ptr: Vec<u32>,
    index: Vec<u32>,
    counts: Counts,
}

/// More than 2^32 - 1 entries in one matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyEntries;

impl Csr {
    /// Builds from rows given in order; `max_count` bounds every count.
    pub fn from_rows<'r>(
        rows: impl Iterator<Item = &'r [(u32, u32)]>,
        max_count: u32,
    ) -> Result<Self, TooManyEntries> {
        let mut ptr = vec![0u32];
        let mut index = Vec::new();
        let mut counts = Counts::with_capacity(max_count, 0);
        for row in rows {
            for &(i, c) in row {
                index.push(i);
                counts.push(c);
            }
            ptr.push(u32::try_from(index.len()).map_err(|_| TooManyEntries)?);
        }
        Ok(Self { ptr, index, counts })
    }

    pub fn rows(&self) -> usize {
        self.ptr.len() - 1
    }

    pub fn entries(&self) -> usize {
        self.index.len()
    }

    #[inline]
    pub fn row(&self, i: usize) -> Row<'_> {
        let (a, b) = (self.ptr[i] as usize, self.ptr[i + 1] as usize);
        Row {
            targets: &self.index[a..b],
            counts: match &self.counts {
                Counts::Small(c) => CountSlice::Small(&c[a..b]),
                Counts::Large(c) => CountSlice::Large(&c[a..b]),
            },
        }
    }

    /// Whether row `i` has any entry (rows of cells never simulated are empty; a simulated
    /// cell's row never is, since every sample point lands somewhere).
    #[inline]
    pub fn has_row(&self, i: usize) -> bool {
        i + 1 < self.ptr.len() && self.ptr[i + 1] > self.ptr[i]
    }

    /// The transpose over `columns` columns, keeping only the rows `keep` accepts: row `j` of
    /// the result lists the kept rows `i` with an entry in column `j`, ascending.
    pub fn transpose(&self, columns: usize, keep: impl Fn(usize) -> bool) -> Self {
        let mut ptr = vec![0u32; columns + 1];
        for i in (0..self.rows()).filter(|&i| keep(i)) {
            for &j in self.row(i).targets {
                ptr[j as usize + 1] += 1;
            }
        }
        for j in 0..columns {
            ptr[j + 1] += ptr[j];
        }
        let total = ptr[columns] as usize;
        let mut fill: Vec<u32> = ptr[..columns].to_vec();
        let mut index = vec![0u32; total];
        let mut counts = match &self.counts {
            Counts::Small(_) => Counts::Small(vec![0; total]),
            Counts::Large(_) => Counts::Large(vec![0; total]),
        };
        for i in (0..self.rows()).filter(|&i| keep(i)) {
            let row = self.row(i);
            for (k, &j) in row.targets.iter().enumerate() {
                let at = fill[j as usize] as usize;
                index[at] = i as u32;
                match (&mut counts, row.counts) {
                    (Counts::Small(dst), CountSlice::Small(src)) => dst[at] = src[k],
                    (Counts::Large(dst), CountSlice::Large(src)) => dst[at] = src[k],
                    _ => unreachable!("a transpose keeps the count width"),
                }
                fill[j as usize] += 1;
            }
        }
        Self { ptr, index, counts }
    }

    /// `Σ_k x[column_k] · count_k` over row `i`: the inner loop of every sparse product.
    #[inline]
    pub fn gather(&self, i: usize, x: &[f64]) -> f64 {
        let (a, b) = (self.ptr[i] as usize, self.ptr[i + 1] as usize);
        let index = &self.index[a..b];
        let mut sum = 0.0;
        match &self.counts {
            Counts::Small(c) => {
                for (&j, &n) in index.iter().zip(&c[a..b]) {
                    sum += x[j as usize] * f64::from(n);
                }
            }
            Counts::Large(c) => {
                for (&j, &n) in index.iter().zip(&c[a..b]) {
                    sum += x[j as usize] * f64::from(n);
                }
            }
        }
        sum
    }

    pub fn memory_bytes(&self) -> usize {
        self.ptr.len() * 4
            + self.index.len() * 4
            + self.counts.len() * self.counts.bytes_per_entry()
    }
}

/// A little-endian reader over bytes that reports running short instead of panicking.
pub struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes }
    }

    pub fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if self.bytes.len() < n {
            return None;
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Some(head)
    }

    pub fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }

    pub fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    pub fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    pub fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }

    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

impl Csr {
    /// Appends the matrix in the map cache's layout: rows, entries, a width tag, then the
    /// arrays, all little-endian.
    pub fn write_to(&self, out: &mut Vec<u8>) {
        out.extend((self.rows() as u64).to_le_bytes());
        out.extend((self.entries() as u64).to_le_bytes());
        out.push(match self.counts {
            Counts::Small(_) => 2,
            Counts::Large(_) => 4,
        });
        out.extend(self.ptr.iter().flat_map(|v| v.to_le_bytes()));
        out.extend(self.index.iter().flat_map(|v| v.to_le_bytes()));
        match &self.counts {
            Counts::Small(c) => out.extend(c.iter().flat_map(|v| v.to_le_bytes())),
            Counts::Large(c) => out.extend(c.iter().flat_map(|v| v.to_le_bytes())),
        }
    }

    /// Reads what `write_to` wrote and checks that it is a well-formed matrix over `columns`
    /// columns with counts in `1..=max_count`; anything else is `None`.
    pub fn read_from(r: &mut Reader<'_>, columns: usize, max_count: u32) -> Option<Self> {
        let rows = usize::try_from(r.u64()?).ok()?;
        let entries = usize::try_from(r.u64()?).ok()?;
        let width = r.u8()?;
        let ptr: Vec<u32> = r
            .take(rows.checked_add(1)?.checked_mul(4)?)?
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
            .collect();
        let index: Vec<u32> = r
            .take(entries.checked_mul(4)?)?
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
            .collect();
        let counts = match width {
            2 => Counts::Small(
                r.take(entries.checked_mul(2)?)?
                    .chunks_exact(2)
                    .map(|b| u16::from_le_bytes(b.try_into().expect("2 bytes")))
                    .collect(),
            ),
            4 => Counts::Large(
                r.take(entries.checked_mul(4)?)?
                    .chunks_exact(4)
                    .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
                    .collect(),
            ),
            _ => return None,
        };
        let m = Self { ptr, index, counts };
        let sound = m.ptr.first() == Some(&0)
            && m.ptr.windows(2).all(|w| w[0] <= w[1])
            && m.ptr.last().copied() == Some(entries as u32)
            && m.index.iter().all(|&i| (i as usize) < columns)
            && (0..entries).all(|k| (1..=max_count).contains(&m.counts.get(k)));
        sound.then_some(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_round_trip_in_both_widths() {
        let rows: Vec<Vec<(u32, u32)>> = vec![vec![(0, 1), (2, 65_535)], vec![], vec![(1, 7)]];
        let small = Csr::from_rows(rows.iter().map(Vec::as_slice), 65_535).unwrap();
        let large = Csr::from_rows(rows.iter().map(Vec::as_slice), 70_000).unwrap();
        assert!(matches!(small.counts, Counts::Small(_)));
        assert!(matches!(large.counts, Counts::Large(_)));
        assert!(matches!(
            Csr::from_rows(rows.iter().map(Vec::as_slice), 65_536)
                .unwrap()
                .counts,
            Counts::Large(_)
        ));
        for m in [&small, &large] {
            assert_eq!(m.row(0).entries().collect::<Vec<_>>(), rows[0]);
            assert!(!m.has_row(1));
            assert_eq!(m.row(2).count(0), 7);
            let t = m.transpose(3, |_| true);
            assert_eq!(t.row(2).entries().collect::<Vec<_>>(), vec![(0, 65_535)]);
            assert_eq!(m.gather(0, &[1.0, 2.0, 3.0]), 1.0 + 3.0 * 65_535.0);
            assert_eq!(t.row(1).entries().collect::<Vec<_>>(), vec![(2, 7)]);
            let t = m.transpose(3, |i| i != 0);
            assert!(t.row(0).is_empty());
        }
        assert_eq!(small.memory_bytes(), 4 * 4 + 3 * 4 + 3 * 2);
    }
}

//! The grid as bits: free cells as bit rows and bit columns with a blocked border, so that a
//! straight run is scanned 64 cells at a time.

use super::super::grid::{Cell, Occupancy, OccupancyGrid};
use crate::error::{Error, Result};

/// Lines of free cells as bits, with a blocked border: bit `p` of line `l` is the cell at
/// position `p − 1` of line `l − 1` (lines 0 and n + 1, positions 0 and len + 1 are blocked).
pub(super) struct BitLines {
    words: usize,
    bits: Vec<u64>,
}

impl BitLines {
    #[inline(always)]
    pub(super) fn word(&self, line: usize, k: usize) -> u64 {
        self.bits[line * self.words + k]
    }

    #[inline(always)]
    pub(super) fn free(&self, line: usize, p: usize) -> bool {
        (self.word(line, p / 64) >> (p % 64)) & 1 == 1
    }

    /// Bits p − 1, p and p + 1 of `line` (the padding keeps them inside it).
    #[inline(always)]
    pub(super) fn three(&self, line: usize, p: usize) -> usize {
        let k = line * self.words + (p - 1) / 64;
        let pair = u128::from(self.bits[k]) | u128::from(self.bits.get(k + 1).copied().unwrap_or(0)) << 64;
        (pair >> ((p - 1) % 64)) as usize & 7
    }

    /// A straight run along `line` from position `p` (excluded): the first position where a
    /// neighbour line is forced open (free beside it, blocked one step behind) or that is
    /// `target`; `None` when a blocked cell comes first. `forward`: toward larger positions.
    #[inline(always)]
    pub(super) fn jump(&self, line: usize, p: usize, forward: bool, target: usize) -> Option<usize> {
        let target_bit = |k: usize| if target / 64 == k { 1u64 << (target % 64) } else { 0 };
        if forward {
            let (mut k, mut mask) = ((p + 1) / 64, !0u64 << ((p + 1) % 64));
            loop {
                let (here, above, below) = (self.word(line, k), self.word(line + 1, k), self.word(line - 1, k));
                let carry = |l: usize| if k > 0 { self.word(l, k - 1) >> 63 } else { 0 };
                let behind_above = (above << 1) | carry(line + 1);
                let behind_below = (below << 1) | carry(line - 1);
                let events = mask & (!here | (above & !behind_above) | (below & !behind_below) | target_bit(k));
                if events != 0 {
                    let q = 64 * k + events.trailing_zeros() as usize;
                    return ((here >> (q % 64)) & 1 == 1).then_some(q);
                }
                (k, mask) = (k + 1, !0);
            }
        } else {
            let (mut k, mut mask) = ((p - 1) / 64, !0u64 >> (63 - (p - 1) % 64));
            loop {
                let (here, above, below) = (self.word(line, k), self.word(line + 1, k), self.word(line - 1, k));
                let carry = |l: usize| if k + 1 < self.words { self.word(l, k + 1) << 63 } else { 0 };
                let behind_above = (above >> 1) | carry(line + 1);
                let behind_below = (below >> 1) | carry(line - 1);
                let events = mask & (!here | (above & !behind_above) | (below & !behind_below) | target_bit(k));
                if events != 0 {
                    let q = 64 * k + 63 - events.leading_zeros() as usize;
                    return ((here >> (q % 64)) & 1 == 1).then_some(q);
                }
                (k, mask) = (k - 1, !0);
            }
        }
    }
}

/// Bits 0..8 of the result are the eight flags (0 or 1 bytes) packed in `bytes`.
fn pack8(bytes: u64) -> u64 {
    bytes.wrapping_mul(0x0102_0408_1020_4080) >> 56
}

/// Up to 64 flags as the bits of a word, flag i at bit i.
fn pack64(flags: &[bool]) -> u64 {
    let mut eights = flags.chunks_exact(8);
    let mut word = 0;
    for (j, eight) in eights.by_ref().enumerate() {
        let eight: [bool; 8] = eight.try_into().expect("chunks of 8");
        word |= pack8(u64::from_le_bytes(eight.map(u8::from))) << (8 * j);
    }
    let at = flags.len() - eights.remainder().len();
    for (j, &flag) in eights.remainder().iter().enumerate() {
        word |= u64::from(flag) << (at + j);
    }
    word
}

/// Transposes a 64 × 64 bit block in place: bit c of `a[r]` becomes bit r of `a[c]`
/// (the recursive block swap of Warren, Hacker's Delight §7-3).
fn transpose64(a: &mut [u64; 64]) {
    let (mut j, mut m) = (32, 0x0000_0000_FFFF_FFFFu64);
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            let t = ((a[k] >> j) ^ a[k + j]) & m;
            a[k] ^= t << j;
            a[k + j] ^= t;
            k = (k + j + 1) & !j;
        }
        j >>= 1;
        m ^= m << j;
    }
}

/// A grid prepared for searching: its free cells as bit rows and bit columns.
pub struct SearchGrid {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) free_cells: usize,
    pub(super) rows: BitLines,
    pub(super) columns: BitLines,
}

impl SearchGrid {
    /// The grid of `width` × `height` cells that are free where `free[row * width + col]`;
    /// `free` must hold width · height cells.
    pub fn new(free: &[bool], width: usize, height: usize) -> Result<Self> {
        if width.checked_mul(height) != Some(free.len()) {
            return Err(Error::InvalidInput {
                name: "free".into(),
                value: format!("{} cells", free.len()),
                allowed: format!("width x height = {width}x{height} cells"),
            });
        }
        let row_words = (width + 2).div_ceil(64);
        let mut rows = vec![0u64; row_words * (height + 2)];
        for (y, line) in free.chunks_exact(width.max(1)).enumerate().take(height) {
            let bits = &mut rows[(y + 1) * row_words..(y + 2) * row_words];
            for (k, chunk) in line.chunks(64).enumerate() {
                // Cell x sits at bit x + 1.
                let word = pack64(chunk);
                bits[k] |= word << 1;
                if let Some(next) = bits.get_mut(k + 1) {
                    *next |= word >> 63;
                }
            }
        }
        let column_words = (height + 2).div_ceil(64);
        let mut columns = vec![0u64; column_words * (width + 2)];
        let mut block = [0u64; 64];
        for i in 0..column_words {
            for j in 0..row_words {
                for (r, word) in block.iter_mut().enumerate() {
                    let line = 64 * i + r;
                    *word = if line < height + 2 { rows[line * row_words + j] } else { 0 };
                }
                transpose64(&mut block);
                for (c, &word) in block.iter().enumerate() {
                    let line = 64 * j + c;
                    if line < width + 2 {
                        columns[line * column_words + i] = word;
                    }
                }
            }
        }
        Ok(SearchGrid {
            width,
            height,
            free_cells: rows.iter().map(|w| w.count_ones() as usize).sum(),
            rows: BitLines { words: row_words, bits: rows },
            columns: BitLines { words: column_words, bits: columns },
        })
    }

    /// The search grid of an occupancy grid: its free cells (unknown ones are blocked).
    pub fn of(grid: &OccupancyGrid) -> Self {
        let free: Vec<bool> = grid.cells().iter().map(|&c| c == Occupancy::Free).collect();
        SearchGrid::new(&free, grid.width(), grid.height()).expect("a grid holds width x height cells")
    }

    /// `cell` (column, row) must be a free cell of the grid; the error names it `name`.
    pub fn check_end(&self, name: &str, cell: Cell) -> Result<()> {
        let value = format!("({}, {})", cell.0, cell.1);
        let allowed = if cell.0 >= self.width || cell.1 >= self.height {
            format!("a (column, row) inside the {}x{} grid", self.width, self.height)
        } else if !self.free(cell.0 + 1, cell.1 + 1) {
            "a free cell".into()
        } else {
            return Ok(());
        };
        Err(Error::InvalidInput { name: name.into(), value, allowed })
    }

    /// Whether the padded cell (x, y) is free.
    #[inline(always)]
    pub(super) fn free(&self, x: usize, y: usize) -> bool {
        self.rows.free(y, x)
    }
}

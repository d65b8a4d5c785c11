//! The chunk plan: which shots go into which part file, computed on demand
//! from (levels, shots, chunk) so that memory does not grow with the number
//! of chunks.

use std::ops::Range;

/// One part file to produce: shots `start..end` of `level`, as part `k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// Level index.
    pub level: usize,
    /// Part index within the level.
    pub k: u64,
    /// First shot index.
    pub start: u64,
    /// One past the last shot index.
    pub end: u64,
}

impl Chunk {
    /// The shot indices of the chunk.
    pub fn shots(&self) -> Range<u64> {
        self.start..self.end
    }

    /// Number of shots.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// True if the chunk holds no shot (never, for a valid plan).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// The chunks of an experiment, numbered globally g = level·cpl + k; shard
/// K/N owns the chunks with g mod N = K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    levels: usize,
    shots: u64,
    chunk: u64,
    chunks_per_level: u64,
}

impl Plan {
    /// The plan of `levels` levels of `shots` shots in parts of `chunk`.
    /// `shots` and `chunk` are > 0 (the manifest guarantees it).
    pub fn new(levels: usize, shots: u64, chunk: u64) -> Plan {
        let chunk = chunk.max(1);
        Plan {
            levels,
            shots,
            chunk,
            chunks_per_level: shots.div_ceil(chunk),
        }
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// Part files per level.
    pub fn chunks_per_level(&self) -> u64 {
        self.chunks_per_level
    }

    /// Part files in all.
    pub fn total_chunks(&self) -> u64 {
        self.levels as u64 * self.chunks_per_level
    }

    /// Chunk `k` of `level`.
    pub fn chunk(&self, level: usize, k: u64) -> Chunk {
        let start = k * self.chunk;
        Chunk {
            level,
            k,
            start,
            end: (start + self.chunk).min(self.shots),
        }
    }

    /// The chunk with global index `g`.
    pub fn chunk_at(&self, g: u64) -> Chunk {
        self.chunk(
            (g / self.chunks_per_level) as usize,
            g % self.chunks_per_level,
        )
    }

    /// The chunks of `level`, in part order.
    pub fn level_chunks(&self, level: usize) -> impl Iterator<Item = Chunk> + '_ {
        (0..self.chunks_per_level).map(move |k| self.chunk(level, k))
    }

    /// Does shard `K/N` own chunk `c`? (No shard owns everything.)
    pub fn in_shard(&self, c: &Chunk, shard: Option<(u64, u64)>) -> bool {
        match shard {
            None => true,
            Some((k, n)) => (c.level as u64 * self.chunks_per_level + c.k) % n == k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_every_level_and_shards_partition_them() {
        let p = Plan::new(3, 2500, 1000);
        assert_eq!(p.chunks_per_level(), 3);
        let lens: Vec<u64> = p.level_chunks(1).map(|c| c.len()).collect();
        assert_eq!(lens, vec![1000, 1000, 500]);
        for g in 0..p.total_chunks() {
            let c = p.chunk_at(g);
            let owners = (0..4).filter(|k| p.in_shard(&c, Some((*k, 4)))).count();
            assert_eq!(owners, 1);
        }
        assert_eq!(p.chunk_at(5), p.chunk(1, 2));
    }
}

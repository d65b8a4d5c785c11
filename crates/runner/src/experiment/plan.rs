//! The chunk plan: which units (shots, or whole trial sequences) go into
//! which part file, computed on demand from (controllers, levels, units,
//! chunk) so that memory does not grow with the number of chunks.

use std::ops::Range;

/// One part file to produce: units (shots, or whole sequences)
/// `start..end` of a partition (a level, or a controller and a level), as
/// part `k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// Controller index (0 in a shot experiment, which has none).
    pub controller: usize,
    /// Level index.
    pub level: usize,
    /// Part index within the partition.
    pub k: u64,
    /// First unit index.
    pub start: u64,
    /// One past the last unit index.
    pub end: u64,
}

impl Chunk {
    /// The unit indices of the chunk.
    pub fn shots(&self) -> Range<u64> {
        self.start..self.end
    }

    /// Number of units.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// True if the chunk holds no unit (never, for a valid plan).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// The chunks of an experiment. Partitions are numbered controller-major,
/// p = controller·levels + level, and chunks globally g = p·cpl + k; shard
/// K/N owns the chunks with g mod N = K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    controllers: usize,
    levels: usize,
    units: u64,
    chunk: u64,
    chunks_per_level: u64,
}

impl Plan {
    /// The plan of `controllers` × `levels` partitions of `units` units in
    /// parts of `chunk` (a shot experiment has one controller). `units` and
    /// `chunk` are > 0 (the manifest guarantees it).
    pub fn new(controllers: usize, levels: usize, units: u64, chunk: u64) -> Plan {
        let chunk = chunk.max(1);
        Plan {
            controllers: controllers.max(1),
            levels,
            units,
            chunk,
            chunks_per_level: units.div_ceil(chunk),
        }
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// Number of controllers (1 in a shot experiment).
    pub fn controllers(&self) -> usize {
        self.controllers
    }

    /// Part files per partition.
    pub fn chunks_per_level(&self) -> u64 {
        self.chunks_per_level
    }

    /// Part files in all.
    pub fn total_chunks(&self) -> u64 {
        (self.controllers * self.levels) as u64 * self.chunks_per_level
    }

    /// Chunk `k` of `level` of the first controller (the only one of a
    /// shot experiment).
    pub fn chunk(&self, level: usize, k: u64) -> Chunk {
        self.chunk_of(0, level, k)
    }

    /// Chunk `k` of the partition (`controller`, `level`).
    pub fn chunk_of(&self, controller: usize, level: usize, k: u64) -> Chunk {
        let start = k * self.chunk;
        Chunk {
            controller,
            level,
            k,
            start,
            end: (start + self.chunk).min(self.units),
        }
    }

    /// The chunk with global index `g`.
    pub fn chunk_at(&self, g: u64) -> Chunk {
        let p = (g / self.chunks_per_level) as usize;
        self.chunk_of(p / self.levels, p % self.levels, g % self.chunks_per_level)
    }

    /// The global index of chunk `c`.
    pub fn index_of(&self, c: &Chunk) -> u64 {
        (c.controller * self.levels + c.level) as u64 * self.chunks_per_level + c.k
    }

    /// The chunks of `level` of the first controller, in part order.
    pub fn level_chunks(&self, level: usize) -> impl Iterator<Item = Chunk> + '_ {
        self.partition_chunks(0, level)
    }

    /// The chunks of the partition (`controller`, `level`), in part order.
    pub fn partition_chunks(
        &self,
        controller: usize,
        level: usize,
    ) -> impl Iterator<Item = Chunk> + '_ {
        (0..self.chunks_per_level).map(move |k| self.chunk_of(controller, level, k))
    }

    /// Does shard `K/N` own chunk `c`? (No shard owns everything.)
    pub fn in_shard(&self, c: &Chunk, shard: Option<(u64, u64)>) -> bool {
        match shard {
            None => true,
            Some((k, n)) => self.index_of(c) % n == k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_every_level_and_shards_partition_them() {
        let p = Plan::new(1, 3, 2500, 1000);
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

    #[test]
    fn partitions_are_numbered_controller_major() {
        let p = Plan::new(2, 3, 10, 4);
        assert_eq!(p.total_chunks(), 18);
        assert_eq!(p.chunk_at(9), p.chunk_of(1, 0, 0));
        assert_eq!(p.chunk_at(17), p.chunk_of(1, 2, 2));
        assert_eq!(p.chunk_of(1, 2, 2).len(), 2);
        for g in 0..p.total_chunks() {
            assert_eq!(p.index_of(&p.chunk_at(g)), g);
        }
    }
}

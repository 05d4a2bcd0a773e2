//! The terrain bank: common random terrains shared by every design of a study.
//!
//! Terrain k and the start pose of trial k are functions of (study seed, k) alone, so two designs
//! evaluated on trial k meet the same ground from the same start, whatever the thread count or
//! the order in which trials run. The bank generates each terrain once, on first use, and keeps
//! it as `f32` heights (the rounding is a fixed part of terrain k: every design sees the same
//! values). Memory is bounded: terrains beyond the cache budget are regenerated on each use,
//! which costs a few milliseconds against a trial's tenths of a second.

use std::sync::{Arc, OnceLock};

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::sim::{Protocol, StartPose};
use crate::terrain::{FbmParams, GridSpec, Ground, Heightmap, Soil, generate};

/// Default cache budget, bytes: 1000 terrains of 256 × 256 `f32` heights (256 KiB each).
pub const DEFAULT_CACHE_BYTES: usize = 1000 * 256 * 256 * 4;

/// The seed of terrain `k` of a study with seed `study_seed`.
///
/// Drawn from stream 3 of the study seed's ChaCha8 generator at word 2k, so seeds of different k
/// are independent and no other draw of the study (start poses use stream 2) shares them.
pub fn terrain_seed(study_seed: u64, k: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(study_seed);
    rng.set_stream(3);
    rng.set_word_pos(u128::from(k) * 2);
    rng.next_u64()
}

/// A bank of fBm terrains of one kind, indexed by trial number. Clones share the heights
/// generated so far (a clone made of another soil meets the same ground). It is written (for
/// a batch file) as its kind and seed; a bank read back regenerates the same heights.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(into = "BankKind", from = "BankKind")]
pub struct TerrainBank {
    params: FbmParams,
    grid: GridSpec,
    seed: u64,
    /// The ground's material: `None` for rigid ground.
    soil: Option<Soil>,
    cache: Arc<Vec<OnceLock<Arc<[f32]>>>>,
}

/// What a [`TerrainBank`] is written as: everything its terrains depend on, and its cache size.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct BankKind {
    params: FbmParams,
    grid: GridSpec,
    seed: u64,
    soil: Option<Soil>,
    cache_bytes: usize,
}

impl From<TerrainBank> for BankKind {
    fn from(b: TerrainBank) -> Self {
        Self {
            cache_bytes: b.cache_slots() * b.bytes_per_terrain(),
            params: b.params,
            grid: b.grid,
            seed: b.seed,
            soil: b.soil,
        }
    }
}

impl From<BankKind> for TerrainBank {
    fn from(k: BankKind) -> Self {
        TerrainBank::new(k.params, k.grid, k.seed, k.cache_bytes).with_soil(k.soil)
    }
}

impl TerrainBank {
    /// A bank of terrains of `params` on `grid`, seeded by the study seed, caching at most
    /// `cache_bytes` of heights.
    pub fn new(params: FbmParams, grid: GridSpec, seed: u64, cache_bytes: usize) -> Self {
        let per = grid.nx * grid.ny * std::mem::size_of::<f32>();
        let slots = cache_bytes / per.max(1);
        Self {
            params,
            grid,
            seed,
            soil: None,
            cache: Arc::new((0..slots).map(|_| OnceLock::new()).collect()),
        }
    }

    /// A bank of other terrains of the same kind — the same model, grid, soil and cache size —
    /// seeded by `seed`: nothing but the seed differs, so no property of the kind can be
    /// left behind.
    pub fn reseeded(&self, seed: u64) -> Self {
        Self {
            seed,
            cache: Arc::new((0..self.cache.len()).map(|_| OnceLock::new()).collect()),
            ..self.clone()
        }
    }

    /// The same bank of terrains made of `soil` (`None`: rigid).
    pub fn with_soil(mut self, soil: Option<Soil>) -> Self {
        self.soil = soil;
        self
    }

    /// The terrains' soil, `None` if rigid.
    pub fn soil(&self) -> Option<Soil> {
        self.soil
    }

    /// What tells this bank's terrains apart besides the seed, for journal keys: the fBm
    /// model and, on soil, the soil (rigid banks keep the text they always had).
    pub fn model_text(&self) -> String {
        match &self.soil {
            None => format!("{:?}", self.params),
            Some(s) => format!("{:?}|{s:?}", self.params),
        }
    }

    /// The terrain model.
    pub fn params(&self) -> &FbmParams {
        &self.params
    }

    /// The grid of every terrain.
    pub fn grid(&self) -> &GridSpec {
        &self.grid
    }

    /// The study seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Bytes one terrain takes in the cache.
    pub fn bytes_per_terrain(&self) -> usize {
        self.grid.nx * self.grid.ny * std::mem::size_of::<f32>()
    }

    /// How many terrains the cache holds at most.
    pub fn cache_slots(&self) -> usize {
        self.cache.len()
    }

    /// The heights of terrain `k`, row-major as in [`Heightmap`].
    pub fn heights(&self, k: u64) -> Arc<[f32]> {
        let make = || -> Arc<[f32]> {
            let map = generate(&self.params, &self.grid, terrain_seed(self.seed, k));
            map.samples().iter().map(|&z| z as f32).collect()
        };
        match usize::try_from(k).ok().and_then(|i| self.cache.get(i)) {
            Some(slot) => slot.get_or_init(make).clone(),
            None => make(),
        }
    }

    /// Terrain `k` with its heights scaled by `scale`: σ × `scale` ground of the same shape
    /// (an fBm's heights are linear in σ for fixed random draws), for the robustness sweep.
    pub fn heightmap(&self, k: u64, scale: f64) -> Heightmap {
        let GridSpec { nx, ny, lx, ly } = self.grid;
        let (dx, dy) = (lx / nx as f64, ly / ny as f64);
        let z = self
            .heights(k)
            .iter()
            .map(|&h| f64::from(h) * scale)
            .collect();
        Heightmap::new(nx, ny, (dx, dy), (dx / 2.0, dy / 2.0), z)
            .expect("a validated GridSpec makes a valid height map")
    }

    /// The start pose of trial `k` on this bank's terrains.
    pub fn start(&self, k: u64, protocol: &Protocol, ground: &Ground) -> StartPose {
        protocol.start_pose(ground, self.seed, k)
    }
}

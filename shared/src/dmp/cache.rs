//! A small cache of [`DmpMap`]s, one per (signal length, period).
//!
//! Tasks of one skill may differ in duration (Affetto's τ includes T), so the
//! learner and the edge each keep the maps they have built; building one
//! costs an SVD, using one a matrix–vector product.

use super::{DmpConfig, DmpConfigError, DmpMap};

/// Built maps for one DMP configuration.
#[derive(Clone, Debug)]
pub struct MapCache {
    config: DmpConfig,
    maps: Vec<DmpMap>,
}

impl MapCache {
    /// An empty cache for `config`.
    #[must_use]
    pub fn new(config: DmpConfig) -> Self {
        Self {
            config,
            maps: Vec::new(),
        }
    }

    /// The DMP configuration.
    #[must_use]
    pub fn config(&self) -> &DmpConfig {
        &self.config
    }

    /// The map for signals of `len` samples every `period_s`, built on first use.
    pub fn get(&mut self, len: usize, period_s: f64) -> Result<&DmpMap, DmpConfigError> {
        let found = self
            .maps
            .iter()
            .position(|m| m.len() == len && m.period_s().to_bits() == period_s.to_bits());
        let index = match found {
            Some(i) => i,
            None => {
                self.maps.push(DmpMap::new(&self.config, len, period_s)?);
                self.maps.len() - 1
            }
        };
        Ok(&self.maps[index])
    }
}

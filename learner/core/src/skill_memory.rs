//! The skill memory PS(τ): an extreme learning machine from task to θ (paper eq. 4).
//!
//! The model is [`skillmem_shared::model`]'s (`PS(τ) = βᵀ σ(W_inp τ̂ + b)`,
//! H = 50, weights from a recorded seed); this type adds the training state:
//! β is learnt incrementally by the regularised OS-ELM of [`crate::oselm`],
//! starting from β = 0, so the untrained memory predicts θ = 0, a zero
//! feed-forward signal. Each [`SkillMemory::consolidate`] adds one sample
//! (τ, θ*) and bumps the version; [`SkillMemory::snapshot`] is the
//! [`ElmModel`] the learner publishes to the edges.

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{DmpConfig, Lead, Theta, ThetaError};
use skillmem_shared::model::{played, ElmInput, ElmModel};
use skillmem_shared::task::{Task, TaskError, TaskSpace};
use thiserror::Error;

use crate::oselm::{Oselm, OselmError};

/// Hyper-parameters of a skill memory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryConfig {
    /// Hidden units H (paper: 50).
    pub hidden: usize,
    /// Ridge λ of the OS-ELM (1e-3 … 1e-2).
    pub ridge: f64,
    /// Forgetting factor μ ∈ (0, 1] (1: remember everything).
    pub forgetting: f64,
    /// Seed of the random input weights and biases.
    pub seed: u64,
    /// θ kept in the reference's time, shifted by this lead
    /// ([`skillmem_shared::dmp::Lead`]); none: θ as played (the paper's).
    #[serde(default)]
    pub lead: Option<Lead>,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        Self {
            hidden: 50,
            ridge: 1e-3,
            forgetting: 1.0,
            seed: 0,
            lead: None,
        }
    }
}

/// Why the skill memory refused an operation.
#[derive(Debug, Error)]
pub enum MemoryError {
    /// τ is outside the skill's task space.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// θ has the wrong shape or is not finite.
    #[error(transparent)]
    Theta(#[from] ThetaError),
    /// Bad OS-ELM parameters.
    #[error(transparent)]
    Oselm(#[from] OselmError),
    /// A lead that cannot be used.
    #[error("memory.{0}")]
    Lead(String),
}

/// PS(τ) of one skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillMemory {
    config: MemoryConfig,
    dmp: DmpConfig,
    skill: String,
    dof: usize,
    per_dof: usize,
    input: ElmInput,
    readout: Oselm,
    version: u64,
}

impl SkillMemory {
    /// An untrained memory of skill `skill` for θ of `dof × per_dof` values
    /// over `space`, θ decoded by `dmp`.
    pub fn new(
        config: MemoryConfig,
        skill: &str,
        space: TaskSpace,
        dof: usize,
        dmp: &DmpConfig,
    ) -> Result<Self, MemoryError> {
        let per_dof = dmp.params_per_dof();
        if let Some(lead) = &config.lead {
            lead.check().map_err(MemoryError::Lead)?;
        }
        let input = ElmInput::new(space, config.hidden, config.seed);
        Ok(Self {
            dmp: dmp.clone(),
            readout: Oselm::new(
                input.features(),
                dof * per_dof,
                config.ridge,
                config.forgetting,
            )?,
            input,
            skill: skill.to_string(),
            config,
            dof,
            per_dof,
            version: 0,
        })
    }

    /// The DMP that decodes θ.
    #[must_use]
    pub fn dmp(&self) -> &DmpConfig {
        &self.dmp
    }

    /// The task space.
    #[must_use]
    pub fn space(&self) -> &TaskSpace {
        self.input.space()
    }

    /// Model version: the number of consolidations.
    #[must_use]
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Samples learnt.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.readout.samples()
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &MemoryConfig {
        &self.config
    }

    /// The skill's name.
    #[must_use]
    pub fn skill(&self) -> &str {
        &self.skill
    }

    /// θ's DOF.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// θ's values per DOF.
    #[must_use]
    pub fn per_dof(&self) -> usize {
        self.per_dof
    }

    /// Hidden activations `h(τ)`.
    pub fn hidden(&self, task: &Task) -> Result<Vec<f64>, TaskError> {
        self.input.activations(task)
    }

    /// The model as published to edges: input layer, β, version, the DMP
    /// that decodes its θ and the lead.
    #[must_use]
    pub fn snapshot(&self) -> ElmModel {
        ElmModel {
            skill: self.skill.clone(),
            version: self.version,
            samples: self.readout.samples(),
            dof: self.dof,
            per_dof: self.per_dof,
            dmp: self.dmp.clone(),
            lead: self.config.lead,
            input: self.input.clone(),
            beta: self.readout.beta().to_vec(),
            // Stamped by the learner service when it publishes.
            learner: String::new(),
            session: 0,
        }
    }

    /// θ = PS(τ), as played (the readout advanced by the lead, if any;
    /// [`played`], as an edge's copy computes it).
    pub fn predict(&self, task: &Task) -> Result<Theta, MemoryError> {
        let h = self.hidden(task)?;
        Ok(played(
            self.readout.beta(),
            &h,
            (self.dof, self.per_dof),
            &self.dmp,
            self.config.lead.as_ref(),
            task,
        )?)
    }

    /// Learns one sample (τ, θ*) and bumps the version.
    pub fn consolidate(&mut self, task: &Task, theta: &Theta) -> Result<u64, MemoryError> {
        if theta.dof() != self.dof || theta.per_dof() != self.per_dof {
            return Err(ThetaError::Length {
                got: theta.values().len(),
                dof: self.dof,
                per_dof: self.per_dof,
            }
            .into());
        }
        // Re-validate finiteness through the constructor.
        Theta::from_values(self.dof, self.per_dof, theta.values().to_vec())?;
        let h = self.hidden(task)?;
        match &self.config.lead {
            Some(lead) => {
                let aligned = lead.to_reference(&self.dmp, task, theta);
                self.readout.update(&h, aligned.values());
            }
            None => self.readout.update(&h, theta.values()),
        }
        self.version += 1;
        Ok(self.version)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::task::TaskAxis;

    fn memory(seed: u64) -> SkillMemory {
        let space = TaskSpace::new(vec![
            TaskAxis {
                name: "shape".into(),
                low: 0.0,
                high: 1.0,
                scale: skillmem_shared::task::AxisScale::Linear,
            },
            TaskAxis {
                name: "load_kg".into(),
                low: 0.0,
                high: 2.0,
                scale: skillmem_shared::task::AxisScale::Linear,
            },
        ])
        .expect("valid");
        SkillMemory::new(
            MemoryConfig {
                seed,
                ..MemoryConfig::default()
            },
            "arm2",
            space,
            2,
            &DmpConfig::default(),
        )
        .expect("valid")
    }

    #[test]
    fn untrained_memory_predicts_zero_feed_forward() {
        let m = memory(1);
        assert!(m
            .predict(&Task(vec![0.3, 1.2]))
            .expect("in space")
            .is_zero());
    }

    #[test]
    fn learns_a_smooth_map_and_interpolates() {
        let mut m = memory(7);
        let target = |s: f64, l: f64| -> Theta {
            let v = (0..44)
                .map(|i| (i as f64 * 0.1 + s).sin() * (1.0 + l))
                .collect();
            Theta::from_values(2, 22, v).expect("finite")
        };
        for i in 0..6 {
            for k in 0..5 {
                let (s, l) = (i as f64 / 5.0, k as f64 / 2.0);
                m.consolidate(&Task(vec![s, l]), &target(s, l))
                    .expect("valid");
            }
        }
        assert_eq!(m.version(), 30);
        let (s, l) = (0.55, 1.3);
        let p = m.predict(&Task(vec![s, l])).expect("in space");
        // The published snapshot predicts the same θ.
        assert_eq!(
            m.snapshot().predict(&Task(vec![s, l])).expect("in space"),
            p
        );
        let t = target(s, l);
        let err = p
            .values()
            .iter()
            .zip(t.values())
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = t.values().iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!(
            err < 0.1 * norm,
            "relative interpolation error {}",
            err / norm
        );
    }

    /// With a lead the memory learns θ shifted back and plays it shifted
    /// forward: a task consolidated many times is predicted as its θ*
    /// (its signal, away from the last `ticks` samples), the published model
    /// predicts the same θ, and the lead is not a no-op on the readout.
    #[test]
    fn a_memory_with_a_lead_gives_back_what_it_learnt_as_played() {
        use skillmem_shared::dmp::{DmpMap, Lead};
        let lead = Lead {
            seconds: 0.2,
            period_s: 0.02,
            fixed_s: 4.0,
            duration_axis: None,
        };
        let mut m = memory(5);
        m.config.lead = Some(lead);
        let mut plain = memory(5);
        let dmp = DmpConfig::default();
        let map = DmpMap::new(&dmp, 200, 0.02).expect("valid");
        let u: Vec<f64> = (0..200)
            .map(|k| (k as f64 / 200.0 * std::f64::consts::PI).sin().powi(2))
            .collect();
        let mut theta = Theta::zeros(2, 22);
        for j in 0..2 {
            map.encode_dof(&u, theta.of_dof_mut(j));
        }
        let task = Task(vec![0.4, 1.0]);
        for _ in 0..20 {
            m.consolidate(&task, &theta).expect("valid");
            plain.consolidate(&task, &theta).expect("valid");
        }
        let p = m.predict(&task).expect("in space");
        assert_eq!(m.snapshot().predict(&task).expect("in space"), p);
        assert_eq!(m.snapshot().lead, Some(lead));
        let (mut got, mut want) = (vec![0.0; 200], vec![0.0; 200]);
        map.decode_dof(p.of_dof(1), &mut got);
        map.decode_dof(theta.of_dof(1), &mut want);
        let err = (0..185)
            .map(|k| (got[k] - want[k]).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.05, "max error {err} of a signal of 1");
        let raw = |mem: &SkillMemory| {
            skillmem_shared::model::readout(mem.readout.beta(), &mem.hidden(&task).expect("in"))
        };
        assert_ne!(raw(&m), raw(&plain));
        // What it learnt is θ* delayed: the readout's signal peaks the lead's
        // 10 samples after θ*'s (at 100 of 200).
        let stored = Theta::from_values(2, 22, raw(&m)).expect("finite");
        let mut s = vec![0.0; 200];
        map.decode_dof(stored.of_dof(0), &mut s);
        let peak = |v: &[f64]| (0..200).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        let (late, at) = (peak(&s), peak(&want));
        assert!(
            (at + 7..=at + 13).contains(&late),
            "peak at {late}, θ*'s at {at}"
        );
    }

    #[test]
    fn same_seed_same_weights_and_rejects_bad_input() {
        assert_eq!(memory(3), memory(3));
        assert_ne!(memory(3), memory(4));
        let mut m = memory(3);
        assert!(m.predict(&Task(vec![1.5, 0.0])).is_err());
        assert!(m
            .consolidate(&Task(vec![0.5, 0.0]), &Theta::zeros(1, 22))
            .is_err());
        let nan = Theta::from_values(2, 22, vec![0.0; 44]).expect("finite");
        assert!(m.consolidate(&Task(vec![0.5, f64::NAN]), &nan).is_err());
        assert_eq!(m.version(), 0);
    }
}

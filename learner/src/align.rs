//! θ in the reference's time: a feed-forward signal shifted by the loop's
//! delay, re-fitted by the DMP.
//!
//! A feed-forward that acts through a delay of d control steps must lead
//! the reference by d: `u[k] ≈ F(q̃, k + d)`. Its DMP parameters θ, which
//! live on the phase k / len of a rollout of `len` steps, then differ
//! between two durations of one shape by the lead as well as by the
//! motion: d / len is 0.21 of a 1.6 s Affetto task and 0.013 of a 26.6 s
//! one. Shifted back by d, `ũ[k] = u[k − d]` is aligned with the
//! reference, the same phase at every duration.
//!
//! [`shift`] maps θ to the parameters of its signal shifted by `ticks`:
//! `v[k] = u[clamp(k + ticks, 0, len − 1)]` with `u = D θ` and `θ' = P v`
//! ([`DmpMap`]'s decode and least-squares fit), each DOF alike. `ticks < 0`
//! delays the signal (θ → θ̃, into the reference's time), `ticks > 0`
//! advances it (θ̃ → θ). The samples pushed past either end repeat the
//! end's value (the rests hold the signal there), so the two are inverse
//! up to those d samples and the DMP's fit.

use skillmem_robots::kind::{PlantKind, PlantSettings, RobotVisitor};
use skillmem_robots::robot::Robot;
use skillmem_shared::dmp::{DmpConfig, DmpMap, Theta};
use skillmem_shared::task::Task;

/// How many control samples a task's rollout has.
type Samples = Box<dyn Fn(&Task) -> usize + Send + Sync>;

/// θ into and out of the reference's time for one robot's tasks and one
/// delay (module doc).
pub struct Aligner {
    dmp: DmpConfig,
    period_s: f64,
    ticks: isize,
    samples: Samples,
}

struct SamplesOf;

impl RobotVisitor for SamplesOf {
    type Output = (Samples, f64);
    fn visit<R: Robot>(self, robot: R) -> Self::Output {
        let period = robot.control_period_s();
        (Box::new(move |t: &Task| robot.control_samples(t)), period)
    }
}

impl Aligner {
    /// The aligner of `plant`'s tasks for a delay of `delay_s` seconds
    /// (rounded to control steps).
    #[must_use]
    pub fn new(plant: PlantKind, dmp: DmpConfig, delay_s: f64) -> Self {
        let (samples, period_s) = plant.visit(&PlantSettings::default(), SamplesOf);
        Self {
            dmp,
            period_s,
            ticks: (delay_s / period_s).round() as isize,
            samples,
        }
    }

    /// The delay in control steps.
    #[must_use]
    pub fn ticks(&self) -> isize {
        self.ticks
    }

    fn map(&self, task: &Task) -> Option<DmpMap> {
        DmpMap::new(&self.dmp, (self.samples)(task), self.period_s).ok()
    }

    /// θ̃: `theta`'s signal delayed by the delay, in the reference's time.
    #[must_use]
    pub fn to_reference(&self, task: &Task, theta: &Theta) -> Theta {
        self.map(task)
            .map_or_else(|| theta.clone(), |m| shift(theta, &m, -self.ticks))
    }

    /// θ: `aligned`'s signal advanced by the delay, to be played.
    #[must_use]
    pub fn from_reference(&self, task: &Task, aligned: &Theta) -> Theta {
        self.map(task)
            .map_or_else(|| aligned.clone(), |m| shift(aligned, &m, self.ticks))
    }
}

/// θ's signal shifted by `ticks` control steps and fitted again (module doc).
#[must_use]
pub fn shift(theta: &Theta, map: &DmpMap, ticks: isize) -> Theta {
    let len = map.len();
    let mut out = Theta::zeros(theta.dof(), theta.per_dof());
    if len == 0 {
        return out;
    }
    let mut u = vec![0.0; len];
    let mut v = vec![0.0; len];
    let last = len as isize - 1;
    for j in 0..theta.dof() {
        map.decode_dof(theta.of_dof(j), &mut u);
        for (k, vk) in v.iter_mut().enumerate() {
            let src = (k as isize + ticks).clamp(0, last);
            *vk = u[src as usize];
        }
        map.encode_dof(&v, out.of_dof_mut(j));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::dmp::DmpConfig;

    fn map(len: usize) -> DmpMap {
        DmpMap::new(&DmpConfig::default(), len, 0.02).expect("valid")
    }

    /// A smooth signal's θ shifted by −d then +d gives back its signal
    /// away from the ends, and a shift by 0 is the DMP's fit of itself.
    #[test]
    fn a_shift_and_its_inverse_give_back_the_signal_inside() {
        let m = map(200);
        let u: Vec<f64> = (0..200)
            .map(|k| (k as f64 / 200.0 * std::f64::consts::PI).sin().powi(2))
            .collect();
        let mut theta = Theta::zeros(1, m.config().params_per_dof());
        m.encode_dof(&u, theta.of_dof_mut(0));
        let mut fit = vec![0.0; 200];
        m.decode_dof(theta.of_dof(0), &mut fit);
        let back = shift(&shift(&theta, &m, -10), &m, 10);
        let mut b = vec![0.0; 200];
        m.decode_dof(back.of_dof(0), &mut b);
        let err = (20..180).map(|k| (b[k] - fit[k]).abs()).fold(0.0, f64::max);
        assert!(err < 0.02, "max error {err}");
        let same = shift(&theta, &m, 0);
        let mut s = vec![0.0; 200];
        m.decode_dof(same.of_dof(0), &mut s);
        let err0 = (0..200).map(|k| (s[k] - fit[k]).abs()).fold(0.0, f64::max);
        assert!(err0 < 1e-6, "shift by 0: {err0}");
    }

    /// Delaying by d moves the signal's peak d samples later.
    #[test]
    fn a_negative_shift_delays_the_peak() {
        let m = map(300);
        let u: Vec<f64> = (0..300)
            .map(|k| (-((k as f64 - 120.0) / 25.0).powi(2)).exp())
            .collect();
        let mut theta = Theta::zeros(1, m.config().params_per_dof());
        m.encode_dof(&u, theta.of_dof_mut(0));
        let late = shift(&theta, &m, -15);
        let mut v = vec![0.0; 300];
        m.decode_dof(late.of_dof(0), &mut v);
        let peak = (0..300).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        assert!((130..=140).contains(&peak), "peak at {peak}");
    }
}

//! Recordings: every rollout of a run, and the learner's view of each task,
//! into one MCAP file (`--record DIR`), written by a thread of its own.
//!
//! Channels: [`crate::channels`] (JSON messages, each with a JSON Schema;
//! log time = ns since the recording began): the rollout signals
//! `/<robot>/q_ref`, `q`, `u_ffwd`, `u_fb`, `pressure` and `/learner/task`.
//! `<robot>` is the edge that ran the rollout (`train`, `demo`: one set of
//! channels per robot), or the skill's name for the in-process models of
//! the experiments.
//!
//! A skill with a delay probe (Affetto) also records the probe's rollouts,
//! as ordinary rollouts of the repetition whose first task ran it.
//! The rollouts arrive from runners (in process, or records that came back
//! from an edge over zenoh): recording never runs on an edge's control
//! thread. Messages go through a bounded queue; [`Recorder::finish`] writes
//! the summary and says how many messages the file holds.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::Context;
use serde_json::{json, Value};

use crate::channels::{self, SIGNALS};
use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use crate::runner::{RolloutRunner, RunnerError};
use crate::skill::TaskReport;

enum Item {
    Rollout {
        robot: Option<String>,
        rep: Option<usize>,
        rollout: u64,
        task: Vec<f64>,
        record: Box<RolloutRecord>,
    },
    Task {
        rep: Option<usize>,
        n: usize,
        edge: Option<String>,
        report: Box<TaskReport>,
    },
}

/// What a finished recording holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Rollouts recorded.
    pub rollouts: u64,
    /// Messages in the file.
    pub messages: u64,
}

/// An MCAP recording being written.
pub struct Recorder {
    tx: Option<SyncSender<Item>>,
    writer: Option<JoinHandle<anyhow::Result<RecordingSummary>>>,
    path: PathBuf,
    rollouts: AtomicU64,
}

fn write_all(path: &Path, skill: &str, rx: &Receiver<Item>) -> anyhow::Result<RecordingSummary> {
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .context("cannot start the MCAP file")?;
    let (signal_name, signal) = channels::signal_schema();
    let (task_name, task_schema) = channels::task_schema();
    let signal_id = w.add_schema(signal_name, "jsonschema", &signal)?;
    let task_id = w.add_schema(task_name, "jsonschema", &task_schema)?;
    let none = BTreeMap::new();
    // Each robot's signal channels, added as its first rollout with that
    // signal comes.
    let mut robots: BTreeMap<String, [Option<u16>; SIGNALS.len()]> = BTreeMap::new();
    let task_channel = w.add_channel(task_id, channels::TASK_TOPIC, "json", &none)?;
    let start = Instant::now();
    let (mut sequence, mut rollouts) = (0u32, 0u64);
    let mut put =
        |w: &mut mcap::Writer<BufWriter<File>>, channel_id: u16, v: &Value| -> anyhow::Result<()> {
            let t = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
            sequence = sequence.wrapping_add(1);
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, &serde_json::to_vec(v)?)?;
            Ok(())
        };
    for item in rx {
        match item {
            Item::Rollout {
                robot,
                rep,
                rollout,
                task,
                record,
            } => {
                rollouts += 1;
                let robot = robot.unwrap_or_else(|| skill.to_string());
                let mse = record.mse();
                let signals = channels::signals_of(&record);
                let channels = robots.entry(robot.clone()).or_default();
                for ((channel, name), s) in channels.iter_mut().zip(SIGNALS).zip(signals) {
                    let Some(s) = s else { continue };
                    let channel = match channel {
                        Some(c) => c,
                        None => channel.insert(w.add_channel(
                            signal_id,
                            &format!("/{robot}/{name}"),
                            "json",
                            &none,
                        )?),
                    };
                    put(
                        &mut w,
                        *channel,
                        &channels::signal_json(rep, rollout, &task, mse, s),
                    )?;
                }
            }
            Item::Task {
                rep,
                n,
                edge,
                report,
            } => put(
                &mut w,
                task_channel,
                &json!({"rep": rep, "n": n, "edge": edge, "task": report.task.0, "rollouts": report.rollouts,
                        "first_mse": report.first_mse, "best_mse": report.best_mse,
                        "stop": format!("{:?}", report.reason), "delay_s": report.delay.seconds,
                        "delay_source": format!("{:?}", report.delay.source),
                        "model_version": report.version}),
            )?,
        }
    }
    let summary = w.finish().context("cannot finish the MCAP file")?;
    let messages = summary.stats.map_or(0, |s| s.message_count);
    Ok(RecordingSummary { rollouts, messages })
}

impl Recorder {
    /// Starts a recording of `skill` into `path` (the directory is created).
    pub fn create(path: &Path, skill: &str) -> anyhow::Result<Self> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        // Probe the path now, so a bad one fails before the run, not after it.
        File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let (tx, rx) = mpsc::sync_channel(1024);
        let (p, s) = (path.to_path_buf(), skill.to_string());
        let writer = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || write_all(&p, &s, &rx))
            .context("cannot start the recording thread")?;
        Ok(Self {
            tx: Some(tx),
            writer: Some(writer),
            path: path.to_path_buf(),
            rollouts: AtomicU64::new(0),
        })
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records the outcome of repetition `rep`'s `n`-th training task (in process).
    pub fn task(&self, rep: usize, n: usize, report: &TaskReport) {
        self.send(Item::Task {
            rep: Some(rep),
            n,
            edge: None,
            report: Box::new(report.clone()),
        });
    }

    /// Records the outcome of a session's `n`-th consolidated task, learnt on `edge`.
    pub fn session_task(&self, n: usize, edge: &str, report: &TaskReport) {
        self.send(Item::Task {
            rep: None,
            n,
            edge: Some(edge.to_string()),
            report: Box::new(report.clone()),
        });
    }

    fn send(&self, item: Item) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(item);
        }
    }

    /// Wraps `inner` so that every rollout it runs is recorded as repetition
    /// `rep` (`None`: rollouts outside any repetition, e.g. the zero
    /// feed-forward baseline; `rep` is then `null`).
    pub fn runner<'a>(
        &'a self,
        rep: Option<usize>,
        inner: Box<dyn RolloutRunner + Send + 'a>,
    ) -> Box<dyn RolloutRunner + Send + 'a> {
        Box::new(Recording {
            recorder: self,
            robot: None,
            rep,
            inner,
        })
    }

    /// Wraps `inner`, the runner of the edge `edge`, so that every rollout
    /// it runs is recorded on that robot's channels.
    pub fn edge_runner<'a>(
        &'a self,
        edge: &str,
        inner: Box<dyn RolloutRunner + Send + 'a>,
    ) -> Box<dyn RolloutRunner + Send + 'a> {
        Box::new(Recording {
            recorder: self,
            robot: Some(edge.to_string()),
            rep: None,
            inner,
        })
    }

    fn rollout(
        &self,
        robot: Option<&str>,
        rep: Option<usize>,
        task: &Task,
        record: &RolloutRecord,
    ) {
        let rollout = self.rollouts.fetch_add(1, Ordering::Relaxed) + 1;
        self.send(Item::Rollout {
            robot: robot.map(str::to_string),
            rep,
            rollout,
            task: task.0.clone(),
            record: Box::new(record.clone()),
        });
    }

    /// [`Recorder::finish`], then says on stderr what the file holds.
    pub fn finish_and_report(self) -> anyhow::Result<RecordingSummary> {
        let path = self.path.clone();
        let s = self.finish()?;
        eprintln!(
            "recorded {} rollouts ({} messages) into {}",
            s.rollouts,
            s.messages,
            path.display()
        );
        Ok(s)
    }

    /// Writes the rest and the summary; returns what the file holds.
    pub fn finish(mut self) -> anyhow::Result<RecordingSummary> {
        drop(self.tx.take());
        match self.writer.take() {
            Some(h) => h
                .join()
                .map_err(|_| anyhow::anyhow!("the recording thread panicked"))?,
            None => anyhow::bail!("recording already finished"),
        }
    }
}

impl Drop for Recorder {
    /// A run that ends early (an error) still leaves a complete file.
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(h) = self.writer.take() {
            let _ = h.join();
        }
    }
}

struct Recording<'a> {
    recorder: &'a Recorder,
    robot: Option<String>,
    rep: Option<usize>,
    inner: Box<dyn RolloutRunner + Send + 'a>,
}

impl RolloutRunner for Recording<'_> {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let r = self.inner.rollout(task, theta)?;
        self.recorder
            .rollout(self.robot.as_deref(), self.rep, task, &r);
        Ok(r)
    }

    fn rollout_many(&mut self, jobs: &[(Task, Theta)]) -> Vec<Result<RolloutRecord, RunnerError>> {
        let out = self.inner.rollout_many(jobs);
        for ((task, _), r) in jobs.iter().zip(&out) {
            if let Ok(r) = r {
                self.recorder
                    .rollout(self.robot.as_deref(), self.rep, task, r);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_affetto_recording_holds_the_chamber_pressures() {
        use crate::experiment::local::LocalRunner;
        use crate::skills::affetto::affetto_spec;
        use skillmem_robots::robot::affetto::AffettoRobot;

        let dir = std::env::temp_dir().join(format!("skillmem-record-p-{}", std::process::id()));
        let path = dir.join("affetto.mcap");
        let recorder = Recorder::create(&path, "affetto").expect("recorder");
        let spec = affetto_spec(0);
        let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
        let task = Task(vec![0.5, 2.0]);
        let record = {
            let mut runner = recorder.runner(
                Some(0),
                Box::new(LocalRunner::new(AffettoRobot::default(), spec.dmp.clone())),
            );
            runner.rollout(&task, &zero).expect("rollout")
        };
        let p = record.pressure.clone().expect("Affetto senses pressures");
        assert_eq!((p.channels(), p.len()), (12, record.q.len()));
        recorder.finish().expect("finish");
        let bytes = std::fs::read(&path).expect("file");
        let mut pressure = None;
        for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
            let m = m.expect("message");
            if m.channel.topic == "/affetto/pressure" {
                let v: Value = serde_json::from_slice(&m.data).expect("JSON");
                pressure = Some(v["values"].clone());
            }
        }
        let values = pressure.expect("a /affetto/pressure message");
        let chambers = values.as_array().expect("one array per chamber");
        assert_eq!(chambers.len(), 12);
        for (c, ch) in chambers.iter().enumerate() {
            let got: Vec<f64> = ch
                .as_array()
                .expect("samples")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect();
            // (serde_json's default float parser is within an ulp, not exact.)
            assert_eq!(got.len(), p.len());
            for (g, w) in got.iter().zip(p.channel(c)) {
                assert!((g - w).abs() <= 1e-12 * w.abs(), "chamber {c}: {g} vs {w}");
            }
            // PIDF holds the arm against gravity: the chambers are charged.
            assert!(got.iter().any(|&kpa| kpa > 10.0), "chamber {c}: {got:?}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    use crate::experiment::bootstrap::{run_with, BootstrapConfig};
    use crate::experiment::fig7::FIG7;

    #[test]
    fn a_recording_holds_every_rollout_and_task_of_the_run() {
        let dir = std::env::temp_dir().join(format!("skillmem-record-{}", std::process::id()));
        let path = dir.join("fig7.mcap");
        let recorder = Recorder::create(&path, "arm2").expect("recorder");
        let config = BootstrapConfig::new(2, 2, 11);
        let factory = crate::experiment::bootstrap::in_process(&FIG7, &Default::default(), None)
            .expect("arm2");
        let result = run_with(
            &FIG7,
            &config,
            2,
            factory.as_ref(),
            &|_| {},
            &|| {},
            crate::experiment::bootstrap::RunWith {
                recorder: Some(&recorder),
                oracle: None,
            },
        )
        .expect("runs");
        let summary = recorder.finish().expect("finishes");
        // The baseline, the test set after every n, and every ILC rollout.
        let test = (FIG7.skill.test_set)().len() as u64;
        let ilc: u64 = result
            .reps
            .iter()
            .flat_map(|r| &r.tasks)
            .map(|t| t.rollouts as u64)
            .sum();
        let want = test + 2 * test * 3 + ilc;
        assert_eq!(summary.rollouts, want);
        assert_eq!(summary.messages, 4 * want + 4);
        // Read back with the crate's reader: every message parses as JSON.
        let bytes = std::fs::read(&path).expect("file");
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
            let m = m.expect("message");
            let v: Value = serde_json::from_slice(&m.data).expect("JSON");
            assert!(v.get("task").is_some());
            n += 1;
        }
        assert_eq!(n, 4 * want + 4);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

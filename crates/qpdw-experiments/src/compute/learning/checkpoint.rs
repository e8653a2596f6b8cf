//! Training checkpoints that cannot mix or drop data (format 6; formats 4 and 5 are read
//! too), of any [`Checkpointable`] learner: its state is held as a serde value tagged by
//! the learner's kind ([`TaggedLearner`]), so a state is never read as another learner's.
//!
//! A checkpoint records everything that defines its run, the [`RunIdentity`]: the
//! physical parameters and model variant, the whole [`TrainConfig`] (preset, episodes,
//! environment, …), the preset's whole learner configuration and the seed. Beside it are
//! the length of the history and two checksums (64-bit FNV-1a over canonical JSON: keys
//! sorted, shortest round-trip numbers):
//!
//! * `identity_checksum` over the identity: it is computed from the serialized config
//!   types, so a setting added to any of them later is covered without touching this
//!   module;
//! * `checksum` over the whole checkpoint (with this field empty): a history that was
//!   cut, edited or truncated no longer matches.
//!
//! Loading verifies, in order: the size (bounded by the run's episode count), the JSON,
//! the format, the checksums, the identity against the run being resumed (a mismatch
//! names the first differing field, e.g. `params.hip_mass`), the learner state's and
//! the selector's own configuration against the run's spec ([`CheckpointError::Learner`];
//! the learner's kind first), and the
//! history's shape; a repeated key anywhere is refused, and then [`consistency`] holds a
//! checkpoint that passed all that to what a run can write (the counters, and the
//! learner's own [`Checkpointable::check_resumed`]: for the actor-critic its generator
//! state, σ and the settled state). A checkpoint path that is a symbolic link, dangling or
//! not, is refused.
//!
//! FNV-1a detects accidents and careless edits; it is no defence against a deliberate
//! forger, who can recompute it. What keeps a re-signed checkpoint from changing what a
//! run computes is the checks against the run being resumed (identity, learner and
//! selector configuration, reachable σ, counters); a forged history of plausible
//! numbers within those bounds is not detected (docs/reliability.md §5).

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::training::Checkpointable;
use pg_rl::{ActorCritic, ActorCriticConfig, Selector};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::presets::{LearnerSpec, Preset};
use super::run::{SeedRun, TrainConfig};
use crate::infra::io::{self, IoError};

pub mod consistency;

/// The checkpoint format written by this version. Format 3 is format 2 written by the
/// simulator whose event states come from the dense output and whose sines come from
/// `libm` (the same run gives results different at the 1e-10 level, and learning
/// amplifies that): a format-2 checkpoint resumed here would continue with other
/// numerics than it started with, so it is refused. Format 4 is format 3 written by the
/// simulator of model revision 5 (joint-power kinks located as events, W_act to 1e-8,
/// the 1 ms grazing resolution: W_act and c_mt move by up to 2e-4, trajectories by
/// 1e-12), refused for the same reason. Format 5 is format 4 with the learner state as
/// a JSON object (pg-rl's `ActorCritic` as a serde value) instead of JSON inside a JSON
/// string; the numerics are format 4's, so a format-4 checkpoint is read
/// and continues bit for bit. Format 6 is format 5 with the learner state tagged by its
/// kind (`{"kind": "actor-critic", "state": {…}}`, [`TaggedLearner`]), so that any
/// [`Checkpointable`] learner can be checkpointed; formats 4 and 5 hold the actor-critic
/// and are read ([`PREVIOUS_FORMATS`]).
pub const FORMAT: u32 = 6;

/// The formats read besides [`FORMAT`]: format 4, whose learner state is a string holding
/// JSON, and format 5, whose learner state is the actor-critic's object untagged. Their
/// checksum is verified as written; they are then read as format 6.
pub const PREVIOUS_FORMATS: [u32; 2] = [4, 5];

/// The kind the learner state of a format-4 or format-5 checkpoint has (those formats
/// held the actor-critic only).
const UNTAGGED_KIND: &str = <ActorCritic<4> as Checkpointable<4>>::KIND;

/// Largest checkpoint read for a run of `episodes` episodes: 1 MiB plus 1 KiB per
/// episode (a compact episode record is about 300 bytes), so `/dev/zero` or a runaway
/// file cannot exhaust memory.
pub fn read_limit(episodes: usize) -> u64 {
    (1u64 << 20).saturating_add(1024u64.saturating_mul(episodes as u64))
}

/// Everything that defines a training run of one seed (`C`: the learner's configuration).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunIdentity<C = ActorCriticConfig<4>> {
    /// The physical parameters of the model trained on.
    pub params: ModelParams,
    /// The model variant.
    pub variant: Variant,
    /// The training settings (preset, episodes, environment, checkpoint interval).
    pub train: TrainConfig,
    /// The preset's whole learner specification: actor-critic configuration, reward
    /// regularity and selection settings (so a preset whose meaning changed between
    /// versions is caught too).
    pub learner: LearnerSpec<C>,
    /// The seed.
    pub seed: u64,
}

impl RunIdentity {
    /// The identity of training `seed` on `model` with `config` (its preset's spec).
    pub fn new(model: &Model, config: &TrainConfig, seed: u64) -> RunIdentity {
        RunIdentity::with_spec(model, config, config.preset.spec(), seed)
    }
}

impl<C: Serialize> RunIdentity<C> {
    /// The identity of training `seed` of the learner `spec` on `model` with `config`.
    pub fn with_spec(
        model: &Model,
        config: &TrainConfig,
        spec: LearnerSpec<C>,
        seed: u64,
    ) -> RunIdentity<C> {
        RunIdentity {
            params: *model.params(),
            variant: model.variant(),
            train: config.clone(),
            learner: spec,
            seed,
        }
    }

    /// The checksum of the identity (see the module docs).
    pub fn checksum(&self) -> Result<String, CheckpointError> {
        checksum_of(self)
    }
}

/// A learner's state as a checkpoint holds it: its kind ([`Checkpointable::KIND`]) and
/// its serde value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaggedLearner<L> {
    /// The learner's kind (`"actor-critic"`).
    pub kind: String,
    /// The learner's whole state.
    pub state: L,
}

/// A checkpoint: the identity, the learner's state and the history so far (`L`: the
/// learner, the actor-critic by default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct Checkpoint<L: Checkpointable<4> = ActorCritic<4>> {
    /// Always [`FORMAT`].
    pub format: u32,
    /// What run this is.
    pub identity: RunIdentity<L::Config>,
    /// Checksum of `identity`.
    pub identity_checksum: String,
    /// Episodes in `run` (a cut history no longer matches).
    pub history_len: usize,
    /// The learner's whole state, tagged by its kind.
    pub learner: TaggedLearner<L>,
    /// History so far.
    pub run: SeedRun,
    /// The selection state: the evaluations so far and the best controller (presets
    /// with periodic evaluation; `None` otherwise).
    pub selector: Option<Selector<4>>,
    /// Checksum of the whole checkpoint with this field empty.
    pub checksum: String,
}

/// Why a checkpoint could not be used, or why a run refuses to touch checkpoints.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// Reading or writing failed (includes a file over the size limit).
    #[error("checkpoint: {0}")]
    Io(#[from] IoError),
    /// The file is not a complete JSON document of the checkpoint shape (e.g. cut short).
    #[error("checkpoint {path} is damaged or truncated")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// Written by another version.
    #[error(
        "checkpoint {path} has format {found}, this version reads formats 4 to {FORMAT} only: start afresh with --force"
    )]
    Format {
        /// The file.
        path: PathBuf,
        /// The format found (1: before parameters were recorded; 2: before the
        /// simulator's numerics of format 3; 3: before model revision 5's).
        found: u64,
    },
    /// The checksum does not match the content.
    #[error("checkpoint {path} fails its checksum ({what}): it was edited or damaged")]
    Checksum {
        /// The file.
        path: PathBuf,
        /// Which checksum.
        what: &'static str,
    },
    /// The checkpoint belongs to another run.
    #[error("checkpoint {path} is of another run: `{field}` is {checkpoint} there, {run} here")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The first differing field (a JSON path such as `params.hip_mass`).
        field: String,
        /// Its value in the checkpoint.
        checkpoint: String,
        /// Its value in this run.
        run: String,
    },
    /// The learner state or the selection state holds a configuration other than the
    /// run's (the preset's spec, which the identity names): a forged checkpoint whose
    /// checksums were recomputed.
    #[error(
        "checkpoint {path} holds a learner this run does not define: `{field}` is {checkpoint} there, {run} in the run's spec"
    )]
    Learner {
        /// The file.
        path: PathBuf,
        /// The first differing field, as a JSON path in the file (`learner.kind`,
        /// `learner.state.config.alpha_p`, `selector.config.every`, `selector`).
        field: String,
        /// Its value in the checkpoint.
        checkpoint: String,
        /// Its value in the run's spec.
        run: String,
    },
    /// The history is inconsistent with the record.
    #[error("checkpoint {path} has an inconsistent history: {reason}")]
    History {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// `--resume` with no checkpoint of this preset and these seeds.
    #[error("nothing to resume: no checkpoint of preset `{preset}` for these seeds in {dir}")]
    NothingToResume {
        /// The checkpoint directory.
        dir: PathBuf,
        /// The preset.
        preset: &'static str,
    },
    /// A fresh run would overwrite checkpoints.
    #[error(
        "{count} checkpoint(s) of preset `{preset}` for these seeds exist in {dir}: pass --resume to continue them or --force to discard them"
    )]
    Exists {
        /// The checkpoint directory.
        dir: PathBuf,
        /// The preset.
        preset: &'static str,
        /// How many.
        count: usize,
    },
    /// `--resume` and `--force` together.
    #[error("--resume and --force contradict each other: choose one")]
    ResumeAndForce,
    /// The checkpoint passed its checksums but could not have been written by a run
    /// (see [`consistency`]): a forged or corrupted learner state or counter.
    #[error("checkpoint {path} is inconsistent: {reason}")]
    Inconsistent {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the field.
        reason: String,
    },
    /// The checkpoint path is a symbolic link (dangling or not): a run writes its
    /// checkpoints as plain files, so a link is refused rather than followed or taken
    /// for an absent checkpoint.
    #[error(
        "checkpoint {path} is a symbolic link: checkpoints are plain files (remove it, or copy the file it points to in its place)"
    )]
    Symlink {
        /// The link.
        path: PathBuf,
    },
    /// A warm start's source checkpoint holds a learner that carries nothing across
    /// runs ([`Checkpointable::warm_start`] is `None` for its kind).
    #[error("checkpoint {path} holds a learner of kind `{kind}`, which cannot start another run")]
    NoWarmStart {
        /// The file.
        path: PathBuf,
        /// The learner's kind.
        kind: &'static str,
    },
    /// A warm start's source checkpoint is not the one the run records (it changed
    /// since the run started: resuming needs the same source file).
    #[error(
        "checkpoint {path} is not the warm start this run records: its checksum is {found}, the run's `train.init_from.checksum` is {recorded}"
    )]
    SourceChanged {
        /// The file.
        path: PathBuf,
        /// Its checksum now.
        found: String,
        /// The checksum the run records.
        recorded: String,
    },
    /// Serializing a value to JSON failed.
    #[error("checkpoint: cannot serialize: {0}")]
    Serialize(#[source] serde_json::Error),
}

/// Where a seed's checkpoint lives.
pub fn path(dir: &Path, preset: Preset, seed: u64) -> PathBuf {
    dir.join(format!("checkpoint_{}_seed{seed}.json", preset.name()))
}

/// Before a run starts: with `resume`, at least one checkpoint of `preset` for `seeds`
/// must exist in `dir`; without it, existing ones are an error unless `force`, which
/// deletes them (only those of `preset` and `seeds`).
pub fn prepare(
    dir: &Path,
    preset: Preset,
    seeds: &[u64],
    resume: bool,
    force: bool,
) -> Result<(), CheckpointError> {
    if resume && force {
        return Err(CheckpointError::ResumeAndForce);
    }
    let existing: Vec<PathBuf> = seeds
        .iter()
        .map(|&s| path(dir, preset, s))
        .filter(|p| present(p))
        .collect();
    if let Some(link) = existing.iter().find(|p| is_symlink(p)) {
        return Err(CheckpointError::Symlink { path: link.clone() });
    }
    match (resume, existing.is_empty(), force) {
        (true, true, _) => Err(CheckpointError::NothingToResume {
            dir: dir.to_path_buf(),
            preset: preset.name(),
        }),
        (false, false, false) => Err(CheckpointError::Exists {
            dir: dir.to_path_buf(),
            preset: preset.name(),
            count: existing.len(),
        }),
        (false, false, true) => {
            for p in &existing {
                std::fs::remove_file(p).map_err(|source| IoError::Io {
                    path: p.clone(),
                    source,
                })?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

impl<L: Checkpointable<4>> Checkpoint<L> {
    /// A checkpoint of `run` for `identity` with the learner state `learner`.
    pub fn new(
        identity: RunIdentity<L::Config>,
        learner: L,
        run: SeedRun,
        selector: Option<Selector<4>>,
    ) -> Result<Checkpoint<L>, CheckpointError> {
        let mut cp = Checkpoint {
            format: FORMAT,
            identity_checksum: identity.checksum()?,
            identity,
            history_len: run.episodes.len(),
            learner: TaggedLearner {
                kind: L::KIND.to_owned(),
                state: learner,
            },
            run,
            selector,
            checksum: String::new(),
        };
        cp.checksum = checksum_of(&cp)?;
        Ok(cp)
    }

    /// Writes the checkpoint atomically (compact JSON).
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let bytes = serde_json::to_vec(self).map_err(CheckpointError::Serialize)?;
        Ok(io::write_bytes_atomic(path, &bytes)?)
    }

    /// Reads and verifies the checkpoint at `path` for the run `expected` (see the
    /// module docs for what is checked).
    pub fn load(
        path: &Path,
        expected: &RunIdentity<L::Config>,
    ) -> Result<Checkpoint<L>, CheckpointError> {
        let cp = Self::read(path, read_limit(expected.train.episodes))?;
        cp.verify(path, expected)?;
        Ok(cp)
    }

    /// Reads and verifies the checkpoint at `path` of any run (a warm start's source):
    /// everything [`load`](Self::load) checks, the identity held to itself instead of
    /// to a run being resumed (its checksums, its learner and selector against its own
    /// spec, its history, [`consistency`]). Read up to the limit of the longest run
    /// ([`read_limit`] of [`MAX_EPISODES`](crate::limits::MAX_EPISODES)).
    pub fn load_any(path: &Path) -> Result<Checkpoint<L>, CheckpointError> {
        let cp = Self::read(path, read_limit(crate::limits::MAX_EPISODES))?;
        let own = cp.identity.clone();
        cp.verify(path, &own)?;
        Ok(cp)
    }

    /// The checkpoint at `path` parsed (symbolic link, size, UTF-8, repeated keys,
    /// format, learner kind), older formats upgraded; nothing verified yet.
    fn read(path: &Path, limit: u64) -> Result<Checkpoint<L>, CheckpointError> {
        if is_symlink(path) {
            return Err(CheckpointError::Symlink {
                path: path.to_path_buf(),
            });
        }
        let bytes = io::read_bytes_limited(path, limit)?;
        let corrupt = |source| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            source,
        };
        // A repeated key would be read as its last value, unseen by the checksum of the
        // parsed value.
        std::str::from_utf8(&bytes)
            .map_err(|e| serde::de::Error::custom(format!("not UTF-8 ({e})")))
            .and_then(io::validate_unique_keys)
            .map_err(corrupt)?;
        let mut value: Value = serde_json::from_slice(&bytes).map_err(corrupt)?;
        let found = value.get("format").and_then(Value::as_u64).unwrap_or(1);
        let previous = PREVIOUS_FORMATS.iter().any(|&f| u64::from(f) == found);
        if found != u64::from(FORMAT) && !previous {
            return Err(CheckpointError::Format {
                path: path.to_path_buf(),
                found,
            });
        }
        if previous {
            upgrade(&mut value, found, path)?;
        }
        check_kind::<L>(&value, path)?;
        let mut cp: Checkpoint<L> = serde_json::from_value(value).map_err(corrupt)?;
        if previous {
            // The older format's checksum was verified over the file as written.
            cp.checksum = String::new();
            cp.checksum = checksum_of(&cp)?;
        }
        Ok(cp)
    }

    fn verify(
        &self,
        path: &Path,
        expected: &RunIdentity<L::Config>,
    ) -> Result<(), CheckpointError> {
        let bad_sum = |what| CheckpointError::Checksum {
            path: path.to_path_buf(),
            what,
        };
        let mut blank = self.clone();
        blank.checksum = String::new();
        if checksum_of(&blank)? != self.checksum {
            return Err(bad_sum("checksum"));
        }
        if self.identity.checksum()? != self.identity_checksum {
            return Err(bad_sum("identity_checksum"));
        }
        if let Some((field, checkpoint, run)) =
            identity_difference(&to_value(&self.identity)?, &to_value(expected)?)
        {
            return Err(CheckpointError::Mismatch {
                path: path.to_path_buf(),
                field,
                checkpoint,
                run,
            });
        }
        self.verify_learner(path, &expected.learner)?;
        self.verify_history(path)?;
        consistency::validate(self, path)
    }

    /// The learner's configuration and the selector's are the run's spec (whose
    /// steering options are checked against a fresh run's bounds first; the training
    /// runs check the learner's own options before they load a checkpoint): a checkpoint
    /// carries its own copies, which the checksums do not protect against a deliberate
    /// edit.
    fn verify_learner(
        &self,
        path: &Path,
        spec: &LearnerSpec<L::Config>,
    ) -> Result<(), CheckpointError> {
        spec.validate_steering()
            .map_err(|e| CheckpointError::Inconsistent {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        let differs = |(field, checkpoint, run)| CheckpointError::Learner {
            path: path.to_path_buf(),
            field,
            checkpoint,
            run,
        };
        let ours = to_value(&self.learner.state.config())?;
        let theirs = to_value(&spec.learner)?;
        if let Some(d) = first_difference(&ours, &theirs, "learner.state.config") {
            return Err(differs(d));
        }
        let selection = self.selector.as_ref().map(|s| *s.config());
        let (a, b) = (to_value(&selection)?, to_value(&spec.selection)?);
        let field = if selection.is_some() && spec.selection.is_some() {
            "selector.config"
        } else {
            "selector"
        };
        match first_difference(&a, &b, field) {
            Some(d) => Err(differs(d)),
            None => Ok(()),
        }
    }

    fn verify_history(&self, path: &Path) -> Result<(), CheckpointError> {
        let bad = |reason: String| {
            Err(CheckpointError::History {
                path: path.to_path_buf(),
                reason,
            })
        };
        let run = &self.run;
        let n = run.episodes.len();
        if n != self.history_len {
            return bad(format!(
                "{n} episodes, history_len says {}",
                self.history_len
            ));
        }
        if n > self.identity.train.episodes {
            return bad(format!(
                "{n} episodes, more than the run's {}",
                self.identity.train.episodes
            ));
        }
        if run.seed != self.identity.seed || run.preset != self.identity.train.preset {
            return bad(format!(
                "the history is of seed {} / preset `{}`",
                run.seed,
                run.preset.name()
            ));
        }
        if let Some((i, e)) = run
            .episodes
            .iter()
            .enumerate()
            .find(|(i, e)| e.episode != *i)
        {
            return bad(format!("entry {i} is numbered episode {}", e.episode));
        }
        if run.numerical_failures > n {
            return bad(format!(
                "{} numerical failures in {n} episodes",
                run.numerical_failures
            ));
        }
        Ok(())
    }
}

/// A format-4 or format-5 checkpoint as format 6: its whole checksum verified over the
/// file as written, then (format 4) the learner string parsed into the object it holds,
/// and the actor-critic's state tagged with its kind.
fn upgrade(value: &mut Value, found: u64, path: &Path) -> Result<(), CheckpointError> {
    let mut blank = value.clone();
    let written = match blank.get_mut("checksum") {
        Some(c) => std::mem::replace(c, Value::String(String::new())),
        None => Value::Null,
    };
    if Value::String(checksum_of(&blank)?) != written {
        return Err(CheckpointError::Checksum {
            path: path.to_path_buf(),
            what: "checksum",
        });
    }
    let corrupt = |why: &str| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        source: serde::de::Error::custom(why),
    };
    let state = match (found, value.get("learner")) {
        (4, Some(Value::String(text))) => {
            serde_json::from_str(text).map_err(|source| CheckpointError::Corrupt {
                path: path.to_path_buf(),
                source,
            })?
        }
        (4, _) => {
            return Err(corrupt(
                "a format-4 checkpoint holds its learner as a string",
            ));
        }
        (_, Some(object @ Value::Object(_))) => object.clone(),
        _ => {
            return Err(corrupt(
                "a format-5 checkpoint holds its learner as an object",
            ));
        }
    };
    value["learner"] = serde_json::json!({"kind": UNTAGGED_KIND, "state": state});
    value["format"] = Value::from(FORMAT);
    Ok(())
}

/// The checkpoint's learner is of the kind `L` (before its state is read as `L`'s).
fn check_kind<L: Checkpointable<4>>(value: &Value, path: &Path) -> Result<(), CheckpointError> {
    let found = value.get("learner").and_then(|l| l.get("kind"));
    if found.and_then(Value::as_str) == Some(L::KIND) {
        return Ok(());
    }
    Err(CheckpointError::Learner {
        path: path.to_path_buf(),
        field: "learner.kind".to_owned(),
        checkpoint: show(found),
        run: Value::String(L::KIND.to_owned()).to_string(),
    })
}

/// Whether something is at `path`, a dangling symbolic link included (which
/// `Path::exists` would call absent, silently restarting the seed).
pub fn present(path: &Path) -> bool {
    path.symlink_metadata().is_ok()
}

/// Whether `path` is a symbolic link (dangling or not).
pub fn is_symlink(path: &Path) -> bool {
    path.symlink_metadata()
        .is_ok_and(|m| m.file_type().is_symlink())
}

fn to_value<T: Serialize>(x: &T) -> Result<Value, CheckpointError> {
    serde_json::to_value(x).map_err(CheckpointError::Serialize)
}

/// `fnv1a64:` and 16 hex digits of the FNV-1a hash of `x`'s canonical JSON.
fn checksum_of<T: Serialize>(x: &T) -> Result<String, CheckpointError> {
    let mut text = String::new();
    canonical(&to_value(x)?, &mut text);
    Ok(format!("fnv1a64:{:016x}", fnv1a64(text.as_bytes())))
}

/// 64-bit FNV-1a (offset basis and prime of the reference definition).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Canonical JSON: object keys sorted, no whitespace, serde_json's shortest round-trip
/// numbers (independent of whether serde_json keeps insertion order).
fn canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                canonical(&map[k], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                canonical(item, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// The first difference of two identities, looking at what a user sets first (seed,
/// training settings with the preset, parameters, variant) before what follows from them
/// (the preset's learner configuration), then at anything else.
fn identity_difference(a: &Value, b: &Value) -> Option<(String, String, String)> {
    const ORDER: [&str; 5] = ["seed", "train", "params", "variant", "learner"];
    ORDER
        .iter()
        .find_map(|&k| match (a.get(k), b.get(k)) {
            (Some(p), Some(q)) => first_difference(p, q, k),
            (None, None) => None,
            (p, q) => Some((k.to_string(), show(p), show(q))),
        })
        .or_else(|| first_difference(a, b, ""))
}

/// The first leaf (in key order) where `a` and `b` differ: its path and both values.
fn first_difference(a: &Value, b: &Value, at: &str) -> Option<(String, String, String)> {
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(p), Some(q)) => first_difference(p, q, &join(k)),
                (p, q) => Some((join(k), show(p), show(q))),
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some((at.to_string(), a.to_string(), b.to_string())),
    }
}

fn show(v: Option<&Value>) -> String {
    v.map_or_else(|| "absent".to_string(), Value::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A run of 6 episodes killed during episode 5 (its last checkpoint: episode 4), the
    /// checkpoint rewritten as format `format` (4 or 5) wrote it (format 4: the learner
    /// as a JSON string; format 5: the learner's object untagged; the checksums of that
    /// file), and the same run uninterrupted.
    fn old_checkpoint(
        format: u32,
        name: &str,
    ) -> (PathBuf, PathBuf, crate::compute::learning::SeedRun) {
        use crate::compute::learning::{self, TrainConfig};
        let dir = std::env::temp_dir().join(format!("qpdw-format4-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let model = learning::knee_free(&ModelParams::default()).unwrap();
        let config = TrainConfig {
            preset: Preset::Recommended,
            episodes: 6,
            checkpoint_every: 2,
            ..TrainConfig::default()
        };
        let fresh = learning::train_seed(&model, &config, 3, None, &|| {}).unwrap();
        let count = std::sync::atomic::AtomicUsize::new(0);
        let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            learning::train_seed(&model, &config, 3, Some(&dir), &|| {
                if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == 5 {
                    panic!("simulated kill");
                }
            })
        }));
        assert!(killed.is_err());
        let file = path(&dir, config.preset, 3);
        let mut v: Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
        assert_eq!(v["format"], json!(FORMAT));
        assert_eq!(
            v["learner"]["kind"],
            json!("actor-critic"),
            "format 6 tags the learner"
        );
        let state = v["learner"]["state"].clone();
        assert!(state.is_object());
        v["format"] = json!(format);
        v["learner"] = match format {
            4 => Value::String(state.to_string()),
            _ => state,
        };
        v["checksum"] = json!("");
        v["checksum"] = Value::String(checksum_of(&v).unwrap());
        std::fs::write(&file, serde_json::to_vec(&v).unwrap()).unwrap();
        (dir, file, fresh)
    }

    #[test]
    fn format_4_and_5_checkpoints_resume_bit_for_bit() {
        for format in PREVIOUS_FORMATS {
            resumes_bit_for_bit(format);
        }
    }

    fn resumes_bit_for_bit(format: u32) {
        use crate::compute::learning::{self, TrainConfig};
        let (dir, _, fresh) = old_checkpoint(format, "resume");
        let model = learning::knee_free(&ModelParams::default()).unwrap();
        let config = TrainConfig {
            preset: Preset::Recommended,
            episodes: 6,
            checkpoint_every: 2,
            ..TrainConfig::default()
        };
        let resumed = learning::train_seed(&model, &config, 3, Some(&dir), &|| {}).unwrap();
        assert_eq!(resumed, fresh, "format {format}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_format_4_checkpoint_is_held_to_its_own_checksum() {
        let (dir, file, _) = old_checkpoint(4, "edited");
        let mut v: Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
        let text = v["learner"]
            .as_str()
            .unwrap()
            .replace("\"episodes\":4", "\"episodes\":3");
        assert_ne!(
            Value::String(text.clone()),
            v["learner"],
            "the edit applies"
        );
        v["learner"] = Value::String(text);
        std::fs::write(&file, serde_json::to_vec(&v).unwrap()).unwrap();
        let model = crate::compute::learning::knee_free(&ModelParams::default()).unwrap();
        let config = crate::compute::learning::TrainConfig {
            preset: Preset::Recommended,
            episodes: 6,
            checkpoint_every: 2,
            ..Default::default()
        };
        let err = Checkpoint::<ActorCritic<4>>::load(&file, &RunIdentity::new(&model, &config, 3))
            .unwrap_err();
        assert!(
            matches!(
                err,
                CheckpointError::Checksum {
                    what: "checksum",
                    ..
                }
            ),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn fnv1a64_matches_the_reference_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn canonical_json_ignores_key_order() {
        let (mut a, mut b) = (String::new(), String::new());
        canonical(&json!({"b": 1, "a": [1.5, {"y": 2, "x": 3}]}), &mut a);
        canonical(&json!({"a": [1.5, {"x": 3, "y": 2}], "b": 1}), &mut b);
        assert_eq!(a, b);
        assert_eq!(a, r#"{"a":[1.5,{"x":3,"y":2}],"b":1}"#);
    }

    #[test]
    fn the_first_difference_is_named_by_its_path() {
        let a = json!({"params": {"hip_mass": 4.0, "slope": 0.03}, "seed": 1});
        let b = json!({"params": {"hip_mass": 5.0, "slope": 0.03}, "seed": 1});
        assert_eq!(
            first_difference(&a, &b, ""),
            Some(("params.hip_mass".into(), "4.0".into(), "5.0".into()))
        );
        assert_eq!(first_difference(&a, &a, ""), None);
        // The preset is named rather than the learner settings that follow from it.
        let x = json!({"learner": {"alpha_p": 0.15}, "train": {"preset": "recommended"}});
        let y = json!({"learner": {"alpha_p": 0.01}, "train": {"preset": "paper"}});
        assert_eq!(
            identity_difference(&x, &y).map(|d| d.0),
            Some("train.preset".into())
        );
        let c = json!({"params": {"hip_mass": 4.0, "slope": 0.03}});
        assert_eq!(
            first_difference(&a, &c, "").map(|d| d.0),
            Some("seed".into())
        );
    }
}

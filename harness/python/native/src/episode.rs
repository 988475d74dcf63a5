//! Where the Python environments' episodes come from: the trainer's episode distribution
//! ([`caev_train::episodes::draw_episode`] over a [`CaevEnvConfig`]), one seeded stream per
//! environment, and the episodes a `reset(options=…)` forces. The FMU environment
//! (`SecureCaev-v0`) and the batched one both draw through [`Episodes`], so one seed gives the
//! same episodes in both and in the trainer.

use caev_core::leader::LeaderProfile;
use caev_train::config::CaevEnvConfig;
use caev_train::episodes::{draw_episode, EpisodeSpec, PlantVariation};
use caev_train::rng::Stream;
use serde_json::Value;

/// The options `reset(options=…)` accepts: a step attack (`delta_a` [m/s²], `delta_i` [A],
/// `onset` [s]; missing ones 0) on the drawn leader and start, or a whole `episode`.
pub const OPTIONS: [&str; 4] = ["delta_a", "delta_i", "onset", "episode"];

/// The fields of [`CaevEnvConfig`] that are the trainer's policy structure or budget, not the
/// episode distribution; the Python environments' action is u_RL itself and their episode
/// length and sample time are their own arguments.
const NOT_EPISODE_FIELDS: [&str; 7] =
    ["structure", "base", "observation", "gate", "episodes", "episode_steps", "sample_time"];

/// The episode distribution from the JSON object of [`CaevEnvConfig`] fields `text` (the
/// `[env]` table of a training configuration), for episodes of `steps` agent samples of
/// `sample_time` seconds.
pub fn config(text: &str, steps: usize, sample_time: f64) -> Result<CaevEnvConfig, String> {
    let value: Value = serde_json::from_str(text)
        .map_err(|e| format!("episodes: not a JSON object of numbers and lists: {e}"))?;
    if let Some(obj) = value.as_object() {
        if let Some(k) = obj.keys().find(|k| NOT_EPISODE_FIELDS.contains(&k.as_str())) {
            return Err(format!(
                "episodes: `{k}` is the trainer's, not part of the episode distribution (the \
                 environment's action is u_RL; its length is max_episode_steps, its sample \
                 time defender.sample_time)"
            ));
        }
    }
    let mut c: CaevEnvConfig = serde_json::from_value(value).map_err(|e| format!("episodes: {e}"))?;
    c.episode_steps = steps;
    c.sample_time = sample_time;
    // The trainer's checks, but its leaders may also be the constant leader here (a start
    // value of the FMU environment; its episodes start at 0 s, it has no cycle to start in).
    let leaders = std::mem::replace(&mut c.leaders, vec![LeaderProfile::Us06]);
    c.validate().map_err(|e| e.to_string())?;
    c.leaders = leaders;
    // What the environments do not run: the trainer's plant–model mismatch, sensor noise and
    // attacks on further channels. Refused, never drawn and then ignored.
    let trainer_only =
        [("mismatch", c.mismatch), ("noise_max", c.noise_max), ("p_extra_surface", c.p_extra_surface)];
    if let Some((name, v)) = trainer_only.iter().find(|(_, v)| *v != 0.0) {
        return Err(format!(
            "episodes.{name} = {v}: the environments run the exact model without noise and attack \
             delta_a and delta_i only (0 here); the trainer's `caev train` draws such episodes"
        ));
    }
    if c.leaders.is_empty() {
        return Err("episodes.leaders: give at least one leader".into());
    }
    if c.leaders.contains(&LeaderProfile::External) {
        return Err(
            "episodes.leaders: `external` is not a built-in leader (us06, udds, hwfet, constant)".into()
        );
    }
    Ok(c)
}

/// Stream of one environment: seeded by `reset(seed=s)` with `s`, drawn from on every reset.
#[derive(Debug, Clone)]
pub struct Episodes {
    pub config: CaevEnvConfig,
    rng: Stream,
}

impl Episodes {
    pub fn new(config: CaevEnvConfig, seed: u64) -> Episodes {
        Episodes { config, rng: Stream::from_u64(seed) }
    }
    pub fn seed(&mut self, seed: u64) {
        self.rng = Stream::from_u64(seed);
    }
    /// The next episode: drawn, then replaced by what `options` forces (a JSON object, or
    /// none). The draw happens in any case, so forcing one episode leaves the later ones as
    /// they would have been.
    pub fn next(&mut self, options: Option<&Value>) -> Result<EpisodeSpec, String> {
        let drawn = draw_episode(&mut self.rng, &self.config);
        match options {
            None => Ok(drawn),
            Some(o) => forced(drawn, o),
        }
    }
}

fn number(o: &serde_json::Map<String, Value>, k: &str) -> Result<f64, String> {
    match o.get(k) {
        None => Ok(0.0),
        Some(v) => {
            let x = v.as_f64().ok_or_else(|| format!("reset(options=...): {k} = {v} must be a number"))?;
            if !x.is_finite() || (k == "onset" && x < 0.0) {
                let more = if k == "onset" { " and >= 0" } else { "" };
                return Err(format!("reset(options=...): {k} = {x} must be finite{more}"));
            }
            Ok(x)
        }
    }
}

/// `drawn` with what `options` forces.
pub fn forced(drawn: EpisodeSpec, options: &Value) -> Result<EpisodeSpec, String> {
    let o = options.as_object().ok_or("reset(options=...): must be a dict")?;
    if let Some(k) = o.keys().find(|k| !OPTIONS.contains(&k.as_str())) {
        return Err(format!("reset(options=...): unknown option '{k}' (allowed: {})", OPTIONS.join(", ")));
    }
    if let Some(e) = o.get("episode") {
        if o.len() > 1 {
            return Err("reset(options=...): `episode` replaces the whole episode; give it alone".into());
        }
        return episode(e);
    }
    if o.is_empty() {
        return Ok(drawn);
    }
    let (da, di, onset) = (number(o, "delta_a")?, number(o, "delta_i")?, number(o, "onset")?);
    let mut s = EpisodeSpec::steps(da, di, onset, drawn.time_offset);
    s.leader = drawn.leader;
    Ok(s)
}

/// An episode given whole (the trainer's episode format: `{"leader": "us06", "time_offset":
/// 0, "attack": {"delta_a": [{"kind": "ramp", …}], "delta_i": []}}`), checked.
pub fn episode(v: &Value) -> Result<EpisodeSpec, String> {
    let s: EpisodeSpec =
        serde_json::from_value(v.clone()).map_err(|e| format!("reset(options=...): episode: {e}"))?;
    if s.leader == LeaderProfile::External {
        return Err("reset(options=...): episode.leader: `external` needs the caller's w_c, a_c".into());
    }
    if !(s.time_offset.is_finite() && s.time_offset >= 0.0) {
        return Err(format!("reset(options=...): episode.time_offset = {} must be >= 0", s.time_offset));
    }
    s.attack.validate().map_err(|e| format!("reset(options=...): episode: {e}"))?;
    let a = &s.attack;
    let others = [
        ("delta_w", &a.delta_w),
        ("delta_v", &a.delta_v),
        ("delta_kp", &a.delta_kp),
        ("delta_kd", &a.delta_kd),
        ("delta_h", &a.delta_h),
        ("loss", &a.loss),
        ("delay", &a.delay),
    ];
    if let Some((name, _)) = others.iter().find(|(_, p)| !p.is_empty()) {
        return Err(format!(
            "reset(options=...): episode.attack.{name}: the environments drive the attack inputs \
             delta_a and delta_i only (the trainer's episodes attack those two)"
        ));
    }
    let exact = PlantVariation::default();
    if s.speed != 0.0 || s.noise != 0.0 || s.plant != exact {
        return Err(format!(
            "reset(options=...): episode: speed = {}, noise = {}, plant = {:?}: the environments \
             run the drive cycles at their own speed on the exact model without noise (speed 0, \
             noise 0, the exact plant); the trainer's `caev train` draws such episodes",
            s.speed, s.noise, s.plant
        ));
    }
    Ok(s)
}

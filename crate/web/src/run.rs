//! [`Run`]: one agent on one episode of a [`World`], stepped from the page. The agent is an
//! exported policy ([`WebPolicy`]) or a built-in one (`shortest-path`, `random`,
//! `random-oracle-stop`). After every step the policy "thinks" on the new observation, so the
//! panels show the depth, the spectrogram and the action probabilities that the next action
//! will be chosen from.

use crate::policy::WebPolicy;
use crate::world::World;
use crate::{js_error, timing};
use sasavan_policy::PolicyRunner;
use sasavan_sim::agents::{builtin_agent, Agent};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, Observation, SensorNoise, StepInfo};
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_sim::report::{EvalEpisode, EvalReport, EvalStep};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::Action;
use serde_json::json;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

enum Driver {
    Policy {
        runner: Rc<RefCell<PolicyRunner>>,
        greedy: bool,
        rng: Pcg32,
        state: Vec<f32>,
    },
    Builtin(Box<dyn Agent + Send>),
    /// The visitor at the keyboard: each action comes from [`Run::act`].
    ByHand,
}

/// What the agent decided at the current observation.
#[derive(Clone, Default)]
struct Decision {
    action: Option<Action>,
    probs: Option<[f32; 4]>,
    value: Option<f32>,
    location: Option<[f32; 3]>,
    next_state: Vec<f32>,
    policy_ms: f64,
}

/// Values quantised to bytes over their own range, for the timeline's panels (a picture's worth
/// of precision: 1/255 of the range).
#[derive(Clone)]
struct Quantised {
    lo: f32,
    hi: f32,
    data: Vec<u8>,
}

impl Quantised {
    fn new(values: &[f32]) -> Quantised {
        let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (0.0, 0.0) };
        let span = hi - lo;
        let data = values
            .iter()
            .map(|&v| if span > 0.0 { (((v - lo) / span) * 255.0).round().clamp(0.0, 255.0) as u8 } else { 0 })
            .collect();
        Quantised { lo, hi, data }
    }

    fn values(&self) -> Vec<f32> {
        let span = self.hi - self.lo;
        self.data.iter().map(|&q| self.lo + span * f32::from(q) / 255.0).collect()
    }
}

/// What the panels showed at one step: the frame and the observation.
struct Snapshot {
    frame: String,
    depth: Quantised,
    spectrogram: Quantised,
}

#[wasm_bindgen]
pub struct Run {
    env: AudioGoalEnv,
    driver: Driver,
    observation: Observation,
    info: StepInfo,
    decision: Decision,
    trajectory: Vec<[f32; 2]>,
    metrics: Option<EpisodeMetrics>,
    last_reward: f32,
    last_action: Option<Action>,
    env_ms: f64,
    reset_ms: f64,
    policy_ms_total: f64,
    env_ms_total: f64,
    steps: u32,
    /// The sound this run's episode plays (a library name).
    sound: Option<String>,
    /// Step by step, once [`Run::keep_history`] is called (the runs on screen, for the timeline;
    /// batch runs keep none). About 8 KB a step.
    history: Option<Vec<Snapshot>>,
    /// The step of `history[0]`.
    history_from: u32,
    /// Every step as `sasavan-train eval --out` records it (about 50 bytes a step), for
    /// [`Run::report_json`].
    records: Vec<EvalStep>,
    /// The episode: its index in the world's dataset, id, scene and goal on the floor.
    episode: (u32, String, String, [f32; 2]),
}

fn softmax(logits: &[f32]) -> [f32; 4] {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut p = [0.0f32; 4];
    let mut sum = 0.0;
    for (o, &l) in p.iter_mut().zip(logits) {
        *o = (l - m).exp();
        sum += *o;
    }
    for o in &mut p {
        *o /= sum;
    }
    p
}

impl Run {
    fn build(
        world: &World,
        episode: u32,
        sound: Option<String>,
        mut config: EnvConfig,
        driver: Driver,
    ) -> Result<Run, JsError> {
        world.noise.get().apply(&mut config);
        let mut ep = world.episode(episode)?.episode.clone();
        if let Some(name) = sound.filter(|s| !s.is_empty()) {
            if ep.info.sound.as_deref() != Some(name.as_str()) {
                ep.info.sound_variant = Some(0);
            }
            ep.info.sound = Some(name);
        }
        if let Some(name) = &ep.info.sound {
            world.sounds.check(name).map_err(|e| JsError::new(&e))?;
        }
        let t = timing::now_ms();
        let library = world.sounds.library();
        let sound = ep.info.sound.clone();
        let goal = ep.goals.first().map_or([0.0; 2], |g| [g.position[0], g.position[2]]);
        let identity = (episode, ep.episode_id.clone(), ep.scene_id.clone(), goal);
        let mut env = AudioGoalEnv::with_library(vec![world.scene.clone()], library, &[ep], config, &world.file)
            .map_err(js_error)?;
        let (observation, info) = env.reset_to(0);
        let reset_ms = timing::now_ms() - t;
        let start = world.scene.nav.position(info.pose.node);
        let mut run = Run {
            env,
            driver,
            observation,
            info,
            decision: Decision::default(),
            trajectory: vec![[start.x, start.y]],
            metrics: None,
            last_reward: 0.0,
            last_action: None,
            env_ms: 0.0,
            reset_ms,
            policy_ms_total: 0.0,
            env_ms_total: 0.0,
            steps: 0,
            sound,
            history: None,
            history_from: 0,
            records: Vec::new(),
            episode: identity,
        };
        if let Driver::Builtin(agent) = &mut run.driver {
            agent.reset();
        }
        run.think()?;
        Ok(run)
    }

    fn snapshot(&mut self) {
        if self.history.is_some() {
            let snapshot = Snapshot {
                frame: self.frame_json(),
                depth: Quantised::new(&self.observation.depth.data),
                spectrogram: Quantised::new(&self.observation.spectrogram.data),
            };
            if let Some(h) = &mut self.history {
                h.push(snapshot);
            }
        }
    }

    fn snapshot_at(&self, step: u32) -> Result<&Snapshot, JsError> {
        let history = self.history.as_ref().ok_or_else(|| JsError::new("this run keeps no history (keep_history)"))?;
        history
            .get(step.saturating_sub(self.history_from) as usize)
            .or(history.last())
            .ok_or_else(|| JsError::new("empty history"))
    }

    /// The episode's metrics once it has ended.
    pub(crate) fn metrics(&self) -> Option<EpisodeMetrics> {
        self.metrics
    }

    /// The sound the episode plays (a library name).
    pub(crate) fn sound_name(&self) -> Option<&str> {
        self.sound.as_deref()
    }

    /// [`Run::report_json`]'s report (an error message when the run has not finished).
    pub(crate) fn report(
        &self,
        policy: &str,
        source: &str,
        sounds: &str,
        deterministic: bool,
    ) -> Result<EvalReport, String> {
        let metrics = self.metrics.ok_or("the run has not finished: export it at its end")?;
        let p = self.env.current_scene().nav.position(self.info.pose.node);
        let (episode_index, episode_id, scene_id, goal_position) = self.episode.clone();
        let record = EvalEpisode {
            episode_index,
            episode_id,
            scene_id,
            sound: self.sound.clone(),
            metrics,
            steps: self.records.clone(),
            final_position: [p.x, p.y],
            goal_position,
            waypoints: Vec::new(),
        };
        let mut report = EvalReport::from_records(policy.to_string(), source.to_string(), deterministic, vec![record]);
        report.sounds = sounds.to_string();
        report.noise = SensorNoise::of_config(self.env.config());
        Ok(report)
    }

    fn think(&mut self) -> Result<(), JsError> {
        let t = timing::now_ms();
        self.decision = match &mut self.driver {
            Driver::Policy { runner, greedy, rng, state } => {
                let out = runner
                    .borrow_mut()
                    .step(&self.observation.depth.data, &self.observation.spectrogram.data, state)
                    .map_err(js_error)?;
                let probs = softmax(out.logits_of(0));
                let action_id = if *greedy {
                    out.argmax_action(0)
                } else {
                    let u = rng.next_f32();
                    let mut acc = 0.0;
                    let mut chosen = 3;
                    for (i, p) in probs.iter().enumerate() {
                        acc += p;
                        if u < acc {
                            chosen = i as u32;
                            break;
                        }
                    }
                    chosen
                };
                Decision {
                    action: Action::from_id(action_id),
                    probs: Some(probs),
                    value: out.value.first().copied(),
                    location: (out.location.len() >= 3).then(|| [out.location[0], out.location[1], out.location[2]]),
                    next_state: out.gru_state,
                    policy_ms: 0.0,
                }
            }
            Driver::Builtin(agent) => {
                Decision { action: Some(agent.act(&self.observation, &self.info)), ..Decision::default() }
            }
            // No decision until a key is pressed.
            Driver::ByHand => Decision::default(),
        };
        self.decision.policy_ms = timing::now_ms() - t;
        self.policy_ms_total += self.decision.policy_ms;
        Ok(())
    }
}

#[wasm_bindgen]
impl Run {
    /// `policy` on episode `episode` of `world`, with `sound` (a library name; empty keeps
    /// the episode's own). `greedy` takes the most probable action, otherwise it samples with
    /// `seed`.
    pub fn with_policy(
        world: &World,
        episode: u32,
        sound: Option<String>,
        policy: &WebPolicy,
        greedy: bool,
        seed: u64,
    ) -> Result<Run, JsError> {
        let state = policy.runner.borrow().initial_state(1);
        let driver = Driver::Policy { runner: policy.runner.clone(), greedy, rng: Pcg32::new(seed, 0x7e6), state };
        Run::build(world, episode, sound, policy.env_config.clone(), driver)
    }

    /// A built-in agent: `shortest-path` (the oracle), `random` or `random-oracle-stop`.
    pub fn with_agent(
        world: &World,
        episode: u32,
        sound: Option<String>,
        agent: &str,
        seed: u64,
    ) -> Result<Run, JsError> {
        let config = EnvConfig::default();
        let a = builtin_agent(agent, seed, config.success_distance_m).ok_or_else(|| {
            JsError::new(&format!("unknown agent \"{agent}\" (shortest-path, random, random-oracle-stop)"))
        })?;
        Run::build(world, episode, sound, config, Driver::Builtin(a))
    }

    /// The visitor walking the episode by hand ([`Run::act`]), on the standard task (the same
    /// env config, metrics and step limit the built-in agents are scored on).
    pub fn by_hand(world: &World, episode: u32, sound: Option<String>) -> Result<Run, JsError> {
        Run::build(world, episode, sound, EnvConfig::default(), Driver::ByHand)
    }

    /// Whether this run waits for [`Run::act`] (a by-hand run) instead of deciding itself.
    pub fn by_hand_run(&self) -> bool {
        matches!(self.driver, Driver::ByHand)
    }

    /// Takes `action` (`STOP`, `MOVE_FORWARD`, `TURN_LEFT`, `TURN_RIGHT`) in a by-hand run and
    /// returns the new [`Run::frame_json`]; the metrics come with the frame of the STOP (or
    /// of the step limit). An error for any other run or action name.
    pub fn act(&mut self, action: &str) -> Result<String, JsError> {
        if !self.by_hand_run() {
            return Err(JsError::new("act: only a by-hand run takes its actions from the page"));
        }
        let action = Action::ALL.into_iter().find(|a| a.name() == action).ok_or_else(|| {
            JsError::new(&format!("act: unknown action \"{action}\" (STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT)"))
        })?;
        self.decision.action = Some(action);
        self.step()
    }

    pub fn done(&self) -> bool {
        self.metrics.is_some()
    }

    /// Takes the decided action; returns [`Run::frame_json`] of the new state. A finished run
    /// stays finished, and a by-hand run with no key pressed stays where it is.
    pub fn step(&mut self) -> Result<String, JsError> {
        if self.metrics.is_some() || self.decision.action.is_none() && self.by_hand_run() {
            return Ok(self.frame_json());
        }
        let action = self.decision.action.unwrap_or(Action::Stop);
        let before = self.env.current_scene().nav.position(self.info.pose.node);
        let (rotation_deg, location_target) = (self.info.pose.rotation.degrees(), self.info.location_target);
        let t = timing::now_ms();
        let r = self.env.step(action);
        self.records.push(EvalStep {
            position: [before.x, before.y],
            rotation_deg,
            action,
            reward: r.reward,
            location_predicted: self.decision.location.unwrap_or([0.0; 3]),
            location_target,
        });
        self.env_ms = timing::now_ms() - t;
        self.env_ms_total += self.env_ms;
        self.steps += 1;
        self.last_action = Some(action);
        self.last_reward = r.reward;
        if let Driver::Policy { state, .. } = &mut self.driver {
            *state = std::mem::take(&mut self.decision.next_state);
        }
        let p = self.env.current_scene().nav.position(r.info.pose.node);
        self.trajectory.push([p.x, p.y]);
        self.metrics = r.info.episode_metrics;
        self.observation = r.observation;
        self.info = r.info;
        // After the end the panels keep showing the last decision (usually the STOP).
        if self.metrics.is_none() {
            self.think()?;
        }
        self.snapshot();
        Ok(self.frame_json())
    }

    /// Starts keeping every step's frame and observation from now on (the current one first),
    /// for [`Run::frame_at`], [`Run::depth_at`] and [`Run::spectrogram_at`].
    pub fn keep_history(&mut self) {
        if self.history.is_none() {
            self.history = Some(Vec::new());
            self.history_from = self.steps;
            self.snapshot();
        }
    }

    /// The frame ([`Run::frame_json`]) at `step`; a step past the end gives the last one (a
    /// finished run stays where it ended), one before the history began its first. An error
    /// without [`Run::keep_history`].
    pub fn frame_at(&self, step: u32) -> Result<String, JsError> {
        Ok(self.snapshot_at(step)?.frame.clone())
    }

    /// The depth image at `step` (as [`Run::depth`], to 1/255 of its range).
    pub fn depth_at(&self, step: u32) -> Result<Vec<f32>, JsError> {
        Ok(self.snapshot_at(step)?.depth.values())
    }

    /// The spectrogram at `step` (as [`Run::spectrogram`], to 1/255 of its range).
    pub fn spectrogram_at(&self, step: u32) -> Result<Vec<f32>, JsError> {
        Ok(self.snapshot_at(step)?.spectrogram.values())
    }

    /// Steps until the episode ends (at most `max_steps`); returns the final frame.
    pub fn run_to_end(&mut self, max_steps: u32) -> Result<String, JsError> {
        for _ in 0..max_steps {
            if self.metrics.is_some() || self.by_hand_run() {
                break;
            }
            self.step()?;
        }
        Ok(self.frame_json())
    }

    /// The current state as JSON: step, pose, the decision at this observation (action,
    /// probabilities, value, predicted location), the true location target, reward, collision,
    /// distance to goal, metrics when done, and timings.
    pub fn frame_json(&self) -> String {
        let p = self.env.current_scene().nav.position(self.info.pose.node);
        let d = &self.decision;
        json!({
            "step": self.steps,
            "position": [p.x, p.y],
            "sound": self.sound,
            "node": self.info.pose.node.0,
            "quarter_turns": self.info.pose.rotation.quarter_turns(),
            "heading_deg": self.info.pose.rotation.degrees(),
            "last_action": self.last_action.map(Action::name),
            "next_action": if self.metrics.is_some() { None } else { d.action.map(Action::name) },
            "probs": d.probs,
            "value": d.value,
            "location_predicted": d.location,
            "location_target": self.info.location_target,
            "reward": self.last_reward,
            "collision": self.info.collision,
            "distance_to_goal_m": self.info.distance_to_goal_m,
            "metrics": self.metrics,
            "noise": SensorNoise::of_config(self.env.config()).label(),
            "done": self.metrics.is_some(),
            "policy_ms": d.policy_ms,
            "env_ms": self.env_ms,
            "reset_ms": self.reset_ms,
            "mean_policy_ms": if self.steps > 0 { self.policy_ms_total / f64::from(self.steps + 1) } else { self.policy_ms_total },
            "mean_env_ms": if self.steps > 0 { self.env_ms_total / f64::from(self.steps) } else { 0.0 },
        })
        .to_string()
    }

    /// The run as a `sasavan-train eval --out` report of one episode (the same schema,
    /// `sasavan_sim::report`), under the name `policy`, taken from `source` (the episode file),
    /// with `sounds` `heard` or `unheard`. Its metrics are the simulator's; an unfinished run is
    /// an error.
    pub fn report_json(
        &self,
        policy: &str,
        source: &str,
        sounds: &str,
        deterministic: bool,
    ) -> Result<String, JsError> {
        let report = self.report(policy, source, sounds, deterministic).map_err(|e| JsError::new(&e))?;
        serde_json::to_string(&report).map_err(|e| JsError::new(&e.to_string()))
    }

    /// The path so far as `[x0, z0, x1, z1, …]`, one point per step (turns repeat a point).
    pub fn trajectory(&self) -> Vec<f32> {
        self.trajectory.iter().flatten().copied().collect()
    }

    /// The current depth image, row-major `H × W` (values as the policy sees them).
    pub fn depth(&self) -> Vec<f32> {
        self.observation.depth.data.to_vec()
    }

    /// `[H, W, C]` of [`Run::depth`].
    pub fn depth_shape(&self) -> Vec<u32> {
        self.observation.depth.shape.to_vec()
    }

    /// The current spectrogram, `F × T × 2` row-major (channel last: left, right).
    pub fn spectrogram(&self) -> Vec<f32> {
        self.observation.spectrogram.data.to_vec()
    }

    /// `[F, T, 2]` of [`Run::spectrogram`].
    pub fn spectrogram_shape(&self) -> Vec<u32> {
        self.observation.spectrogram.shape.to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_history_gives_back_each_steps_frame_and_its_observation_to_a_255th_of_its_range() {
        let (world, episode) = crate::test_world::with_placed_episode();
        let mut run = Run::with_agent(&world, episode, None, "shortest-path", 1).unwrap_or_else(|_| panic!("run"));
        run.keep_history();
        let mut live = vec![(run.frame_json(), run.depth(), run.spectrogram())];
        while !run.done() {
            let frame = run.step().unwrap_or_else(|_| panic!("steps"));
            live.push((frame, run.depth(), run.spectrogram()));
        }
        assert!(live.len() > 3);
        let close = |a: &[f32], b: &[f32]| {
            let (lo, hi) = b.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= (hi - lo) / 255.0 * 0.51 + 1e-6)
        };
        for (k, (frame, depth, spectrogram)) in live.iter().enumerate() {
            let k = k as u32;
            assert_eq!(&run.frame_at(k).unwrap_or_default(), frame, "step {k}");
            assert!(close(&run.depth_at(k).unwrap_or_default(), depth), "depth at step {k}");
            assert!(close(&run.spectrogram_at(k).unwrap_or_default(), spectrogram), "spectrogram at step {k}");
        }
        let last = live.len() as u32 - 1;
        assert_eq!(
            run.frame_at(last + 10).unwrap_or_default(),
            run.frame_at(last).unwrap_or_default(),
            "past the end: the end"
        );
    }

    #[test]
    fn the_worlds_noise_reaches_every_run_made_after_it_and_its_report() {
        let (world, episode) = crate::test_world::with_placed_episode();
        let sound = world.sounds.library().entries()[0].name.clone();
        let observed = |world: &World| {
            let run = Run::with_agent(world, episode, Some(sound.clone()), "shortest-path", 1)
                .unwrap_or_else(|_| panic!("run"));
            (run.spectrogram(), run.depth(), run)
        };
        let (clean_spec, clean_depth, _) = observed(&world);
        assert!(clean_spec.iter().any(|&v| v > 0.0), "the source is heard");
        world.noise.set(SensorNoise { snr_db: Some(20.0), depth_noise: false });
        let (spec, depth, _) = observed(&world);
        assert!(spec != clean_spec, "20 dB audio noise changes the spectrogram");
        assert!(depth == clean_depth, "audio noise alone leaves depth alone");
        world.noise.set(SensorNoise { snr_db: Some(20.0), depth_noise: true });
        let (noisy_spec, noisy_depth, mut run) = observed(&world);
        assert!(noisy_spec == spec, "the noise is frozen per pose: the same 20 dB spectrogram again");
        assert!(noisy_depth != clean_depth, "depth noise changes the depth frame");
        while !run.done() {
            run.step().unwrap_or_else(|_| panic!("steps"));
        }
        let report = run.report("Oracle", "placed", "heard", true).expect("exports");
        assert_eq!(report.noise, SensorNoise { snr_db: Some(20.0), depth_noise: true }, "the report says so");
        world.noise.set(SensorNoise::CLEAN);
        let (spec, depth, _) = observed(&world);
        assert!(spec == clean_spec && depth == clean_depth, "back to clean: the clean observations, bit for bit");
    }

    #[test]
    fn a_finished_run_exports_as_an_eval_report_of_its_steps_and_the_simulators_metrics() {
        let (world, episode) = crate::test_world::with_placed_episode();
        let mut run = Run::with_agent(&world, episode, None, "shortest-path", 1).unwrap_or_else(|_| panic!("run"));
        assert!(run.report("Oracle", "placed", "heard", true).is_err(), "not before its end");
        while !run.done() {
            run.step().unwrap_or_else(|_| panic!("steps"));
        }
        let text =
            serde_json::to_string(&run.report("Oracle", "placed", "heard", true).expect("exports")).expect("JSON");
        let report: EvalReport = serde_json::from_str(&text).expect("the eval --out schema");
        let metrics = run.metrics().expect("finished");
        assert_eq!((report.episodes, report.policy.as_str(), report.sounds.as_str()), (1, "Oracle", "heard"));
        assert_eq!(report.mean, metrics);
        let record = &report.records[0];
        assert_eq!(record.metrics, metrics);
        assert_eq!(record.metrics.success, 1.0, "the oracle reaches the goal");
        let path = run.trajectory();
        assert_eq!(record.steps.len() * 2 + 2, path.len(), "one record per step, positions before each");
        for (k, step) in record.steps.iter().enumerate() {
            assert_eq!(step.position, [path[2 * k], path[2 * k + 1]], "step {k}");
        }
        assert_eq!(record.steps.last().map(|s| s.action), Some(Action::Stop));
        assert_eq!(record.final_position, [path[path.len() - 2], path[path.len() - 1]]);
    }
}

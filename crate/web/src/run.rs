//! [`Run`]: one agent on one episode of a [`World`], stepped from the page. The agent is an
//! exported policy ([`WebPolicy`]) or a built-in one (`shortest-path`, `random`,
//! `random-oracle-stop`). After every step the policy "thinks" on the new observation, so the
//! panels show the depth, the spectrogram and the action probabilities that the next action
//! will be chosen from.
//!
//! An AV-WaN policy decides waypoints on a [`WaypointEnv`]: each decision runs its planner's
//! primitive steps at once (the simulator's semantics, as `sasavan-train eval` runs them), and
//! the run plays them out one per [`Run::step`], so every agent on screen shares one time axis,
//! the primitive step. Between two decisions the panels keep the decision's observation and
//! maps: that is what AV-WaN saw.

use crate::policy::{DfRule, Network, WebPolicy};
use crate::world::World;
use crate::{js_error, timing};
use sasavan_policy::{DoaRunner, PolicyRunner, WaypointPolicyRunner};
use sasavan_sim::agents::{builtin_agent, Agent};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, Observation, SensorNoise, StepInfo};
use sasavan_sim::maps::MapConfig;
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_sim::report::{EvalEpisode, EvalReport, EvalStep, EvalWaypoint};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::direction_follower::{episode_seed, DirectionEstimate, DirectionFollower};
use sasavan_sim::waypoint::{record_waypoint, PrimitiveArrival, Waypoint, WaypointEnv, WaypointObservation};
use sasavan_sim::Action;
use serde_json::json;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

enum Driver {
    Policy {
        runner: Rc<RefCell<PolicyRunner>>,
        greedy: bool,
        rng: Pcg32,
        state: Vec<f32>,
    },
    /// An AV-WaN policy: one waypoint a decision.
    Waypoints {
        runner: Rc<RefCell<WaypointPolicyRunner>>,
        greedy: bool,
        rng: Pcg32,
        state: Vec<f32>,
    },
    /// The Direction Follower: its DoA network's estimate, turned into a waypoint by the
    /// simulator's rule ([`DirectionFollower::decide`]).
    DirectionFollower {
        doa: Rc<RefCell<DoaRunner>>,
        rule: DfRule,
    },
    Builtin(Box<dyn Agent + Send>),
    /// The visitor at the keyboard: each action comes from [`Run::act`].
    ByHand,
}

/// What a run steps: primitive actions on the env itself, or waypoints on a [`WaypointEnv`].
enum Stepper {
    Primitive(Box<AudioGoalEnv>),
    Waypoints(Box<WaypointRun>),
}

impl Stepper {
    fn audio(&self) -> &AudioGoalEnv {
        match self {
            Stepper::Primitive(env) => env,
            Stepper::Waypoints(w) => w.env.inner(),
        }
    }
}

/// A waypoint run's env and what its decisions left.
struct WaypointRun {
    env: WaypointEnv,
    /// The observation and maps of the last decision (or the reset).
    observation: WaypointObservation,
    /// The decision being played out, one primitive step per [`Run::step`].
    playout: Option<Playout>,
    /// Every decision so far, as `sasavan-train eval --out` records them.
    decisions: Vec<EvalWaypoint>,
    /// Each decision's waypoint on the floor (x, z) and the step it was taken at.
    marks: Vec<([f32; 2], u32)>,
    /// The maps at each decision, from the step it was taken at, for the timeline.
    map_history: Option<Vec<(u32, Quantised, Quantised)>>,
}

/// One decision's primitive steps, waiting to be shown: each with its record and where it
/// left the agent; then the decision's end.
struct Playout {
    steps: VecDeque<(EvalStep, PrimitiveArrival)>,
    end: sasavan_sim::waypoint::WaypointStepResult,
}

/// What the agent decided at the current observation.
#[derive(Clone, Default)]
struct Decision {
    action: Option<Action>,
    /// An AV-WaN decision: the waypoint and the 81 probabilities it was drawn from.
    waypoint: Option<Waypoint>,
    waypoint_probs: Option<Vec<f32>>,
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
    env: Stepper,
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

fn softmax(logits: &[f32]) -> Vec<f32> {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut p: Vec<f32> = logits.iter().map(|&l| (l - m).exp()).collect();
    let sum: f32 = p.iter().sum();
    for o in &mut p {
        *o /= sum;
    }
    p
}

/// The index drawn from `probs` with one uniform number (the last one if rounding leaves the
/// cumulative sum short of it).
fn draw(probs: &[f32], rng: &mut Pcg32) -> u32 {
    let u = rng.next_f32();
    let mut acc = 0.0;
    for (i, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            return i as u32;
        }
    }
    probs.len().saturating_sub(1) as u32
}

impl Run {
    fn build(
        world: &World,
        episode: u32,
        sound: Option<String>,
        mut config: EnvConfig,
        driver: Driver,
        seed: u64,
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
        let waypoint_family = || -> Result<(Family, MapConfig), JsError> {
            let family: Family =
                world.scene.file.family.parse().map_err(|e| JsError::new(&format!("{}: {e}", world.file)))?;
            Ok((family, MapConfig::for_family(family)))
        };
        let planned = match &driver {
            Driver::Waypoints { runner, .. } => {
                let (family, maps) = waypoint_family()?;
                let dims = *runner.borrow().dims();
                if (maps.egocentric_cells as usize, maps.acoustic_egocentric_cells as usize)
                    != (dims.geometric_map_side, dims.acoustic_map_side)
                {
                    return Err(JsError::new(&format!(
                        "{}: this AV-WaN policy takes {}-cell geometric and {}-cell acoustic maps; the {family} family's are {} and {} (was it trained on another family?)",
                        runner.borrow().file(),
                        dims.geometric_map_side,
                        dims.acoustic_map_side,
                        maps.egocentric_cells,
                        maps.acoustic_egocentric_cells
                    )));
                }
                // The planner's seed is the dataset index, as `sasavan-train eval` seeds it.
                Some((maps, u64::from(episode)))
            }
            Driver::DirectionFollower { doa, rule } => {
                let (family, maps) = waypoint_family()?;
                if rule.family != family.name() || (rule.follower.lattice_m - maps.lattice_m).abs() > 1e-4 {
                    return Err(JsError::new(&format!(
                        "{}: this Direction Follower was trained for the {} family (lattice {} m); the scene is {family} (lattice {} m)",
                        doa.borrow().file(),
                        rule.family,
                        rule.follower.lattice_m,
                        maps.lattice_m
                    )));
                }
                // As `sasavan-train eval --df` seeds the planner (with the run's sampling seed).
                Some((maps, episode_seed(seed, episode)))
            }
            _ => None,
        };
        let (env, observation, info) = match planned {
            Some((maps, planner_seed)) => {
                let mut waypoint_env = WaypointEnv::from_env(env, maps).map_err(js_error)?;
                let (observation, info) = waypoint_env.reset_to_seeded(0, planner_seed);
                let primitive = observation.primitive.clone();
                let run = WaypointRun {
                    env: waypoint_env,
                    observation,
                    playout: None,
                    decisions: Vec::new(),
                    marks: Vec::new(),
                    map_history: None,
                };
                (Stepper::Waypoints(Box::new(run)), primitive, info.primitive)
            }
            None => {
                let (observation, info) = env.reset_to(0);
                (Stepper::Primitive(Box::new(env)), observation, info)
            }
        };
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
        if let (Stepper::Waypoints(w), Some(_)) = (&mut self.env, &self.history) {
            // At a decision (or the reset): its maps, for the timeline.
            if w.playout.is_none() {
                let maps = (
                    self.steps,
                    Quantised::new(&w.observation.geometric_map.data),
                    Quantised::new(&w.observation.acoustic_map.data),
                );
                w.map_history.get_or_insert_with(Vec::new).push(maps);
            }
        }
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

    /// The maps at `step` (the live ones without a step or a history); `None` for primitive
    /// runs.
    fn maps_at(&self, step: Option<u32>) -> Option<(Vec<f32>, Vec<f32>)> {
        let Stepper::Waypoints(w) = &self.env else { return None };
        let kept = step.and_then(|k| {
            let history = w.map_history.as_ref()?;
            history.iter().rev().find(|(at, _, _)| *at <= k).or(history.first())
        });
        Some(match kept {
            Some((_, gm, am)) => (gm.values(), am.values()),
            None => (w.observation.geometric_map.data.to_vec(), w.observation.acoustic_map.data.to_vec()),
        })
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
        let p = self.env.audio().current_scene().nav.position(self.info.pose.node);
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
            waypoints: match &self.env {
                Stepper::Waypoints(w) => w.decisions.clone(),
                Stepper::Primitive(_) => Vec::new(),
            },
        };
        let mut report = EvalReport::from_records(policy.to_string(), source.to_string(), deterministic, vec![record]);
        report.sounds = sounds.to_string();
        report.noise = SensorNoise::of_config(self.env.audio().config());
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
                let action_id = if *greedy { out.argmax_action(0) } else { draw(&probs, rng) };
                Decision {
                    action: Action::from_id(action_id),
                    probs: <[f32; 4]>::try_from(probs.as_slice()).ok(),
                    value: out.value.first().copied(),
                    location: (out.location.len() >= 3).then(|| [out.location[0], out.location[1], out.location[2]]),
                    next_state: out.gru_state,
                    ..Decision::default()
                }
            }
            Driver::Waypoints { runner, greedy, rng, state } => {
                let Stepper::Waypoints(w) = &self.env else { unreachable!("a waypoint driver runs on a waypoint env") };
                if w.playout.is_some() {
                    // Between two decisions: the last one still holds.
                    return Ok(());
                }
                let o = &w.observation;
                let out = runner
                    .borrow_mut()
                    .step(
                        &o.primitive.spectrogram.data,
                        &o.geometric_map.data,
                        &o.acoustic_map.data,
                        &o.action_map.data,
                        state,
                    )
                    .map_err(js_error)?;
                let probs = softmax(out.logits_of(0));
                let index = if *greedy { out.argmax_action(0) } else { draw(&probs, rng) };
                Decision {
                    waypoint: Some(Waypoint::new(index).map_err(js_error)?),
                    waypoint_probs: Some(probs),
                    value: out.value.first().copied(),
                    location: (out.location.len() >= 3).then(|| [out.location[0], out.location[1], out.location[2]]),
                    next_state: out.gru_state,
                    ..Decision::default()
                }
            }
            Driver::DirectionFollower { doa, rule } => {
                let Stepper::Waypoints(w) = &self.env else { unreachable!("the DF runs on a waypoint env") };
                if w.playout.is_some() {
                    return Ok(());
                }
                let out = doa.borrow_mut().step(&w.observation.primitive.spectrogram.data).map_err(js_error)?;
                let outputs = <[f32; 4]>::try_from(out.as_slice()).map_err(|_| {
                    JsError::new(&format!("{}: the DoA network gave {} outputs, not 4", doa.borrow().file(), out.len()))
                })?;
                let estimate =
                    DirectionEstimate::from_doa_outputs(outputs, rule.stop_threshold, rule.follower.lattice_m);
                let waypoint = DirectionFollower::new(rule.follower).decide(&estimate, &w.observation.action_map.data);
                Decision {
                    waypoint: Some(waypoint),
                    location: Some([estimate.yaw[0], estimate.yaw[1], 0.0]),
                    ..Decision::default()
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
        let rng = Pcg32::new(seed, 0x7e6);
        let driver = match &policy.network {
            Network::Primitive(runner) => {
                let state = runner.borrow().initial_state(1);
                Driver::Policy { runner: runner.clone(), greedy, rng, state }
            }
            Network::Waypoint(runner) => {
                let state = runner.borrow().initial_state(1);
                Driver::Waypoints { runner: runner.clone(), greedy, rng, state }
            }
            // Deterministic: its only randomness is the planner's, seeded from `seed`.
            Network::DirectionFollower(doa, rule) => Driver::DirectionFollower { doa: doa.clone(), rule: rule.clone() },
        };
        Run::build(world, episode, sound, policy.env_config.clone(), driver, seed)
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
        Run::build(world, episode, sound, config, Driver::Builtin(a), seed)
    }

    /// The visitor walking the episode by hand ([`Run::act`]), on the standard task (the same
    /// env config, metrics and step limit the built-in agents are scored on).
    pub fn by_hand(world: &World, episode: u32, sound: Option<String>) -> Result<Run, JsError> {
        Run::build(world, episode, sound, EnvConfig::default(), Driver::ByHand, 0)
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
        if matches!(self.env, Stepper::Waypoints(_)) {
            return self.step_waypoint();
        }
        let Stepper::Primitive(env) = &mut self.env else { unreachable!("waypoint runs stepped above") };
        let action = self.decision.action.unwrap_or(Action::Stop);
        let before = env.current_scene().nav.position(self.info.pose.node);
        let (rotation_deg, location_target) = (self.info.pose.rotation.degrees(), self.info.location_target);
        let t = timing::now_ms();
        let r = env.step(action);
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
        let p = self.env.audio().current_scene().nav.position(r.info.pose.node);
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

    /// [`Run::step`] of a waypoint run: the next primitive step of the decision being played
    /// out, deciding (and running the planner) first when none is.
    fn step_waypoint(&mut self) -> Result<String, JsError> {
        let Stepper::Waypoints(w) = &mut self.env else { unreachable!("only waypoint runs come here") };
        let t = timing::now_ms();
        if w.playout.is_none() {
            let waypoint = self.decision.waypoint.unwrap_or(Waypoint::STOP);
            let start = (self.info.pose, self.info.location_target);
            let end = w.env.step_waypoint(waypoint);
            let mut records = Vec::new();
            let location_predicted = self.decision.location.unwrap_or([0.0; 3]);
            record_waypoint(&w.env, start, &end, waypoint, location_predicted, &mut records, &mut w.decisions);
            let arrivals = end.info.execution.as_ref().map(|e| e.primitive_arrivals.clone()).unwrap_or_default();
            let target = end.info.execution.as_ref().and_then(|e| w.env.mapper().frame().grid_cell(e.target));
            let grid_m = w.env.inner().current_scene().grid_m();
            let here = w.env.inner().current_scene().nav.position(self.info.pose.node);
            let target = target.map_or([here.x, here.y], |(i, j)| [i as f32 * grid_m, j as f32 * grid_m]);
            w.marks.push((target, self.steps));
            w.playout = Some(Playout { steps: records.into_iter().zip(arrivals).collect(), end });
            if let Driver::Waypoints { state, .. } = &mut self.driver {
                *state = std::mem::take(&mut self.decision.next_state);
            }
        }
        let Some(playout) = w.playout.as_mut() else { unreachable!("filled above") };
        let Some((record, arrival)) = playout.steps.pop_front() else {
            return Err(JsError::new("a waypoint decision took no primitive step"));
        };
        let nav = &w.env.inner().current_scene().nav;
        let collided = record.action == Action::MoveForward && arrival.pose.node == self.info.pose.node;
        self.last_action = Some(record.action);
        self.last_reward = record.reward;
        self.records.push(record);
        let p = nav.position(arrival.pose.node);
        self.trajectory.push([p.x, p.y]);
        self.steps += 1;
        let last_of_decision = playout.steps.is_empty();
        if last_of_decision {
            let Some(Playout { end, .. }) = w.playout.take() else { unreachable!("just played") };
            self.metrics = end.info.primitive.episode_metrics;
            self.observation = end.observation.primitive.clone();
            self.info = end.info.primitive;
            w.observation = end.observation;
        } else {
            self.info.pose = arrival.pose;
            self.info.location_target = arrival.location_target;
            self.info.step += 1;
            self.info.collision = collided;
            self.info.distance_to_goal_m = w.env.inner().distance_to_goal_m(arrival.pose.node);
        }
        self.env_ms = timing::now_ms() - t;
        self.env_ms_total += self.env_ms;
        if self.metrics.is_none() {
            self.think()?;
        }
        self.snapshot();
        Ok(self.frame_json())
    }

    /// The chosen waypoints so far on the floor, `[x0, z0, x1, z1, …]`, one per decision (a
    /// STOP's is where the agent stood); up to `step` when given (the timeline). Empty for
    /// runs that take primitive actions.
    pub fn waypoint_marks(&self, step: Option<u32>) -> Vec<f32> {
        let Stepper::Waypoints(w) = &self.env else { return Vec::new() };
        w.marks.iter().filter(|(_, at)| step.is_none_or(|k| *at < k)).flat_map(|(p, _)| *p).collect()
    }

    /// Whether this run decides waypoints (AV-WaN) and has maps to show.
    pub fn has_maps(&self) -> bool {
        matches!(self.env, Stepper::Waypoints(_))
    }

    /// The geometric map the last decision saw (`G × G × 2`: obstacle, explored; the agent at the
    /// centre facing up), or at `step` with [`Run::keep_history`] (exactly: its cells are 0 or
    /// 1). Empty for primitive runs.
    pub fn geometric_map(&self, step: Option<u32>) -> Vec<f32> {
        self.maps_at(step).map_or_else(Vec::new, |(gm, _)| gm)
    }

    /// The acoustic map the last decision saw (`A × A`, the agent at the centre facing up), or
    /// at `step` (to 1/255 of its range). Empty for primitive runs.
    pub fn acoustic_map(&self, step: Option<u32>) -> Vec<f32> {
        self.maps_at(step).map_or_else(Vec::new, |(_, am)| am)
    }

    /// `[G, A]`: the sides of [`Run::geometric_map`] and [`Run::acoustic_map`] (`[0, 0]` for
    /// primitive runs).
    pub fn map_sides(&self) -> Vec<u32> {
        match &self.env {
            Stepper::Waypoints(w) => vec![w.observation.geometric_map.shape[0], w.observation.acoustic_map.shape[0]],
            Stepper::Primitive(_) => vec![0, 0],
        }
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
        let p = self.env.audio().current_scene().nav.position(self.info.pose.node);
        let d = &self.decision;
        // A waypoint run's next primitive action is its planner's (queued); its decision is the
        // waypoint, shown with the probabilities it was drawn from.
        let (next_action, waypoint) = match &self.env {
            Stepper::Primitive(_) => (d.action.map(Action::name).map(str::to_string), serde_json::Value::Null),
            Stepper::Waypoints(w) => {
                let queued = w.playout.as_ref().and_then(|p| p.steps.front()).map(|(r, _)| r.action.name().to_string());
                let decided =
                    d.waypoint
                        .map(|wp| if wp.is_stop() { "STOP".to_string() } else { format!("waypoint {}", wp.index()) });
                let current = w.playout.as_ref().map(|_| w.marks.last().map(|(xz, _)| *xz));
                (
                    queued.or(decided),
                    json!({
                        "index": d.waypoint.map(Waypoint::index),
                        "probs": d.waypoint_probs,
                        "target": current.flatten(),
                        "decisions": w.decisions.len(),
                    }),
                )
            }
        };
        json!({
            "step": self.steps,
            "position": [p.x, p.y],
            "sound": self.sound,
            "node": self.info.pose.node.0,
            "quarter_turns": self.info.pose.rotation.quarter_turns(),
            "heading_deg": self.info.pose.rotation.degrees(),
            "last_action": self.last_action.map(Action::name),
            "next_action": if self.metrics.is_some() { None } else { next_action },
            "backbone": match self.driver {
                Driver::Waypoints { .. } => "av_wan",
                Driver::DirectionFollower { .. } => "direction_follower",
                _ => "av_nav",
            },
            "waypoint": waypoint,
            "probs": d.probs,
            "value": d.value,
            "location_predicted": d.location,
            "location_target": self.info.location_target,
            "reward": self.last_reward,
            "collision": self.info.collision,
            "distance_to_goal_m": self.info.distance_to_goal_m,
            "metrics": self.metrics,
            "noise": SensorNoise::of_config(self.env.audio().config()).label(),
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

    /// An AV-WaN policy in the page: one primitive step a call, the same primitive steps as the
    /// simulator's waypoint env takes for the same decisions, its decisions in the report, its
    /// maps and waypoint marks for the panels and the timeline.
    #[test]
    fn an_av_wan_run_plays_its_waypoints_out_one_primitive_step_at_a_time_as_the_simulator_runs_them() {
        let bytes =
            std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tiny_av_wan.onnx")).expect("fixture");
        let policy = WebPolicy::new(&bytes, "tiny_av_wan.onnx").unwrap_or_else(|_| panic!("an AV-WaN file loads"));
        assert_eq!(policy.backbone(), "av_wan");
        let (world, episode) = crate::test_world::with_placed_episode();
        let sound = world.sounds.library().entries()[0].name.clone();
        let mut run =
            Run::with_policy(&world, episode, Some(sound.clone()), &policy, false, 3).unwrap_or_else(|_| panic!("run"));
        run.keep_history();
        assert!(run.has_maps());
        let [g, a] = <[u32; 2]>::try_from(run.map_sides()).expect("two sides");
        assert_eq!((g, a), (200, 20), "the apartment family's maps");
        let start_map = run.geometric_map(None);
        assert_eq!((start_map.len(), run.acoustic_map(None).len()), ((g * g * 2) as usize, (a * a) as usize));
        let mut frames = vec![run.frame_json()];
        while !run.done() && frames.len() < 600 {
            frames.push(run.step().unwrap_or_else(|_| panic!("steps")));
        }
        assert!(run.done(), "the episode ends within its 500-step limit");
        let steps: Vec<u64> = frames
            .iter()
            .map(|f| serde_json::from_str::<serde_json::Value>(f).unwrap()["step"].as_u64().unwrap())
            .collect();
        assert!(steps.windows(2).all(|w| w[1] == w[0] + 1), "one primitive step a call: {steps:?}");
        let report = run.report("AV-WaN", "placed", "heard", false).expect("exports");
        let record = &report.records[0];
        let path = run.trajectory();
        assert_eq!(record.steps.len() * 2 + 2, path.len(), "one record and one point a primitive step");
        assert!(!record.waypoints.is_empty());
        assert_eq!(record.waypoints.iter().map(|w| w.primitive_steps).sum::<u32>() as usize, record.steps.len());
        assert_eq!(run.waypoint_marks(None).len(), 2 * record.waypoints.len(), "a mark a decision");
        assert!(run.waypoint_marks(Some(0)).is_empty(), "no decision has run at step 0");
        // The same decisions on the simulator's own waypoint env take the same primitive steps.
        let Stepper::Waypoints(w) = &run.env else { panic!("a waypoint run") };
        let mut env = WaypointEnv::from_env(
            AudioGoalEnv::with_library(
                vec![world.scene.clone()],
                world.sounds.library(),
                &[w.env.inner().episodes()[0].episode.clone()],
                w.env.inner().config().clone(),
                "again",
            )
            .expect("env"),
            MapConfig::for_family(Family::Apartment),
        )
        .expect("waypoint env");
        let (first, _) = env.reset_to_seeded(0, u64::from(episode));
        assert_eq!(first.geometric_map.data.to_vec(), start_map);
        let mut replayed = vec![path[0], path[1]];
        for decision in &record.waypoints {
            let r = env.step_waypoint(decision.waypoint);
            for arrival in &r.info.execution.as_ref().expect("ran").primitive_arrivals {
                let p = world.scene.nav.position(arrival.pose.node);
                replayed.extend([p.x, p.y]);
            }
            assert_eq!(
                r.info.primitive.episode_metrics.is_some(),
                std::ptr::eq(decision, record.waypoints.last().unwrap())
            );
        }
        assert_eq!(replayed, path, "the page's primitive path is the simulator's");
        // The timeline's maps: the reset's at step 0, the live ones at the end.
        assert_eq!(run.geometric_map(Some(0)), start_map);
        assert_eq!(run.geometric_map(Some(steps[steps.len() - 1] as u32)), run.geometric_map(None));
    }

    /// The Direction Follower in the page: its one file (DoA network and card) loads as a
    /// policy, and its decisions are the simulator's rule on the network's estimate: replaying
    /// them with the rule on the same observations gives the same waypoints.
    #[test]
    fn a_direction_follower_file_runs_in_the_page_deciding_by_the_simulators_rule() {
        let bytes =
            std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tiny_df.onnx")).expect("fixture");
        let policy = WebPolicy::new(&bytes, "tiny_df.onnx").unwrap_or_else(|_| panic!("a DF file loads"));
        assert_eq!(policy.backbone(), "direction_follower");
        let Network::DirectionFollower(doa, rule) = &policy.network else { panic!("a DF network") };
        let (world, episode) = crate::test_world::with_placed_episode();
        let sound = world.sounds.library().entries()[0].name.clone();
        let mut run =
            Run::with_policy(&world, episode, Some(sound), &policy, false, 4).unwrap_or_else(|_| panic!("run"));
        let follower = DirectionFollower::new(rule.follower);
        let mut decided = Vec::new();
        let mut guard = 0;
        while !run.done() && guard < 600 {
            let Stepper::Waypoints(w) = &run.env else { panic!("a waypoint run") };
            if w.playout.is_none() {
                let out = doa.borrow_mut().step(&w.observation.primitive.spectrogram.data).expect("runs");
                let estimate = DirectionEstimate::from_doa_outputs(
                    <[f32; 4]>::try_from(out.as_slice()).expect("4 outputs"),
                    rule.stop_threshold,
                    rule.follower.lattice_m,
                );
                let want = follower.decide(&estimate, &w.observation.action_map.data);
                assert_eq!(run.decision.waypoint, Some(want), "decision {}", decided.len());
                decided.push(want);
            }
            run.step().unwrap_or_else(|_| panic!("steps"));
            guard += 1;
        }
        assert!(run.done() && !decided.is_empty());
        let report = run.report("DF", "placed", "heard", true).expect("exports");
        let chosen: Vec<Waypoint> = report.records[0].waypoints.iter().map(|w| w.waypoint).collect();
        assert_eq!(chosen, decided);
        let frame: serde_json::Value = serde_json::from_str(&run.frame_json()).expect("JSON");
        assert_eq!(frame["backbone"], "direction_follower");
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

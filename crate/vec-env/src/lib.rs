//! Native vectorised environments: N [`AudioGoalEnv`]s (or AV-WaN's [`WaypointEnv`]s, any
//! [`SteppableEnv`]) stepped in parallel on persistent worker threads. (The simulator itself has no threads so it runs in the browser; this crate is native
//! only.)
//!
//! ## Auto-reset mode: same step
//! When an env's episode ends (`terminated` or `truncated`), [`VecEnv::step`] resets that env at
//! once and returns the **first observation of the new episode** in `observation` and its info in
//! `info`, while `reward`, `terminated` and `truncated` describe the step that ended the old
//! episode, and `final_info` / `final_observation` hold the old episode's last info (with its
//! metrics) and observation. This is Gymnasium's `AutoresetMode.SAME_STEP` and what
//! habitat-baselines' rollouts expect (the not-done mask zeroes the recurrent state).

pub mod data;
pub mod layout;

use sasavan_sim::agent::Action;
use sasavan_sim::env::{AudioGoalEnv, Observation, StepInfo};
use sasavan_sim::waypoint::{Waypoint, WaypointEnv, WaypointInfo, WaypointObservation};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// An environment the workers can step: the primitive [`AudioGoalEnv`] or AV-WaN's
/// [`WaypointEnv`] (one waypoint per step). The vectorised machinery (claiming, auto-reset,
/// panics as errors) is the same for both.
pub trait SteppableEnv: Send + 'static {
    type Action: Copy + Send + Sync + 'static;
    type Observation: Send + 'static;
    type Info: Send + 'static;
    /// Starts the next episode; a seed re-seeds the env.
    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Self::Info);
    /// One step of the env's own action space.
    fn step(&mut self, action: Self::Action) -> EnvStep<Self::Observation, Self::Info>;
}

/// One env's step, as [`SteppableEnv::step`] returns it.
#[derive(Clone, Debug)]
pub struct EnvStep<O, I> {
    pub observation: O,
    pub reward: f32,
    pub terminated: bool,
    pub truncated: bool,
    pub info: I,
}

impl SteppableEnv for AudioGoalEnv {
    type Action = Action;
    type Observation = Observation;
    type Info = StepInfo;
    fn reset(&mut self, seed: Option<u64>) -> (Observation, StepInfo) {
        AudioGoalEnv::reset(self, seed)
    }
    fn step(&mut self, action: Action) -> EnvStep<Observation, StepInfo> {
        let r = AudioGoalEnv::step(self, action);
        EnvStep {
            observation: r.observation,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            info: r.info,
        }
    }
}

/// One step is one waypoint (up to 10 primitive steps); its reward is their sum.
impl SteppableEnv for WaypointEnv {
    type Action = Waypoint;
    type Observation = WaypointObservation;
    type Info = WaypointInfo;
    fn reset(&mut self, seed: Option<u64>) -> (WaypointObservation, WaypointInfo) {
        WaypointEnv::reset(self, seed)
    }
    fn step(&mut self, action: Waypoint) -> EnvStep<WaypointObservation, WaypointInfo> {
        let r = self.step_waypoint(action);
        EnvStep {
            observation: r.observation,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            info: r.info,
        }
    }
}

/// One env's result of a vectorised step.
#[derive(Clone, Debug)]
pub struct VecStepResult<O = Observation, I = StepInfo> {
    pub observation: O,
    pub reward: f32,
    pub terminated: bool,
    pub truncated: bool,
    pub info: I,
    /// The finished episode's last info (with `episode_metrics`), when this step ended one.
    pub final_info: Option<I>,
    pub final_observation: Option<O>,
}

/// A vectorised step's result for env type `E`.
pub type VecStepOf<E> = VecStepResult<<E as SteppableEnv>::Observation, <E as SteppableEnv>::Info>;
/// What a reset gives for env type `E`: the first observation and info of its episode.
pub type ResetOf<E> = (<E as SteppableEnv>::Observation, <E as SteppableEnv>::Info);

/// What every worker does with the envs it claims in one call.
enum Job<A> {
    Reset(Option<u64>),
    Step(Arc<[A]>),
}

impl<A> Clone for Job<A> {
    fn clone(&self) -> Self {
        match self {
            Job::Reset(seed) => Job::Reset(*seed),
            Job::Step(actions) => Job::Step(actions.clone()),
        }
    }
}

/// One call's work: the job, and the next env index not yet claimed by any worker.
struct Command<A> {
    job: Job<A>,
    next_env: Arc<AtomicU32>,
}

/// An env index and what its job gave, or the message of the panic it raised. Resets and steps
/// reply on channels of their own, so each call reads only replies of its own kind.
type Reply<T> = (u32, Result<T, String>);

struct Worker<A> {
    commands: Sender<Command<A>>,
    handle: Option<JoinHandle<()>>,
}

/// A batch of environments on `threads` worker threads.
///
/// The workers claim envs one at a time from a shared counter rather than owning a fixed share:
/// a step is cheap when the env's spectrogram cache hits and costly when it must render and
/// convolve a new pose, so with fixed shares one core idled while the other finished its misses
/// (`sasavan-train bench`: env time per update 1.05–1.23 s with fixed shares, 0.73–1.03 s with
/// claiming).
/// Each env is stepped by exactly one worker per call and its result goes back to its index, so
/// results do not depend on which worker took which env (tested against 1, 2 and 4 threads).
/// `VecEnv` alone is the primitive env's; `VecEnv<WaypointEnv>` steps AV-WaN's.
pub struct VecEnv<E: SteppableEnv = AudioGoalEnv> {
    workers: Vec<Worker<E::Action>>,
    reset_replies: Receiver<Reply<ResetOf<E>>>,
    step_replies: Receiver<Reply<VecStepOf<E>>>,
    num_envs: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum VecEnvError {
    #[error("a vectorised env needs at least one env")]
    Empty,
    #[error("expected {expected} actions, got {got}")]
    WrongActionCount { expected: u32, got: u32 },
    #[error("a worker thread died (it panicked): {0}")]
    WorkerDied(String),
    /// An env panicked while stepping or resetting; the others' results of that call are dropped.
    #[error("{0}")]
    EnvPanicked(String),
}

fn step_one<E: SteppableEnv>(env: &mut E, action: E::Action) -> VecStepOf<E> {
    let r = env.step(action);
    if r.terminated || r.truncated {
        let (observation, info) = env.reset(None);
        VecStepResult {
            observation,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            info,
            final_info: Some(r.info),
            final_observation: Some(r.observation),
        }
    } else {
        VecStepResult {
            observation: r.observation,
            reward: r.reward,
            terminated: false,
            truncated: false,
            info: r.info,
            final_info: None,
            final_observation: None,
        }
    }
}

/// The two reply channels' sending ends, which every worker holds.
struct ReplySenders<E: SteppableEnv> {
    resets: Sender<Reply<ResetOf<E>>>,
    steps: Sender<Reply<VecStepOf<E>>>,
}

impl<E: SteppableEnv> Clone for ReplySenders<E> {
    fn clone(&self) -> Self {
        ReplySenders { resets: self.resets.clone(), steps: self.steps.clone() }
    }
}

/// Runs `job` on env `index` (see [`guarded`]) and sends the reply on the job's channel; false
/// when the `VecEnv` is gone.
fn run_job<E: SteppableEnv>(env: &Mutex<E>, index: u32, job: &Job<E::Action>, replies: &ReplySenders<E>) -> bool {
    match job {
        Job::Reset(seed) => {
            let seed = seed.map(|s| s.wrapping_add(u64::from(index)));
            replies.resets.send((index, guarded(env, index, |env| env.reset(seed)))).is_ok()
        }
        Job::Step(actions) => {
            let action = actions[index as usize];
            replies.steps.send((index, guarded(env, index, |env| step_one(env, action)))).is_ok()
        }
    }
}

/// Runs `work` on env `index` under its lock. A panic inside becomes an error naming the env, so
/// the caller is not left waiting for a reply that never comes; it poisons that env's lock, so a
/// later call on the half-stepped env is an error too rather than a silent wrong result.
fn guarded<E, T>(env: &Mutex<E>, index: u32, work: impl FnOnce(&mut E) -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(|| {
        let mut env = env.lock().map_err(|_| format!("env {index} panicked in an earlier call"))?;
        Ok(work(&mut env))
    }))
    .unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into());
        Err(format!("env {index} panicked: {message}"))
    })
}

impl<E: SteppableEnv> VecEnv<E> {
    /// Puts `envs` behind `threads` workers (at most one per env).
    pub fn new(envs: Vec<E>, threads: u32) -> Result<VecEnv<E>, VecEnvError> {
        if envs.is_empty() {
            return Err(VecEnvError::Empty);
        }
        let num_envs = envs.len() as u32;
        let threads = threads.clamp(1, num_envs);
        let envs: Arc<[Mutex<E>]> = envs.into_iter().map(Mutex::new).collect();
        let (resets, reset_replies) = channel();
        let (steps, step_replies) = channel();
        let senders = ReplySenders { resets, steps };
        let mut workers = Vec::new();
        for t in 0..threads {
            let (commands, command_rx) = channel::<Command<E::Action>>();
            let envs = envs.clone();
            let senders = senders.clone();
            let handle = std::thread::Builder::new()
                .name(format!("sasavan-env-{t}"))
                .spawn(move || {
                    while let Ok(Command { job, next_env }) = command_rx.recv() {
                        loop {
                            let index = next_env.fetch_add(1, Ordering::Relaxed);
                            let Some(env) = envs.get(index as usize) else { break };
                            if !run_job(env, index, &job, &senders) {
                                return;
                            }
                        }
                    }
                })
                .map_err(|e| VecEnvError::WorkerDied(e.to_string()))?;
            workers.push(Worker { commands, handle: Some(handle) });
        }
        Ok(VecEnv { workers, reset_replies, step_replies, num_envs })
    }

    pub fn num_envs(&self) -> u32 {
        self.num_envs
    }

    /// Hands `job` to every worker.
    fn dispatch(&self, job: Job<E::Action>) -> Result<(), VecEnvError> {
        let next_env = Arc::new(AtomicU32::new(0));
        for w in &self.workers {
            let command = Command { job: job.clone(), next_env: next_env.clone() };
            w.commands.send(command).map_err(|e| VecEnvError::WorkerDied(e.to_string()))?;
        }
        Ok(())
    }

    /// Gathers one reply per env from `replies`, in env order. Every reply of the call is drained
    /// before an error is returned, so none is left over for the next call.
    fn gather<T>(&self, replies: &Receiver<Reply<T>>) -> Result<Vec<T>, VecEnvError> {
        let mut outcomes: Vec<Option<T>> = (0..self.num_envs).map(|_| None).collect();
        let mut first_error = None;
        for _ in 0..self.num_envs {
            let (index, outcome) = replies.recv().map_err(|e| VecEnvError::WorkerDied(e.to_string()))?;
            match outcome {
                Ok(o) => outcomes[index as usize] = Some(o),
                Err(message) => {
                    first_error.get_or_insert(message);
                }
            }
        }
        if let Some(message) = first_error {
            return Err(VecEnvError::EnvPanicked(message));
        }
        outcomes
            .into_iter()
            .enumerate()
            .map(|(i, o)| o.ok_or_else(|| VecEnvError::WorkerDied(format!("env {i} sent no reply"))))
            .collect()
    }

    /// Resets every env; env `i` gets seed `seed + i` when a seed is given.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<ResetOf<E>>, VecEnvError> {
        self.dispatch(Job::Reset(seed))?;
        self.gather(&self.reset_replies)
    }

    /// Steps every env with its action (same-step auto-reset, see the crate docs).
    pub fn step(&mut self, actions: &[E::Action]) -> Result<Vec<VecStepOf<E>>, VecEnvError> {
        if actions.len() as u32 != self.num_envs {
            return Err(VecEnvError::WrongActionCount { expected: self.num_envs, got: actions.len() as u32 });
        }
        self.dispatch(Job::Step(actions.into()))?;
        self.gather(&self.step_replies)
    }
}

impl<E: SteppableEnv> Drop for VecEnv<E> {
    fn drop(&mut self) {
        for w in &mut self.workers {
            // Closing the channel ends the worker loop.
            let (tx, _) = channel();
            drop(std::mem::replace(&mut w.commands, tx));
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::guarded;
    use std::sync::Mutex;

    #[test]
    fn a_panicking_env_is_an_error_naming_it_now_and_on_every_later_call() {
        let env = Mutex::new(0u32);
        assert_eq!(guarded(&env, 3, |n| *n + 1), Ok(1));
        let panicked = guarded(&env, 3, |_| -> u32 { panic!("boom at step {}", 7) });
        assert_eq!(panicked, Err("env 3 panicked: boom at step 7".to_string()));
        assert_eq!(guarded(&env, 3, |n| *n + 1), Err("env 3 panicked in an earlier call".to_string()));
    }
}

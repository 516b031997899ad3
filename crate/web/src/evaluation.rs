//! [`Evaluation`]: the page's batch evaluation and its averages. The page builds each run (the
//! same [`Run`] constructors the single-task view uses) and hands it over; the evaluation steps
//! it to the end, records its metrics under (agent, group) — a split for the batch table, a
//! sound for the across-sounds heat map — and averages them with the simulator's
//! [`MetricsSummary`], the one place the trainer's evaluation averages too. Whether the
//! episode's sound was heard in training is the policy's own card's answer
//! ([`WebPolicy::hears`](crate::WebPolicy::hears)).

use crate::run::Run;
use sasavan_sim::metrics::{EpisodeMetrics, MetricsSummary};
use serde_json::json;
use wasm_bindgen::prelude::*;

/// The episodes of one agent in one group.
struct Cell {
    agent: String,
    group: String,
    summary: MetricsSummary,
    /// Episodes whose heard / unheard status the agent's card gives, and how many were heard.
    heard_known: u32,
    heard: u32,
}

#[wasm_bindgen]
#[derive(Default)]
pub struct Evaluation {
    cells: Vec<Cell>,
}

impl Evaluation {
    /// Adds one finished episode's metrics (the part of [`Evaluation::finish`] after the run).
    pub fn record(&mut self, agent: &str, group: &str, metrics: &EpisodeMetrics, heard: Option<bool>) {
        let at = match self.cells.iter().position(|c| c.agent == agent && c.group == group) {
            Some(i) => i,
            None => {
                self.cells.push(Cell {
                    agent: agent.to_string(),
                    group: group.to_string(),
                    summary: MetricsSummary::default(),
                    heard_known: 0,
                    heard: 0,
                });
                self.cells.len() - 1
            }
        };
        let cell = &mut self.cells[at];
        cell.summary.add(metrics);
        if let Some(h) = heard {
            cell.heard_known += 1;
            cell.heard += u32::from(h);
        }
    }

    /// The mean metrics of (`agent`, `group`), or `None` before its first episode.
    pub fn mean(&self, agent: &str, group: &str) -> Option<(u32, EpisodeMetrics)> {
        let c = self.cells.iter().find(|c| c.agent == agent && c.group == group)?;
        Some((c.summary.episodes, c.summary.mean()))
    }
}

#[wasm_bindgen]
impl Evaluation {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Evaluation {
        Evaluation::default()
    }

    /// Steps `run` to its end (at most `max_steps` steps; the env's own limit ends every
    /// episode first) and records its metrics for `agent` in `group`; `heard` is whether the
    /// agent was trained on the episode's sound (`undefined`: its card does not say). Returns
    /// the final frame ([`Run::frame_json`]). An error when the run has not ended by then
    /// (a by-hand run never ends here).
    pub fn finish(
        &mut self,
        run: &mut Run,
        agent: &str,
        group: &str,
        heard: Option<bool>,
        max_steps: u32,
    ) -> Result<String, JsError> {
        let frame = run.run_to_end(max_steps)?;
        let metrics = run.metrics().ok_or_else(|| {
            JsError::new(&format!("{agent}: the run had not ended after {max_steps} steps; nothing recorded"))
        })?;
        self.record(agent, group, &metrics, heard);
        Ok(frame)
    }

    /// Episodes recorded so far, over every cell.
    pub fn episodes(&self) -> u32 {
        self.cells.iter().map(|c| c.summary.episodes).sum()
    }

    /// Every (agent, group) in first-recorded order, as JSON `[{agent, group, episodes,
    /// heard_known, heard, mean: {success, spl, softspl, sna, distance_to_goal,
    /// normalized_distance_to_goal, na}}]`.
    pub fn summary_json(&self) -> String {
        let list: Vec<_> = self
            .cells
            .iter()
            .map(|c| {
                json!({
                    "agent": c.agent,
                    "group": c.group,
                    "episodes": c.summary.episodes,
                    "heard_known": c.heard_known,
                    "heard": c.heard,
                    "mean": c.summary.mean(),
                })
            })
            .collect();
        serde_json::Value::Array(list).to_string()
    }
}

/// The sound of `run`'s episode, for the page's records (`undefined` when it plays none).
#[wasm_bindgen]
pub fn run_sound(run: &Run) -> Option<String> {
    run.sound_name().map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::with_placed_episode as world_with_episode;

    #[test]
    fn the_means_are_the_simulators_summary_of_the_recorded_episodes() {
        let mut e = Evaluation::new();
        let m = |success: f32, spl: f32| EpisodeMetrics { success, spl, ..EpisodeMetrics::default() };
        e.record("a", "heard", &m(1.0, 0.5), Some(true));
        e.record("a", "heard", &m(0.0, 0.0), Some(false));
        e.record("a", "unheard", &m(1.0, 1.0), None);
        e.record("b", "heard", &m(1.0, 0.25), None);
        let (n, mean) = e.mean("a", "heard").unwrap();
        assert_eq!((n, mean.success, mean.spl), (2, 0.5, 0.25));
        assert_eq!(e.episodes(), 4);
        let summary: serde_json::Value = serde_json::from_str(&e.summary_json()).unwrap();
        let cells: Vec<_> =
            summary.as_array().unwrap().iter().map(|c| format!("{}|{}", c["agent"], c["group"])).collect();
        assert_eq!(cells, ["\"a\"|\"heard\"", "\"a\"|\"unheard\"", "\"b\"|\"heard\""], "first-recorded order");
        assert_eq!((summary[0]["heard_known"].as_u64(), summary[0]["heard"].as_u64()), (Some(2), Some(1)));
        assert_eq!(summary[1]["heard_known"].as_u64(), Some(0), "no card: unknown, not unheard");
        assert!(e.mean("b", "unheard").is_none());
    }

    #[test]
    fn finishing_an_oracle_run_records_success_and_spl_of_one() {
        let (world, episode) = world_with_episode();
        let mut e = Evaluation::new();
        for seed in [1, 2] {
            let mut run =
                Run::with_agent(&world, episode, None, "shortest-path", seed).unwrap_or_else(|_| panic!("run"));
            let frame: serde_json::Value = serde_json::from_str(
                &e.finish(&mut run, "oracle", "placed", None, 1000).unwrap_or_else(|_| panic!("ends")),
            )
            .unwrap();
            assert_eq!(frame["done"], true);
        }
        let (n, mean) = e.mean("oracle", "placed").unwrap();
        assert!(n == 2 && mean.success == 1.0 && mean.spl > 0.9999 && mean.sna == 1.0, "{n} {mean:?}");
    }

    #[test]
    fn a_by_hand_run_moves_only_when_told_and_its_stop_is_scored_by_the_simulator() {
        let (world, episode) = world_with_episode();
        let mut run = Run::by_hand(&world, episode, None).unwrap_or_else(|_| panic!("run"));
        let start = run.trajectory();
        let idle: serde_json::Value = serde_json::from_str(&run.step().unwrap_or_default()).unwrap();
        assert_eq!((idle["step"].as_u64(), run.trajectory()), (Some(0), start.clone()), "no key, no step");
        assert_eq!(idle["next_action"], serde_json::Value::Null);
        // Walk the oracle's actions by hand: the same path scores SR, SPL and SNA 1.
        let mut oracle = Run::with_agent(&world, episode, None, "shortest-path", 1).unwrap_or_else(|_| panic!("run"));
        let mut last = serde_json::Value::Null;
        while !oracle.done() {
            let f: serde_json::Value = serde_json::from_str(&oracle.frame_json()).unwrap();
            let action = f["next_action"].as_str().unwrap().to_string();
            oracle.step().unwrap_or_else(|_| panic!("oracle steps"));
            last = serde_json::from_str(&run.act(&action).unwrap_or_else(|_| panic!("acts"))).unwrap();
        }
        assert_eq!(run.trajectory(), oracle.trajectory());
        assert_eq!(last["done"], true, "{last}");
        let m = run.metrics().unwrap();
        // SPL divides the geodesic by the walked length, two sums of the same steps.
        assert!(m.success == 1.0 && m.spl > 0.9999 && m.sna == 1.0, "{m:?}");
    }
}

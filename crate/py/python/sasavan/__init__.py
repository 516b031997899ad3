"""sasavan: the AudioGoal task (SoundSpaces) of the sasavan simulator under the Gymnasium API.

Importing the package registers ``sasavan/AudioGoal-v0`` and AV-WaN's waypoint version
``sasavan/AudioGoalWaypoint-v0`` (`sasavan.waypoint`)::

    import gymnasium as gym
    import sasavan

    env = gym.make("sasavan/AudioGoal-v0", family="apartment", split="val", sounds="unheard")
    envs = gym.make_vec("sasavan/AudioGoal-v0", num_envs=8, family="apartment", split="train")

The single env is `sasavan.env.AudioGoalEnv`; ``make_vec`` gives the Rust vector env
(`sasavan.vector.AudioGoalVectorEnv`: worker threads, GIL released while stepping, same-step
auto-reset). `sasavan.metrics` scores episodes, `sasavan.Policy` runs an exported model.
"""

import gymnasium

from sasavan import metrics
from sasavan.env import ACTIONS, AudioGoalEnv
from sasavan.policy import Policy
from sasavan.vector import AudioGoalVectorEnv
from sasavan.waypoint import STOP_WAYPOINT, AudioGoalWaypointEnv

ENV_ID = "sasavan/AudioGoal-v0"
WAYPOINT_ENV_ID = "sasavan/AudioGoalWaypoint-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="sasavan.env:AudioGoalEnv",
        vector_entry_point="sasavan.vector:AudioGoalVectorEnv",
    )
if WAYPOINT_ENV_ID not in gymnasium.registry:
    gymnasium.register(id=WAYPOINT_ENV_ID, entry_point="sasavan.waypoint:AudioGoalWaypointEnv")

__all__ = [
    "ACTIONS",
    "ENV_ID",
    "STOP_WAYPOINT",
    "WAYPOINT_ENV_ID",
    "AudioGoalEnv",
    "AudioGoalVectorEnv",
    "AudioGoalWaypointEnv",
    "Policy",
    "metrics",
]

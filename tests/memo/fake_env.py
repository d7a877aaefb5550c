"""A tiny batched env with the BatchedEnv interface, for tests that need no physics.

Each joint j has a position q_j in [-2, 2] that the action moves (q += 0.2 a); the reward is
-mean((q - target)^2) - 0.01 mean(a^2): a policy must read each joint's target from its local
observation, so shared module networks can solve it and a random policy cannot.

Episodes are truncated after EPISODE steps and terminated, earlier, with probability
TERMINATE_P per step, drawn from a generator of their own (seeded with the env): terminations
do not depend on the policy (nothing to learn from them, nothing changes for learning tests)
and exercise the terminated-versus-truncated branches of the trainer. A step that is both
counts as terminated, as a real env's would.
"""

from __future__ import annotations

import numpy as np

from morphogen.envs.structure import ObservationStructure
from morphogen.partition import Module, Partition


def fake_partition(n_legs: int = 2, with_body: bool = True, robot: str = "fake") -> Partition:
    modules = [
        Module(f"leg{i}", "leg", (f"leg{i}/a", f"leg{i}/b"), (f"leg{i}/a", f"leg{i}/b"), ())
        for i in range(n_legs)
    ]
    types = {"leg": ("a", "b")}
    if with_body:
        modules.insert(1, Module("body0", "body", ("body0/x",), ("body0/x",), ()))
        types["body"] = ("x",)
    return Partition(robot=robot, root_body="root", types=types, modules=tuple(modules))


def modular_config(partition: Partition, g: int, q: int, d: int, module_hidden=(8, 8), **net):
    """The modular PolicyConfig of `partition` with a global part of g and local parts of q
    entries per joint, master width d; `net`: further PolicyConfig fields (master_input, ...)."""
    from memo.networks import PolicyConfig

    s = ObservationStructure.from_partition(partition, g, q)
    return PolicyConfig(
        kind="modular",
        obs_dim=s.size,
        act_dim=s.n_joints,
        master_dim=d,
        module_hidden=module_hidden,
        partition=partition,
        structure=s,
        **net,
    )


class FakeEnv:
    GLOBAL_DIM, LOCAL_DIM, EPISODE = 3, 2, 32
    TERMINATE_P = 0.02

    def __init__(self, partition: Partition | None = None, num_envs: int = 4, seed: int = 0):
        self.partition = partition or fake_partition()
        self.observation_structure = ObservationStructure.from_partition(
            self.partition, self.GLOBAL_DIM, self.LOCAL_DIM
        )
        self.num_envs = num_envs
        self.obs_dim = self.observation_structure.size
        self.act_dim = self.observation_structure.n_joints
        self.rng = np.random.default_rng(seed)
        self.term_rng = np.random.default_rng([seed, 1])
        self.q = np.zeros((num_envs, self.act_dim))
        self.target = np.zeros((num_envs, self.act_dim))
        self.t = np.zeros(num_envs, dtype=np.int64)

    def _reset_rows(self, rows: np.ndarray) -> None:
        n = int(rows.sum())
        self.q[rows] = self.rng.uniform(-1, 1, (n, self.act_dim))
        self.target[rows] = self.rng.uniform(-1, 1, (n, self.act_dim))
        self.t[rows] = 0

    def _obs(self) -> np.ndarray:
        glob = np.stack([self.q.mean(1), np.sin(self.t / 5.0), np.ones(self.num_envs)], 1)
        local = np.stack([self.q, self.target], 2).reshape(self.num_envs, -1)
        return np.concatenate([glob, local], 1).astype(np.float32)

    def reset(self, seed: int | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self.term_rng = np.random.default_rng([seed, 1])
        self._reset_rows(np.ones(self.num_envs, dtype=bool))
        return self._obs()

    def step(self, actions: np.ndarray):
        a = np.clip(np.asarray(actions, dtype=np.float64), -1, 1)
        self.q = np.clip(self.q + 0.2 * a, -2, 2)
        self.t += 1
        track = -np.mean((self.q - self.target) ** 2, 1)
        penalty = -0.01 * np.mean(a**2, 1)
        reward = track + penalty
        terminated = self.term_rng.random(self.num_envs) < self.TERMINATE_P
        truncated = (self.t >= self.EPISODE) & ~terminated
        info = {"reward_terms": {"track": track, "action": penalty}, "eval_return_term": track}
        obs = self._obs()
        done = terminated | truncated
        if done.any():
            info["final_obs"] = obs.copy()
            self._reset_rows(done)
            obs = self._obs()
        return obs, reward.astype(np.float32), terminated, truncated, info

    def get_state(self) -> dict:
        return {
            "q": self.q.copy(),
            "target": self.target.copy(),
            "t": self.t.copy(),
            "rng": self.rng.bit_generator.state,
            "term_rng": self.term_rng.bit_generator.state,
        }

    def set_state(self, s: dict) -> None:
        self.q, self.target, self.t = s["q"].copy(), s["target"].copy(), s["t"].copy()
        self.rng.bit_generator.state = s["rng"]
        self.term_rng.bit_generator.state = s["term_rng"]

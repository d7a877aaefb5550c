"""`memo imitate`: distil an expert into a modular policy by DAgger with noise injection.

Each iteration rolls out the current modular policy (the expert in the first), relabels every
visited state with the expert's deterministic action, adds it to the dataset and trains one
epoch of Adam on the NLL of the expert action under the modular policy, with Gaussian noise of
`noise_std` on the master output. The model with the best NLL on a held-out set of expert
trajectories (evaluated without noise) is kept as checkpoints/best.pt.
Ablations: `noise_std=0` (no noise); `penalty="l1"|"l2"` on the master signal instead, or
`penalty="jacobian"` on the modules' sensitivity to it (the squared Frobenius norm of
d(actions)/d(master output), estimated by a random projection).
"""

from __future__ import annotations

import math
import shutil
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from memo.envs import make_env, robot_family
from memo.errors import RunError
from memo.networks import NetConfig, build_policy, policy_config
from memo.normalize import RunningNorm
from memo.ppo import flush_denormals, gaussian_log_prob
from memo.progress import Progress
from memo.runs import (
    Metrics,
    RunDir,
    check_robot,
    global_rng_states,
    load_run_policy,
    load_run_robot,
    restore_global_rng_states,
    robot_record,
    save_torch,
)

PENALTIES = ("none", "l1", "l2", "jacobian")


@dataclass
class ImitationConfig:
    """DAgger settings; defaults are the paper's locomotion values where it gives them."""

    iterations: int = 175
    num_envs: int = 8
    steps_per_iter: int = 256  # steps per env per DAgger rollout
    lr: float = 2e-3  # 7e-3 for the claw
    batch_size: int = 1024  # 512 for the claw
    noise_std: float = 1.0  # std of the Gaussian added to the master output (0 = off)
    penalty: str = "none"  # none | l1 | l2 on the master output | jacobian (ablations)
    # Neither the public code nor the paper's text we could read gives the ablations' weight
    # (the code's default is 0 and it ships noise runs only): 1e-3 is ours.
    penalty_coef: float = 1e-3
    # The Jacobian penalty's weight w: w * (1/2) ||d(actions)/d(master output)||_F^2 per sample
    # (the reference's `--jac-weight` times its JacobianReg, which has the 1/2; its default is 0
    # too, and no run it ships uses one). 1.0 is ours: to second order, noise of std s on the
    # master output adds (s^2 / 2) ||diag(1 / action std) J||_F^2 to the NLL, plus a term in
    # the residual that vanishes as the fit gets exact (Bishop 1995, "Training with noise is
    # equivalent to Tikhonov regularization"), so w = s^2 = 1 is the penalty imitation's
    # noise_std = 1.0 stands for at unit action std (the learned std falls below 1, which makes
    # the noise's own penalty the stronger of the two).
    jacobian_coef: float = 1.0
    # "reference": L1 = w * sum |m| over the whole [L*D] master output, L2 = w * ||m||_2 (not
    # squared), each averaged over the batch (the code's il_utils.py); "per_module": this
    # project's earlier form, L1 averaged over modules and L2 squared per module.
    penalty_form: str = "reference"
    val_episodes: int = 50  # held-out expert episodes (paper: 500)
    # Sample from the student when it acts (after the expert's first iteration). The reference
    # code collects in eval mode: deterministic.
    stochastic_rollouts: bool = False
    # Clip the expert's labels to the action range [-1, 1]; the reference relabels with the
    # expert's unclipped deterministic action.
    clip_labels: bool = False
    net: NetConfig = field(default_factory=NetConfig)

    def __post_init__(self):
        for name in ("iterations", "num_envs", "steps_per_iter", "batch_size", "val_episodes"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if not (self.lr > 0 and math.isfinite(self.lr)) or not (
            self.noise_std >= 0 and math.isfinite(self.noise_std)
        ):
            raise ValueError(f"lr must be > 0 and noise_std >= 0, got {self.lr} and {self.noise_std}")
        if self.penalty not in PENALTIES:
            raise ValueError(f"penalty must be one of {', '.join(PENALTIES)}, got {self.penalty!r}")
        if not (self.jacobian_coef >= 0 and math.isfinite(self.jacobian_coef)):
            raise ValueError(f"jacobian_coef must be a finite number >= 0, got {self.jacobian_coef}")
        if self.penalty_form not in ("reference", "per_module"):
            raise ValueError(f"penalty_form must be 'reference' or 'per_module', got {self.penalty_form!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["net"] = self.net.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ImitationConfig:
        d = dict(d)
        d["net"] = NetConfig.from_dict(d["net"])
        return cls(**d)


def master_penalty(master: torch.Tensor, cfg: ImitationConfig) -> torch.Tensor:
    """The L1 / L2 ablations' penalty on the noise-free master output [B, L, D] (scalar)."""
    if cfg.penalty == "none":
        return master.new_zeros(())
    if cfg.penalty == "jacobian":
        raise ValueError("the Jacobian penalty needs the modules' output: jacobian_penalty()")
    if cfg.penalty_form == "per_module":
        per_module = master.abs().sum(-1) if cfg.penalty == "l1" else master.pow(2).sum(-1)
        return cfg.penalty_coef * per_module.mean()
    flat = master.reshape(master.shape[0], -1)
    per_sample = flat.abs().sum(-1) if cfg.penalty == "l1" else torch.linalg.vector_norm(flat, dim=-1)
    return cfg.penalty_coef * per_sample.mean()


def unit_projections(
    rows: int, dim: int, gen: torch.Generator | None, out: torch.Tensor | None = None
) -> torch.Tensor:
    """rows independent vectors uniform on the unit sphere of R^dim [rows, dim] (normalised
    normal draws from `gen`, into `out` when given)."""
    v = torch.randn(rows, dim, generator=gen) if out is None else out.normal_(generator=gen)
    return v.div_(torch.linalg.vector_norm(v, dim=1, keepdim=True))


def jacobian_sq_norm_estimate(mean: torch.Tensor, chunks: torch.Tensor, proj: torch.Tensor) -> torch.Tensor:
    """Unbiased estimates [B] of ||J_b||_F^2, J_b = d mean[b] / d chunks[b], the Jacobian of a
    sample's action mean [A] w.r.t. its master output [L, D]: A * ||v_b^T J_b||^2 with v_b =
    proj[b] uniform on the unit sphere (E[v v^T] = I / A; Hoffman, Roberts & Yaida 2019, "Robust
    Learning with Jacobian Regularization"; one projection per step, as they and the reference
    code use). One vector-Jacobian product gives every sample's, and in it every module's
    block: row b of mean depends on row b of chunks only, and a module's actions on its own
    chunk only, so v^T J is [B, L, D] with module m's block v_m^T J_m in chunk m. mean must be
    computed from chunks by differentiable-twice ops (not the fused module stack), and the
    estimate is differentiable (create_graph) so a penalty on it trains."""
    (vjp,) = torch.autograd.grad(mean, chunks, proj, create_graph=True)
    return mean.shape[1] * vjp.pow(2).sum(dim=(1, 2))


def jacobian_penalty(
    mean: torch.Tensor, chunks: torch.Tensor, proj: torch.Tensor, coef: float
) -> torch.Tensor:
    """The Jacobian ablation's penalty: coef * (1/2) * the batch mean of ||J_b||_F^2, estimated
    (jacobian_sq_norm_estimate). The 1/2 is the reference's (its JacobianReg: "(1/2) tr
    |dy/dx|^2", weighted by `--jac-weight`), so coef means what the reference's weight does."""
    return coef * 0.5 * jacobian_sq_norm_estimate(mean, chunks, proj).mean()


def _jacobian_loss(student, obs, labels, chunks, noise, proj, cfg: ImitationConfig) -> torch.Tensor:
    """NLL (with noise on the master output when `noise` is given: noise_std * the draw) + the
    Jacobian penalty at the noise-free master output [B, L, D] `chunks`, as the L1/L2 penalties
    are on it."""
    # The penalty's modules in plain torch ops (modules_output_reference): the fused module
    # stack's backward is hand-written and once_differentiable, so a create_graph gradient
    # through it comes back detached (tested: no error, no grad_fn) and the penalty would
    # train nothing. Here its gradient is exact.
    clean = student.modules_output_reference(obs, chunks)
    penalty = jacobian_penalty(clean, chunks, proj, cfg.jacobian_coef)
    mean = clean if noise is None else student.modules_output(obs, noise.add_(chunks))
    return -gaussian_log_prob(labels, mean, student.log_std).mean() + penalty


# -- the loss ------------------------------------------------------------------------------------
def imitation_loss(student, obs, labels, cfg: ImitationConfig, gen: torch.Generator | None) -> torch.Tensor:
    """NLL of expert actions labels [B, A] under the student at obs [B, obs_dim], with noise
    on the master output and the optional L1/L2/Jacobian penalty. Scalar. Draws from `gen`:
    the noise [B, L, D] (noise_std > 0), then the Jacobian penalty's projections [B, A]."""
    if cfg.penalty == "jacobian":
        chunks = student.master_output(obs)
        noise = None
        if cfg.noise_std > 0:
            noise = torch.randn(chunks.shape, generator=gen, dtype=chunks.dtype) * cfg.noise_std
        proj = unit_projections(len(obs), student.cfg.act_dim, gen)
        return _jacobian_loss(student, obs, labels, chunks, noise, proj, cfg)
    mean, master = student.action_mean(obs, noise_std=cfg.noise_std, generator=gen, return_master=True)
    loss = -gaussian_log_prob(labels, mean, student.log_std).mean()
    return loss + master_penalty(master, cfg) if cfg.penalty != "none" else loss


def noisy_loss(
    student, obs, labels, noise: torch.Tensor | None, cfg: ImitationConfig, proj: torch.Tensor | None = None
) -> torch.Tensor:
    """imitation_loss with the master's noise given: noise = noise_std * (the [B, L, D] normal
    draw student.action_mean would make), or None when noise_std is 0, and with the Jacobian
    penalty's projections proj [B, A] (unit_projections' draw). The same operations as
    imitation_loss on the same values (tests/memo/test_imitation_speed_paths.py); `noise` is
    overwritten with the noisy master output."""
    chunks = student.master_output(obs)
    if cfg.penalty == "jacobian":
        return _jacobian_loss(student, obs, labels, chunks, noise, proj, cfg)
    # action_mean's chunks + noise_std * eps, added into noise's buffer (addition commutes)
    noisy = chunks if noise is None else noise.add_(chunks)
    mean = student.modules_output(obs, noisy)
    loss = -gaussian_log_prob(labels, mean, student.log_std).mean()
    return loss + master_penalty(chunks, cfg) if cfg.penalty != "none" else loss


@torch.no_grad()
def nll(student, obs: torch.Tensor, labels: torch.Tensor, batch: int = 4096) -> float:
    """Mean noise-free NLL over a dataset [M, ...]."""
    total = 0.0
    for i in range(0, len(obs), batch):
        mean = student.action_mean(obs[i : i + batch])
        total += -gaussian_log_prob(labels[i : i + batch], mean, student.log_std).sum().item()
    return total / max(len(obs), 1)


def train_epoch(
    student, opt, obs, labels, cfg: ImitationConfig, gen: torch.Generator, prefetch: bool = False
) -> float:
    """One shuffled pass of Adam over the aggregated dataset. Returns the mean loss.

    Each minibatch is imitation_loss at obs[perm[i : i + batch]] with the master noise drawn
    after the permutation, minibatch after minibatch, from `gen`. With `prefetch`, those draws
    (a [1024, 17, 128] normal sample on centipede-12: ~10 ms, a sixth of the minibatch's step)
    and the gathers of the rows run on a second thread ahead of the minibatches this one
    trains on: nothing else draws from `gen` during the epoch, so they are the same numbers in
    the same order."""
    perm = torch.randperm(len(obs), generator=gen)
    losses = []
    with _Minibatches(student, obs, labels, perm, cfg, gen, threaded=prefetch) as batches:
        for x, y, noise, proj in batches:
            loss = noisy_loss(student, x, y, noise, cfg, proj)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(loss.item())
    return float(np.mean(losses))


class _Minibatches:
    """An epoch's minibatches (obs rows, label rows, noise_std * normal draw or None, the
    Jacobian penalty's projections or None), in
    `depth` sets of buffers allocated once per epoch (a fresh 9 MB noise tensor per minibatch
    paid its page faults again), prepared on a worker thread when `threaded`, else on the
    caller's when it asks. The caller asks for minibatch k once minibatch k - 1's step is done:
    then k - 1's buffers are handed to minibatch k - 1 + depth, which the worker prepares while
    the caller trains on the ones before it."""

    def __init__(self, student, obs, labels, perm, cfg: ImitationConfig, gen, threaded: bool, depth: int = 3):
        self.obs, self.labels, self.perm, self.cfg, self.gen = obs, labels, perm, cfg, gen
        self.starts = list(range(0, len(obs), cfg.batch_size))
        rows = min(cfg.batch_size, len(obs))
        noise_shape = (rows, student.n_modules, student.master_dim) if cfg.noise_std > 0 else None
        jacobian = cfg.penalty == "jacobian"
        self.slots = [
            (
                torch.empty(rows, obs.shape[1], dtype=obs.dtype),
                torch.empty(rows, labels.shape[1], dtype=labels.dtype),
                None if noise_shape is None else torch.empty(noise_shape),
                torch.empty(rows, student.cfg.act_dim) if jacobian else None,
            )
            for _ in range(min(depth if threaded else 1, len(self.starts)))
        ]
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="dagger-minibatches") if threaded else None
        self.futures: list[Future] = []

    def _prepare(self, k: int):
        """Minibatch k into slot k % depth (on the worker: one task at a time, in order)."""
        if self.pool is not None:
            torch.set_flush_denormal(True)  # the worker's own flag, as train() sets the caller's
        x, y, noise, proj = self.slots[k % len(self.slots)]
        idx = self.perm[self.starts[k] : self.starts[k] + self.cfg.batch_size]
        m = len(idx)
        torch.index_select(self.obs, 0, idx, out=x[:m])
        torch.index_select(self.labels, 0, idx, out=y[:m])
        if noise is not None:
            noise = noise[:m].normal_(generator=self.gen)
            if self.cfg.noise_std != 1.0:  # x * 1.0 is x
                noise.mul_(self.cfg.noise_std)
            noise = noise.detach()  # a fresh alias: noisy_loss's add_ joins it to the graph
        if proj is not None:  # drawn after the noise, as imitation_loss draws them
            proj = unit_projections(m, proj.shape[1], self.gen, out=proj[:m])
        return x[:m], y[:m], noise, proj

    def __enter__(self):
        if self.pool is not None:
            self.futures = [self.pool.submit(self._prepare, k) for k in range(len(self.slots))]
        return self

    def __iter__(self):
        depth = len(self.slots)
        for k in range(len(self.starts)):
            if self.pool is None:
                yield self._prepare(k)
                continue
            # asked for minibatch k: k - 1's step is done, its slot takes minibatch k - 1 + depth
            if k >= 1 and k - 1 + depth < len(self.starts):
                self.futures.append(self.pool.submit(self._prepare, k - 1 + depth))
            yield self.futures[k].result()

    def __exit__(self, *exc):
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


# -- rollouts ------------------------------------------------------------------------------------
@torch.inference_mode()
def rollout(
    env,
    actor,
    norm: RunningNorm,
    steps: int,
    gen: torch.Generator,
    stochastic: bool,
    obs: np.ndarray,
    out: torch.Tensor | None = None,
):
    """steps x num_envs transitions by `actor`; returns normalised obs [steps*N, obs_dim] (into
    `out` when given), finished-episode eval returns, and the env's next obs (rollouts continue
    across iterations)."""
    n = env.num_envs
    seen = torch.empty(steps * n, env.obs_dim) if out is None else out
    returns = []
    acc = np.zeros(n)
    for t in range(steps):
        x = norm(torch.as_tensor(obs), out=seen[t * n : (t + 1) * n])
        mean = actor.action_mean(x)
        a = mean + actor.log_std.exp() * torch.randn(mean.shape, generator=gen) if stochastic else mean
        obs, reward, term, trunc, info = env.step(a.clamp(-1, 1).numpy())
        acc += info.get("eval_return_term", reward)
        done = np.logical_or(term, trunc)
        returns.extend(acc[done].tolist())
        acc[done] = 0
    return seen, returns, obs


def expert_labels(expert, x: torch.Tensor, clip: bool) -> torch.Tensor:
    """The expert's deterministic actions at normalised obs x [M, obs_dim] -> [M, A]."""
    with torch.no_grad():
        y = expert.action_mean(x)
    return y.clamp(-1, 1) if clip else y


@torch.inference_mode()
def expert_dataset(
    env, expert, norm, episodes: int, seed: int, clip_labels: bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """Deterministic expert trajectories: (normalised obs [M, obs_dim], actions [M, A])."""
    obs = env.reset(seed=seed)
    xs, done_count = [], 0
    while done_count < episodes:
        x = norm(torch.as_tensor(obs))
        xs.append(x)
        obs, _, term, trunc, _ = env.step(expert.action_mean(x).clamp(-1, 1).numpy())
        done_count += int(np.logical_or(term, trunc).sum())
    x = torch.cat(xs)
    return x, expert_labels(expert, x, clip_labels)


# -- the stage -----------------------------------------------------------------------------------
class Aggregate:
    """The aggregated DAgger dataset: rows appended into two tensors allocated for the whole run
    (pages the run never reaches are never touched), where concatenating the iterations'
    chunks before each epoch copied the whole dataset again (~1 GB by iteration 175)."""

    def __init__(self, capacity: int, obs_dim: int, act_dim: int):
        self.capacity, self.size = capacity, 0
        self.obs, self.labels = torch.empty(capacity, obs_dim), torch.empty(capacity, act_dim)

    def _reserve(self, rows: int) -> None:
        if self.size + rows > self.capacity:  # more iterations than the config's: double
            self.capacity = max(2 * self.capacity, self.size + rows)
            obs, labels = (
                torch.empty(self.capacity, self.obs.shape[1]),
                torch.empty(self.capacity, self.labels.shape[1]),
            )
            obs[: self.size], labels[: self.size] = self.obs[: self.size], self.labels[: self.size]
            self.obs, self.labels = obs, labels

    def next_obs(self, rows: int) -> torch.Tensor:
        """The obs rows the next `rows` samples will take, for the rollout to write into."""
        self._reserve(rows)
        return self.obs[self.size : self.size + rows]

    def append(self, x: torch.Tensor, y: torch.Tensor) -> None:
        """Add samples (x may already be the rows next_obs gave)."""
        self._reserve(len(x))
        rows = slice(self.size, self.size + len(x))
        if x.data_ptr() != self.obs[rows].data_ptr():
            self.obs[rows] = x
        self.labels[rows] = y
        self.size += len(x)

    def tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """(obs [size, obs_dim], labels [size, act_dim]): views of the samples so far."""
        return self.obs[: self.size], self.labels[: self.size]


class Dagger:
    """DAgger's state between iterations (everything a checkpoint holds): the student, its
    optimiser, the generator, the aggregated dataset and the in-flight episodes."""

    def __init__(self, teacher, robot, env, cfg: ImitationConfig, seed: int, data_dir: Path):
        self.teacher, self.robot, self.env, self.cfg, self.data_dir = teacher, robot, env, cfg, data_dir
        self.pcfg = policy_config("modular", env, cfg.net)
        self.student = build_policy(self.pcfg)
        # foreach: the same arithmetic as the default per-tensor loop, bit for bit, in fewer calls
        self.opt = torch.optim.Adam(self.student.parameters(), lr=cfg.lr, foreach=True)
        self.gen = torch.Generator().manual_seed(seed)
        # The minibatches prepared on a second thread when the run owns the cores (its physics
        # steps on more than one thread), as PPO's critic thread: the same numbers either way.
        self.prefetch = getattr(env, "nthread", 1) > 1
        self.iteration, self.best = 0, math.inf
        self.data = Aggregate(cfg.iterations * cfg.steps_per_iter * cfg.num_envs, env.obs_dim, env.act_dim)
        self.env_obs = env.reset(seed=seed)

    def state_dict(self) -> dict:
        cfg = self.cfg
        return {
            "policy_config": self.pcfg.to_dict(),
            "policy": self.student.state_dict(),
            "optimizer": self.opt.state_dict(),
            "normalizer": self.teacher.norm.state_dict(),
            "torch_rng": self.gen.get_state(),
            "iteration": self.iteration,
            "best_val_nll": self.best,
            "global_step": self.iteration * cfg.steps_per_iter * cfg.num_envs,
            "robot": robot_record(self.robot),
            "task": self.teacher.config["task"],
            "env_state": self.env.get_state(),
            "env_obs": self.env_obs.copy(),
            "global_rng": global_rng_states(),
        }

    def load_state_dict(self, ck: dict) -> None:
        """Continue from a checkpoint: mid-episode, with the dataset of the iterations before it."""
        self.student.load_state_dict(ck["policy"])
        self.opt.load_state_dict(ck["optimizer"])
        self.opt.param_groups[0]["foreach"] = True  # checkpoints written before it hold None
        self.gen.set_state(ck["torch_rng"])
        self.iteration, self.best = ck["iteration"], ck["best_val_nll"]
        self.env.set_state(ck["env_state"])
        self.env_obs = ck["env_obs"].copy()
        restore_global_rng_states(ck["global_rng"])
        self.data = Aggregate(self.data.capacity, self.env.obs_dim, self.env.act_dim)
        for x, y in _load_chunks(self.data_dir, self.iteration):
            self.data.append(x, y)

    def collect(self) -> list[float]:
        """This iteration's rollout (the expert acts in the first, the student after), relabelled
        by the expert, saved and added to the dataset. Returns its finished episodes' eval returns."""
        cfg, it = self.cfg, self.iteration
        actor = self.teacher.policy if it == 0 else self.student
        stochastic = cfg.stochastic_rollouts and it > 0
        rows = cfg.steps_per_iter * self.env.num_envs
        x, returns, self.env_obs = rollout(
            self.env, actor, self.teacher.norm, cfg.steps_per_iter, self.gen, stochastic, self.env_obs,
            out=self.data.next_obs(rows),
        )  # fmt: skip
        y = expert_labels(self.teacher.policy, x, cfg.clip_labels)
        _save_chunk(self.data_dir, it, x, y)
        self.data.append(x, y)
        return returns

    def train(self) -> float:
        """One epoch over the aggregated dataset. Returns its mean training loss."""
        torch.set_num_threads(1)  # 2 threads collapse under CPU contention (docs/MEMO.md)
        with flush_denormals():
            return train_epoch(
                self.student, self.opt, *self.data.tensors(), self.cfg, self.gen, prefetch=self.prefetch
            )

    def iterate(self, val_obs: torch.Tensor, val_act: torch.Tensor) -> tuple[dict, bool]:
        """Collect, relabel, aggregate, train one epoch, validate. Returns (metrics row, improved)."""
        cfg, it, t0 = self.cfg, self.iteration, time.perf_counter()
        returns = self.collect()
        train_nll = self.train()
        val = nll(self.student, val_obs, val_act)
        torch.set_num_threads(1)
        improved = val < self.best
        self.best, self.iteration = min(self.best, val), it + 1
        row = {
            "iteration": it + 1,
            "steps": (it + 1) * cfg.steps_per_iter * cfg.num_envs,
            "dataset": self.data.size,
            "train_loss": train_nll,
            "val_nll": val,
            "best_val_nll": self.best,
            "eval_return": float(np.mean(returns)) if returns else float("nan"),
            "actor": "expert" if it == 0 else "student",
            "seconds": time.perf_counter() - t0,
        }
        return row, improved


def imitation_run_config(expert_dir, teacher, robot, cfg: ImitationConfig, seed: int) -> dict:
    """What `memo imitate` was asked to do: saved as config.yaml."""
    ecfg = teacher.config
    return {
        "stage": "imitate",
        "expert": str(expert_dir),
        "robot": ecfg["robot"],
        "robot_name": robot.name,
        "family": robot_family(robot),
        "task": ecfg["task"],
        "policy": "modular",
        "seed": seed,
        "env_options": ecfg["env_options"],
        "imitation": cfg.to_dict(),
    }


def imitate(
    expert_dir,
    out,
    cfg: ImitationConfig,
    seed: int = 0,
    resume: bool = False,
    show_progress: bool = True,
    keep_dagger_data: bool = False,
) -> RunDir:
    """DAgger into a modular student at `out`. The aggregated dataset (RUN/dagger/) exists for
    --resume only and is deleted once the last iteration's checkpoint is written (75 MB per claw
    imitation), unless `keep_dagger_data`."""
    teacher = load_run_policy(expert_dir)
    robot = load_run_robot(expert_dir, teacher.config)
    check_robot(robot, teacher.checkpoint["robot"]["partition"], str(teacher.path))
    task, options = teacher.config["task"], teacher.config["env_options"]
    run = RunDir.open(out, resume)
    if resume:
        stored = run.read_config()
        cfg, seed = ImitationConfig.from_dict(stored["imitation"]), stored["seed"]
        checkpoint = run.load_checkpoint()
        if checkpoint["iteration"] >= cfg.iterations:
            return run  # finished: nothing to do (and its DAgger data may be deleted)
    env = make_env(robot, task, cfg.num_envs, seed, options)
    dagger = Dagger(teacher, robot, env, cfg, seed, run.path / "dagger")
    if resume:
        dagger.load_state_dict(checkpoint)
    else:
        run.create()
        run.write_config(imitation_run_config(expert_dir, teacher, robot, cfg, seed))
        run.write_robot(robot)
    torch.set_num_threads(1)
    val_env = make_env(robot, task, cfg.num_envs, seed + 7_919, options)
    val_obs, val_act = expert_dataset(
        val_env, teacher.policy, teacher.norm, cfg.val_episodes, seed + 7_919, cfg.clip_labels
    )
    metrics = Metrics(run, resume_from_update=dagger.iteration if resume else None, key="iteration")
    try:
        with Progress(
            f"imitate {robot.name}", total=cfg.iterations, done=dagger.iteration, enabled=show_progress
        ) as bar:
            while dagger.iteration < cfg.iterations:
                row, improved = dagger.iterate(val_obs, val_act)
                if improved:
                    run.save_best(dagger.state_dict())
                # Row first, then the checkpoint: a death between the two leaves one row too
                # many, which the resume cuts; the other order would lose a row.
                metrics.log(row)
                run.save_checkpoint(dagger.state_dict())
                bar.update(dagger.iteration, row)
    finally:
        metrics.close()
    if not keep_dagger_data:
        shutil.rmtree(run.path / "dagger", ignore_errors=True)
    return run


def _save_chunk(d: Path, it: int, x: torch.Tensor, y: torch.Tensor) -> None:
    d.mkdir(exist_ok=True)
    save_torch(d / f"iter_{it:04d}.pt", {"obs": x.clone(), "labels": y.clone()})


def _load_chunks(d: Path, upto: int) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """The aggregated DAgger data of iterations < upto (resume): (obs, labels) per iteration."""
    chunks = []
    for it in range(upto):
        p = d / f"iter_{it:04d}.pt"
        if not p.is_file():
            raise RunError(f"--resume: {p} is missing; the DAgger dataset cannot be rebuilt")
        c = torch.load(p, weights_only=True)
        chunks.append((c["obs"], c["labels"]))
    return chunks

"""What bounds the modular PPO update: its arithmetic, against this machine's GEMM rate.

    .venv/bin/python benchmarks/update_flops.py [--robot robots/centipede-12.yaml] [--minibatch 64]

Counts the floating-point operations of one minibatch's PPO loss, forward and backward, with
torch's own counter (torch.utils.flop_counter.FlopCounterMode: every matmul the real code runs,
by module), for the MLP policy, the modular policy, and the modular policy as a transfer trains
it (module networks frozen). Then times, on one thread, a plain GEMM of the master's largest
layer at that minibatch, and prints the least time an update (epochs x minibatches of that
size) could take at that rate, beside the time memo's update takes here (its own timer, median
of --rounds updates).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode


def minibatch_flops(policy, obs_dim: int, act_dim: int, rows: int) -> float:
    from memo.ppo import PPOConfig, ppo_loss

    gen = torch.Generator().manual_seed(0)
    mb = {
        "obs": torch.randn(rows, obs_dim, generator=gen),
        "actions": torch.randn(rows, act_dim, generator=gen),
        "logp": torch.randn(rows, generator=gen),
        "adv": torch.randn(rows, generator=gen),
        "returns": torch.randn(rows, generator=gen),
        "values": torch.randn(rows, generator=gen),
    }
    counter = FlopCounterMode(display=False)
    with counter:
        loss, _ = ppo_loss(policy, mb, PPOConfig(total_steps=rows, num_envs=1, num_steps=rows, minibatches=1))
        loss.backward()
    return float(counter.get_total_flops())


def gemm_rate(rows: int, k: int, n: int, repeats: int = 200) -> float:
    """FLOP/s of [rows, k] @ [k, n] on one thread (the best of 5 timings)."""
    a, b = torch.randn(rows, k), torch.randn(k, n)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(repeats):
            torch.mm(a, b)
        best = min(best, (time.perf_counter() - t) / repeats)
    return 2 * rows * k * n / best


def measured_update_s(env, kind: str, frozen: bool, minibatches: int, rounds: int) -> float:
    from memo.networks import NetConfig, build_policy, policy_config
    from memo.ppo import PPO, PPOConfig

    torch.manual_seed(0)
    policy = build_policy(policy_config(kind, env, NetConfig()))
    if frozen:
        for p in policy.modules_by_type.parameters():
            p.requires_grad_(False)
    cfg = PPOConfig(total_steps=10**7, num_envs=env.num_envs, num_steps=256, minibatches=minibatches)
    trainer = PPO(env, policy, cfg)
    trainer.iterate()
    rollout, _ = trainer.collect()
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        trainer.update(rollout)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="robots/centipede-12.yaml")
    ap.add_argument("--minibatch", type=int, default=64, help="rows per minibatch (8 x 256 / 32 = 64)")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    import morphogen
    from memo.networks import NetConfig, build_policy, policy_config
    from morphogen.envs import make_env

    torch.set_num_threads(1)
    env = make_env(morphogen.build_file(a.robot), task="locomotion-frozen", num_envs=8, seed=0, nthread=1)
    batch, epochs = 8 * 256, 10
    minibatches = batch // a.minibatch
    updates = epochs * minibatches
    master_out = None
    print(f"{a.robot}: minibatch {a.minibatch}, {epochs} epochs x {minibatches} minibatches per update")
    print(
        "| policy | MFLOP per minibatch (fwd + bwd) | GFLOP per update | bound at the GEMM rate (s) | memo's update (s) | bound / memo |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    rows = []
    for kind, frozen in (("mlp", False), ("modular", False), ("modular", True)):
        torch.manual_seed(0)
        policy = build_policy(policy_config(kind, env, NetConfig()))
        if frozen:
            for p in policy.modules_by_type.parameters():
                p.requires_grad_(False)
        if kind == "modular":
            master_out = policy.n_modules * policy.master_dim
        flops = minibatch_flops(policy, env.obs_dim, env.act_dim, a.minibatch)
        rows.append((kind, frozen, flops))
    rate = gemm_rate(a.minibatch, NetConfig().master_dim, master_out)
    for kind, frozen, flops in rows:
        bound = flops * updates / rate
        took = measured_update_s(env, kind, frozen, minibatches, a.rounds)
        name = f"{kind}{' (transfer: modules frozen)' if frozen else ''}"
        print(
            f"| {name} | {flops / 1e6:.1f} | {flops * updates / 1e9:.1f} | {bound:.3f} | {took:.3f} | {bound / took:.2f} |"
        )
    print(
        f"\nGEMM rate, one thread, [{a.minibatch}, {NetConfig().master_dim}] @ [{NetConfig().master_dim}, "
        f"{master_out}] (the master's output layer): {rate / 1e9:.0f} GFLOP/s"
    )


if __name__ == "__main__":
    main()

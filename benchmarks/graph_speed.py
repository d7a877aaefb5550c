"""NerveNet's node states, forward + backward on one minibatch: the policy's own code against
two variants, with the arithmetic's GEMM bound (docs/BASELINES.md, "Where NerveNet's time goes").

    .venv/bin/python benchmarks/graph_speed.py [--robots centipede-6 centipede-12] [--compile]

  current   NerveNetPolicy.node_states (memo/networks/graph.py)
  dense     the same weights; the two message layers as one, index_add / cat as dense
            adjacency matmuls (its states are checked equal to the current's, 1e-6)
  compiled  torch.compile of node_states (--compile; inductor needs a C++ compiler, ~1.5 min)
CPU time (time.process_time), one torch thread, 64 rows; rounds alternate the rows so a slow
spell of a shared machine hits all alike; medians and the median per-round ratio to current.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

ROOT = Path(__file__).resolve().parents[1]


def dense_variant(pol):
    """node_states with one fused message layer and dense, degree-scaled adjacency matrices."""
    parent = pol._parent.numpy()
    n, inv = len(parent) + 1, pol._inv_degree[0, :, 0].numpy()
    down, up = np.zeros((n, n), np.float32), np.zeros((n, n), np.float32)
    for j, p in enumerate(parent):
        down[j + 1, p] = 1.0  # child j + 1 hears its parent's down message
        up[p, j + 1] = 1.0  # parent p hears child j + 1's up message
    p_down, p_up = torch.as_tensor(down * inv[:, None]), torch.as_tensor(up * inv[:, None])

    def states(obs):
        B, H = obs.shape[0], pol.hidden
        h = pol.initial_states(obs)
        w = torch.cat([pol.messages["down"].weight, pol.messages["up"].weight])
        b = torch.cat([pol.messages["down"].bias, pol.messages["up"].bias])
        for _ in range(pol.steps):
            m = torch.tanh(F.linear(h, w, b))  # [B, N, 2H]
            agg = torch.matmul(p_down, m[..., :H]) + torch.matmul(p_up, m[..., H:])
            h = pol.update(agg.reshape(B * n, H), h.reshape(B * n, H)).view(B, n, H)
        return h

    return states


def gflop(pol, rows: int) -> float:
    """Forward + backward GEMM arithmetic of the propagation: per step and node, the two
    message layers (2 x 2H^2 flops) and the GRU's two [H, 3H] products (2 x 6H^2); backward 2x."""
    n, H = len(pol._parent) + 1, pol.hidden
    return 3 * pol.steps * rows * n * (4 * H * H + 12 * H * H) / 1e9


def main() -> None:
    from memo.envs import load_robot, make_env
    from memo.networks import NetConfig, build_policy, policy_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="+", default=["centipede-6", "centipede-12"])
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--compile", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for name in args.robots:
        robot = load_robot(ROOT / "robots" / f"{name}.yaml")
        env = make_env(robot, "locomotion-frozen", 2, 0)
        torch.manual_seed(0)
        pol = build_policy(policy_config("nervenet", env, NetConfig()))
        obs = torch.randn(64, env.obs_dim)
        rows = {"current": pol.node_states, "dense": dense_variant(pol)}
        if args.compile:
            rows["compiled"] = torch.compile(pol.node_states, dynamic=False)
        for label, fn in rows.items():
            diff = (fn(obs) - pol.node_states(obs)).abs().max().item()
            assert diff < 1e-5, f"{label}: states differ by {diff}"

        def step(fn, pol=pol, obs=obs):
            for p in pol.parameters():
                p.grad = None
            fn(obs).pow(2).sum().backward()

        for fn in rows.values():  # warm-up (and compile)
            step(fn)
        times: dict[str, list[float]] = {k: [] for k in rows}
        for r in range(args.rounds):
            order = list(rows.items())
            for label, fn in order[r % len(order) :] + order[: r % len(order)]:
                t = time.process_time()
                for _ in range(10):
                    step(fn)
                times[label].append((time.process_time() - t) / 10)
        base = np.array(times["current"])
        work = gflop(pol, 64)
        print(f"{name}: {work:.2f} GFLOP of GEMMs per forward + backward (64 rows)")
        for label, ts in times.items():
            med = float(np.median(ts))
            ratio = float(np.median(np.array(ts) / base))
            print(f"  {label:<9} {med * 1e3:6.1f} ms  {work / med:5.0f} GFLOP/s  {ratio:.2f} of current")


if __name__ == "__main__":
    main()

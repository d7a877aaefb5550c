"""Policies: an MLP (expert, RL-from-scratch baseline), the MeMo modular policy, and the
baselines that read the body graph: NerveNet-Conv and a MetaMorph-style transformer.

Each maps a *normalised* observation [B, obs_dim] to a Gaussian over actions [B, act_dim] and a
value [B]. `PolicyConfig` is everything needed to rebuild a network; it is saved beside every
checkpoint so `load_policy(path)` works without the code that trained it.
"""

from memo.networks.config import (  # noqa: F401
    GRAPH_KINDS,
    KINDS,
    NetConfig,
    PolicyConfig,
    build_policy,
    load_policy,
    policy_config,
)
from memo.networks.graph import NerveNetPolicy, body_graph  # noqa: F401
from memo.networks.mlp import MLPPolicy, mlp  # noqa: F401
from memo.networks.modular import ModularPolicy  # noqa: F401
from memo.networks.transformer import MetaMorphPolicy  # noqa: F401

"""MeMo as its authors' code builds it (the reference defaults), checked piece by piece: what the
master and the critic read, the modular forward's index gathers against a plain loop, the
ablation penalties, PPO's value clipping, batch advantage normalisation and lr horizon, the
transfer's learned log-std and fresh normaliser, and no observation index arithmetic in memo."""

import re
from pathlib import Path

import numpy as np
import pytest
import torch
from fake_env import modular_config

import morphogen
from memo.imitation import ImitationConfig, master_penalty
from memo.networks import PolicyConfig, build_policy
from memo.ppo import PPOConfig, normalize_batch_advantages, value_loss
from morphogen.envs.structure import ObservationStructure

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = sorted((ROOT / "robots").glob("*.yaml"))


def _policy(partition, master_input="full", critic_input="full", g=16, q=14, d=8, seed=0):
    cfg = modular_config(partition, g, q, d, (6, 5), master_input=master_input, critic_input=critic_input)
    s = cfg.structure
    torch.manual_seed(seed)
    policy = build_policy(cfg)
    with torch.no_grad():  # random weights everywhere, biases included (they start at zero)
        for p in policy.parameters():
            p.normal_(0, 0.5)
    return policy, s


def _loop_forward(policy, partition, g: int, q: int, obs: torch.Tensor, chunks: torch.Tensor) -> torch.Tensor:
    """The modular forward written plainly: module by module, slot by slot, one MLP each, the
    local obs read from the layout's definition [global | joint 0 | joint 1 | ...]."""
    out, joint = [], 0
    for mi, m in enumerate(partition.modules):
        net = policy.modules_by_type[m.type]
        for slot in range(len(m.joints)):
            local = obs[:, g + q * joint : g + q * (joint + 1)]
            x = torch.cat([chunks[:, mi], local], dim=1)
            for layer in range(len(net.weights)):
                x = x @ net.weights[layer][slot] + net.biases[layer][slot, 0]
                if layer < len(net.weights) - 1:
                    x = torch.tanh(x)
            out.append(x[:, 0])
            joint += 1
    return torch.stack(out, dim=1)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda p: p.stem)
def test_modular_forward_equals_a_plain_per_module_per_slot_loop(robot):
    partition = morphogen.build_file(robot).partition
    policy, s = _policy(partition)
    gen = torch.Generator().manual_seed(1)
    obs = torch.randn(5, s.size, generator=gen)
    chunks = torch.randn(5, len(partition.modules), 8, generator=gen).requires_grad_()
    got = policy.modules_output(obs, chunks)
    want = _loop_forward(policy, partition, 16, 14, obs, chunks)
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)
    # and the gradients: w.r.t. the chunks and every module weight
    g1 = torch.autograd.grad(
        got.square().sum(), [chunks, *policy.modules_by_type.parameters()], allow_unused=True
    )
    g2 = torch.autograd.grad(
        want.square().sum(), [chunks, *policy.modules_by_type.parameters()], allow_unused=True
    )
    for a, b in zip(g1, g2, strict=True):
        if a is None or b is None:
            assert a is None and b is None
        else:
            torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


def test_swapping_two_legs_local_inputs_swaps_their_actions_only():
    partition = morphogen.build_file(ROOT / "robots/centipede-6.yaml").partition
    policy, s = _policy(partition)
    obs = torch.randn(3, s.size)
    chunks = torch.randn(3, len(partition.modules), 8)
    legs = [i for i, m in enumerate(s.modules) if m.type == "leg"][:2]
    a, b = (s.modules[i].joint_ids for i in legs)
    swapped, sw_chunks = obs.clone(), chunks.clone()
    for ja, jb in zip(a, b, strict=True):
        swapped[:, s.joint_slice(ja)], swapped[:, s.joint_slice(jb)] = (
            obs[:, s.joint_slice(jb)],
            obs[:, s.joint_slice(ja)],
        )
    sw_chunks[:, legs[0]], sw_chunks[:, legs[1]] = chunks[:, legs[1]], chunks[:, legs[0]]
    out, out_sw = policy.modules_output(obs, chunks), policy.modules_output(swapped, sw_chunks)
    torch.testing.assert_close(out_sw[:, list(a)], out[:, list(b)])
    torch.testing.assert_close(out_sw[:, list(b)], out[:, list(a)])


@pytest.mark.parametrize("part", ["master", "critic"])
def test_master_and_critic_read_the_full_observation_by_default(part):
    partition = morphogen.build_file(ROOT / "robots/centipede-6.yaml").partition
    policy, s = _policy(partition)
    net = policy.master if part == "master" else policy.critic
    assert net[0].in_features == s.size  # the first layer takes the whole observation
    fn = policy.master_output if part == "master" else policy.value
    obs = torch.randn(4, s.size)
    moved = obs.clone()
    moved[:, s.joint_slice(s.n_joints - 1)] += 1.0  # the last joint's local part only
    assert not torch.allclose(fn(obs), fn(moved))


@pytest.mark.parametrize("part", ["master", "critic"])
def test_the_global_setting_reads_the_global_part_only(part):
    partition = morphogen.build_file(ROOT / "robots/centipede-6.yaml").partition
    policy, s = _policy(partition, master_input="global", critic_input="global")
    net = policy.master if part == "master" else policy.critic
    assert net[0].in_features == s.global_dim
    fn = policy.master_output if part == "master" else policy.value
    obs = torch.randn(4, s.size)
    moved = obs.clone()
    moved[:, s.global_dim :] += 1.0
    torch.testing.assert_close(fn(obs), fn(moved))


def test_policy_config_round_trips_and_reads_format_1():
    partition = morphogen.build_file(ROOT / "robots/centipede-6.yaml").partition
    policy, s = _policy(partition, critic_input="global")
    cfg = PolicyConfig.from_dict(policy.cfg.to_dict())
    assert cfg.partition == partition and cfg.structure == s and cfg.critic_input == "global"
    old = {
        k: v for k, v in policy.cfg.to_dict().items() if k not in ("format", "master_input", "critic_input")
    }
    old["partition"], old["structure"] = partition.to_dict(), {"global_dim": 16, "local_dim": 14}
    cfg1 = PolicyConfig.from_dict(old)  # what the shipped pretrained runs hold
    assert (cfg1.master_input, cfg1.critic_input) == ("global", "global") and cfg1.structure == s
    with pytest.raises(ValueError, match="format 9"):
        PolicyConfig.from_dict({**policy.cfg.to_dict(), "format": 9})


def test_reference_penalties_are_over_the_whole_master_vector():
    master = torch.randn(7, 5, 4)  # [B, L, D]
    flat = master.reshape(7, -1)
    l1 = master_penalty(master, ImitationConfig(penalty="l1", penalty_coef=0.1))
    l2 = master_penalty(master, ImitationConfig(penalty="l2", penalty_coef=0.1))
    torch.testing.assert_close(l1, 0.1 * flat.abs().sum(1).mean())
    torch.testing.assert_close(l2, 0.1 * flat.norm(dim=1).mean())  # the norm, not its square
    old_l1 = master_penalty(
        master, ImitationConfig(penalty="l1", penalty_coef=0.1, penalty_form="per_module")
    )
    old_l2 = master_penalty(
        master, ImitationConfig(penalty="l2", penalty_coef=0.1, penalty_form="per_module")
    )
    torch.testing.assert_close(old_l1, l1 / 5)  # averaged over modules: 1/L of the reference
    torch.testing.assert_close(old_l2, 0.1 * master.pow(2).sum(-1).mean())


class _Critic(torch.nn.Module):
    def __init__(self, values):
        super().__init__()
        self.v = torch.nn.Parameter(values)

    def value(self, obs):
        return self.v


def test_value_loss_is_clipped_around_the_rollouts_values():
    old, returns = torch.zeros(3), torch.tensor([1.0, 1.0, -1.0])
    new = torch.tensor([0.5, 2.0, 0.1])
    mb = {"obs": torch.zeros(3, 1), "returns": returns, "values": old}
    clipped = value_loss(_Critic(new), mb, PPOConfig(clip=0.2))
    v_clip = old + (new - old).clamp(-0.2, 0.2)
    want = 0.5 * torch.max((new - returns) ** 2, (v_clip - returns) ** 2).mean()
    torch.testing.assert_close(clipped, want)
    plain = value_loss(_Critic(new), mb, PPOConfig(clip_value_loss=False))
    torch.testing.assert_close(plain, 0.5 * ((new - returns) ** 2).mean())
    assert clipped > plain  # the clipped error is never below the plain one


def test_batch_advantage_normalisation_and_lr_horizon():
    adv = torch.randn(1000) * 3 + 2
    out = normalize_batch_advantages(adv)
    torch.testing.assert_close(out, (adv - adv.mean()) / (adv.std() + 1e-5))
    cfg = PPOConfig(total_steps=300_000, num_envs=8, num_steps=256)
    assert cfg.lr_horizon_updates == 8_000_000 // 2048  # reference: decays over 8M steps
    assert (
        PPOConfig(total_steps=300_000, num_envs=8, num_steps=256, lr_horizon_steps=None).lr_horizon_updates
        == 146
    )


def test_no_observation_index_arithmetic_in_memo():
    """memo reads every observation layout from morphogen's ObservationStructure."""
    pattern = re.compile(r"global_dim\s*\+|\+\s*global_dim|local_dim\s*\*|\*\s*local_dim|obs\[:, :\s*\w*dim")
    offenders = [
        f"{path.relative_to(ROOT)}:{i}: {line.strip()}"
        for path in sorted((ROOT / "memo").rglob("*.py"))
        for i, line in enumerate(path.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert offenders == []


def test_the_structure_gives_every_index_the_policy_uses():
    partition = morphogen.build_file(ROOT / "robots/hybrid-6.yaml").partition
    s = ObservationStructure.from_partition(partition, 16, 14)
    for t in s.types:
        group = s.type_group(t)
        for m, mi in enumerate(group.module_ids):
            assert s.modules[mi].type == t
            np.testing.assert_array_equal(group.joint_ids[m], s.modules[mi].joint_ids)
            for k, j in enumerate(group.joint_ids[m]):
                jslice = s.joint_slice(int(j))
                np.testing.assert_array_equal(group.local_columns[m, k], np.arange(jslice.start, jslice.stop))


def test_grasping_runs_take_the_reference_grasping_frame_and_lr_decay(tmp_path):
    """The reference's grasping envs observe each joint's pose at rest (DiffHand's get_ori():
    the joints' initial transforms), and its claw commands decay the lr to 0 within each run;
    locomotion keeps the live world rotation and the 8M-step horizon. `memo train` records the
    task's values when none is given."""
    import yaml
    from typer.testing import CliRunner

    from memo.cli import app

    tiny = ["--steps", "64", "--num-envs", "2", "--num-steps", "32", "--minibatches", "2", "--quiet"]
    for robot, task, frame, horizon in [
        ("claw-4", "grasp-cube", "rest", None),
        ("centipede-6", "locomotion-frozen", "module", 8_000_000),
    ]:
        out = tmp_path / robot
        args = ["train", ROOT / f"robots/{robot}.yaml", "--task", task, "--out", out, *tiny]
        r = CliRunner().invoke(app, [str(a) for a in args])
        assert r.exit_code == 0, r.output
        config = yaml.safe_load((out / "config.yaml").read_text())
        assert config["env_options"]["local_frame"] == frame
        assert config["ppo"]["lr_horizon_steps"] == horizon


def test_the_claw_experiments_plan_the_grasping_frame(tmp_path):
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    for name, frame in [("claw-4-to-5", "rest"), ("centipede-6-to-12", "module")]:
        jobs = plan(load_experiment(ROOT / f"experiments/{name}.yaml"), "cpu", tmp_path / name)
        trained = [j for j in jobs if j.args[0] == "train"]  # experts, RL (Modular), RL (MLP)
        assert trained and all(j.args[j.args.index("--local-frame") + 1] == frame for j in trained)
        assert not any("--lr-horizon" in j.args for j in jobs)  # the task's reference decay


@pytest.mark.parametrize(
    "name", ["claw-4-to-5-log-std-0", "claw-4-to-3-log-std-0", "claw-4-cube-to-sphere-log-std-0"]
)
def test_a_spec_that_changes_only_the_transfer_shares_its_pretraining(tmp_path, name):
    """The claw's log-std-0 specs reuse claw-4-to-5's experts and imitations (their settings
    differ in the transfer's initial log-std only) and pass that log-std to their transfers alone."""
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    runs = tmp_path / "runs"
    spec = load_experiment(ROOT / f"experiments/{name}.yaml")
    jobs = plan(spec, "cpu", runs / spec.name / "cpu")
    home = str(runs / "claw-4-to-5" / "cpu")
    assert all(j.home == home for j in jobs if j.name.startswith("pretrain/"))
    transfers = [j for j in jobs if j.args[0] == "transfer"]
    assert transfers and all(j.args[j.args.index("--log-std") + 1] == "0.0" for j in transfers)
    assert not any("--log-std" in j.args for j in jobs if j.args[0] != "transfer")
    reference = plan(
        load_experiment(ROOT / "experiments/claw-4-to-5.yaml"), "cpu", runs / "claw-4-to-5" / "cpu"
    )
    assert not any("--log-std" in j.args for j in reference)  # the CLI's -1.0


def test_a_modular_teacher_is_imitated_beside_the_expert_s_imitation(tmp_path):
    """teacher: rl-modular imitates RL (Modular)'s pretraining (no expert planned), its imitation
    named apart in the shared home, where the expert's imitation keeps its name and command."""
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    runs = tmp_path / "runs"
    spec = load_experiment(ROOT / "experiments/centipede-6-task-transfer-modular-teacher.yaml")
    jobs = {j.name: j for j in plan(spec, "cpu", runs / spec.name / "cpu")}
    home = runs / "centipede-6-to-12" / "cpu"
    for seed in spec.seeds:
        imitation = jobs[f"pretrain/seed{seed}/memo-from-rl-modular"]
        teacher = f"pretrain/seed{seed}/rl-modular"
        assert imitation.after == (teacher,) and imitation.home == str(home)
        assert imitation.args[imitation.args.index("--expert") + 1] == str(home / teacher)
        transfers = [j for j in jobs.values() if j.args[0] == "transfer" and j.seed == seed]
        assert len(transfers) == 3 and all(j.after == (imitation.name,) for j in transfers)
    assert not any(name.endswith("/expert") for name in jobs)
    shared = {
        j.name: j for j in plan(load_experiment(ROOT / "experiments/centipede-6-to-12.yaml"), "cpu", home)
    }
    assert shared["pretrain/seed0/memo"].args[
        shared["pretrain/seed0/memo"].args.index("--expert") + 1
    ] == str(home / "pretrain/seed0/expert")
    assert jobs["pretrain/seed0/rl-modular"].args == shared["pretrain/seed0/rl-modular"].args  # one run


def test_observation_statistics_per_step_unless_a_spec_keeps_pretraining_per_rollout(tmp_path):
    """The reference's per-step statistics (the CLI's default) in every shipped spec's stages;
    `pretrain_obs_norm_update: rollout` plans a spec's pretraining as it ran before 2026-12-15
    (per rollout), its transfers still per step."""
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    def mode(job):
        return job.arg("--obs-norm-update") or "step"

    kept = tmp_path / "claw-4-to-5-kept.yaml"
    text = (
        (ROOT / "experiments/claw-4-to-5.yaml")
        .read_text()
        .replace("name: claw-4-to-5", "name: claw-4-to-5-kept")
    )
    kept.write_text(
        text.replace("../robots/", f"{ROOT}/robots/") + "settings: {pretrain_obs_norm_update: rollout}\n"
    )
    for path, pretrain in [
        (ROOT / "experiments/centipede-6-to-24.yaml", "step"),
        (ROOT / "experiments/claw-4-to-5.yaml", "step"),
        (ROOT / "experiments/hybrid-6-to-10.yaml", "step"),
        (kept, "rollout"),
    ]:
        spec = load_experiment(path)
        jobs = plan(spec, "cpu", tmp_path / spec.name / "cpu")
        ppo_pretraining = [j for j in jobs if j.name.startswith("pretrain/") and j.args[0] == "train"]
        transfers = [j for j in jobs if j.robot]
        assert ppo_pretraining and {mode(j) for j in ppo_pretraining} == {pretrain}, path
        assert transfers and {mode(j) for j in transfers} == {"step"}, path


def test_the_expert_and_rl_mlp_have_the_reference_layers():
    """docs/MEMO.md item 12: `--hidden reference` is the reference's expert, obs -> D -> L x D ->
    actions (its last layer DiagGaussian's, gain 1), critic D -> D (centipede-6: 8 modules, 1024
    wide, as its README's 6-leg expert; claw-4: 5, 320); the default, and every config written
    before, 64 x 64."""
    from memo.envs import load_robot, make_env
    from memo.networks import NetConfig, policy_config

    def layers(net):
        return [tuple(m.weight.shape) for m in net if isinstance(m, torch.nn.Linear)]

    for robot, task, d, width in [
        ("centipede-6", "locomotion-frozen", 128, 1024),
        ("claw-4", "grasp-cube", 64, 320),
    ]:
        env = make_env(load_robot(ROOT / f"robots/{robot}.yaml"), task, 1, 0)
        torch.manual_seed(0)
        policy = build_policy(policy_config("mlp", env, NetConfig(hidden=None, master_dim=d)))
        obs, act = env.obs_dim, env.act_dim
        assert layers(policy.actor) == [(d, obs), (width, d), (act, width)]
        assert layers(policy.critic) == [(d, obs), (d, d), (1, d)]
        # the last layer at gain 1: an orthogonal [act, width] block has unit singular values
        assert torch.allclose(torch.linalg.svdvals(policy.actor[-1].weight), torch.ones(act), atol=1e-5)
        old = build_policy(policy_config("mlp", env, NetConfig(master_dim=d)))
        assert layers(old.actor) == [(64, obs), (64, 64), (act, 64)] and layers(old.critic)[-1] == (1, 64)
        assert torch.linalg.svdvals(old.actor[-1].weight).max() < 0.02
    # a policy config written before the layers were named rebuilds the 64 x 64 network it was
    cfg = policy_config("mlp", env, NetConfig(hidden=(64, 64), master_dim=64)).to_dict()
    del cfg["critic_hidden"], cfg["actor_out_gain"]
    again = PolicyConfig.from_dict(cfg)
    assert (again.hidden, again.critic_hidden, again.actor_out_gain) == ((64, 64), None, 0.01)


def test_the_plan_names_the_mlp_layers_unless_they_are_the_default(tmp_path):
    """A run whose command names no --hidden was made with 64 x 64 (the default, always), so a
    spec asking for the reference's layers plans commands that name them: never the same runs."""
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    def mlp_layers(path):
        spec = load_experiment(path)
        jobs = plan(spec, "cpu", tmp_path / spec.name / "cpu")
        mlp = [j for j in jobs if j.args[0] == "train" and j.arg("--policy") == "mlp"]
        assert len(mlp) == 6  # experts and RL (MLP), 3 seeds
        return {j.arg("--hidden") for j in mlp}

    assert mlp_layers(ROOT / "experiments/centipede-6-to-12.yaml") == {None}
    wide = tmp_path / "wide.yaml"
    text = (ROOT / "experiments/centipede-6-to-12.yaml").read_text().replace("../robots/", f"{ROOT}/robots/")
    wide.write_text(
        text.replace("name: centipede-6-to-12", "name: wide") + "settings: {mlp_hidden: reference}\n"
    )
    assert mlp_layers(wide) == {"reference"}


def test_memo_train_refuses_unreadable_layers(tmp_path):
    from typer.testing import CliRunner

    from memo.cli import app

    args = [
        "train",
        str(ROOT / "robots/centipede-4.yaml"),
        "--hidden",
        "64,wide",
        "--out",
        str(tmp_path / "r"),
    ]
    r = CliRunner().invoke(app, args)
    assert r.exit_code != 0 and "--hidden must be 'reference' or comma-separated widths" in r.output
    assert not (tmp_path / "r").exists()


def test_target_kl_reaches_the_transfer_stage_alone_and_shares_the_pretraining(tmp_path):
    """`settings: {target_kl: X}` gives every transfer-stage job (the transfers and RL (MLP) on
    the new robot) `--target-kl X` and no pretraining job, so the spec reuses centipede-6-to-12's
    pretraining; of the shipped specs only the diagnostic centipede-6-to-12-target-kl sets it."""
    from memo.experiments.plan import plan
    from memo.experiments.spec import load_experiment

    text = (ROOT / "experiments/centipede-6-to-12-pooled.yaml").read_text()
    for was, now in [
        ("name: centipede-6-to-12-pooled", "name: centipede-6-to-12-kl"),
        ("settings: {transfer_normalizer: pooled}", "settings: {target_kl: 0.05}"),
        ("methods: [memo]", "methods: [memo, rl-mlp, nervenet]"),
        ("../robots/", f"{ROOT}/robots/"),
        ("pretraining_from: centipede", f"pretraining_from: {ROOT}/experiments/centipede"),
    ]:
        assert was in text
        text = text.replace(was, now)
    path, runs = tmp_path / "centipede-6-to-12-kl.yaml", tmp_path / "runs"
    path.write_text(text)
    jobs = plan(load_experiment(path), "cpu", runs / "centipede-6-to-12-kl" / "cpu")
    stage = [j for j in jobs if j.robot]
    assert len(stage) == 9 and all(j.arg("--target-kl") == "0.05" for j in stage)
    home = str(runs / "centipede-6-to-12" / "cpu")
    assert all(j.home == home and "--target-kl" not in j.args for j in jobs if not j.robot)
    for spec_path in sorted((ROOT / "experiments").glob("*.yaml")):
        spec = load_experiment(spec_path)
        limits = {j.arg("--target-kl") for j in plan(spec, "cpu", tmp_path / spec.name / "cpu") if j.robot}
        assert limits == ({"1.0"} if spec.name == "centipede-6-to-12-target-kl" else {None}), spec.name

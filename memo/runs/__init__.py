"""The run API: run directories and checkpoints on disk (`files`), and the lifecycle every stage
shares (`lifecycle`): its saved spec, the checks that a run, checkpoint and robot belong
together, fresh start or resume, the PPO loop, loading the policy a run holds.

train, imitate, transfer, eval, demo, pretrained and the experiment runner go through it; none
spells out a checkpoint path or re-checks a partition itself.
"""

from memo.runs.files import (  # noqa: F401
    BEST,
    CHECKPOINT_FORMAT,
    LATEST,
    Metrics,
    RunDir,
    atomic_write_bytes,
    atomic_write_text,
    check_resumable,
    global_rng_states,
    read_checkpoint,
    restore_global_rng_states,
    save_torch,
)
from memo.runs.lifecycle import (  # noqa: F401
    LoadedPolicy,
    RunCheckpoint,
    RunSpec,
    check_checkpoint,
    check_robot,
    check_same_robot,
    checkpoint_state,
    load_run_checkpoint,
    load_run_policy,
    load_run_robot,
    robot_record,
    run_ppo,
    start_or_resume,
)

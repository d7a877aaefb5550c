"""Experiments: the paper's structure-transfer comparison as one resumable command on Ray."""

from memo.experiments.spec import ExperimentSpec, load_experiment  # noqa: F401

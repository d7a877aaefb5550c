"""Tasks: locomotion on terrains and grasp-and-lift, chosen by name or task YAML."""

from morphogen.tasks.config import TASKS, GraspTask, LocomotionTask, get_task, load_task  # noqa: F401
from morphogen.tasks.grasp import Grasp  # noqa: F401
from morphogen.tasks.locomotion import Locomotion  # noqa: F401

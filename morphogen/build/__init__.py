"""Build robot specs into MuJoCo models (via MjSpec) with their partition."""

from morphogen.build.assemble import BuiltRobot, build  # noqa: F401
from morphogen.build.scene import SceneOptions, build_scene, scene_spec, scene_xml  # noqa: F401

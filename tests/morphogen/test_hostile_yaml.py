"""Hostile input: whatever a YAML file holds, the tools answer fast with a spec, a built robot, or
one line per problem naming the file and the field (morphogen/spec/safe_yaml.py, `extends`)."""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import pytest
import yaml
from _robots_common import ROBOT_FILES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from memo.errors import RunError
from memo.experiments.spec import load_experiment
from morphogen import BuiltRobot, build_file, load_robot
from morphogen.cli import app
from morphogen.errors import BuildError, SpecError
from morphogen.spec.loader import resolve_extends
from morphogen.spec.safe_yaml import MAX_BYTES, MAX_DEPTH, MAX_NODES, read_yaml
from morphogen.tasks import load_task

# per case, in this process's CPU seconds: a wall-clock bound flaked with experiments holding both
# cores (2.4 s wall for a normal build); a hang or a blow-up (billion laughs) takes far more CPU.
# Hypothesis' own deadline is off for the same reason.
TIME_LIMIT_S = 2.0
HOSTILE = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

LAUGHS = "\n".join(
    ["name: lol", "kind: centipede", "a0: &a0 {x: 1, y: [1, 2, 3]}"]
    + [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 11)]
    + ["leg: {links: *a10}"]
)
"""About 1 KB that expands to 10^10 mappings."""


def _one_line_each(error: SpecError | BuildError, *files: Path) -> None:
    """Every problem is one line naming one of `files`."""
    names = {str(f) for f in files} | {str(f.resolve()) for f in files}
    for problem in error.problems:
        assert "\n" not in str(problem), str(problem)
        assert problem.file in names, (problem.file, names)


def _outcome(path: Path, *also: Path) -> BuiltRobot | SpecError | BuildError:
    """build_file(path): a robot, or the error, checked to be one line per problem, in time."""
    start = time.process_time()
    try:
        result = build_file(path)
    except (SpecError, BuildError) as err:
        _one_line_each(err, path, *also)
        result = err
    elapsed = time.process_time() - start
    assert elapsed < TIME_LIMIT_S, f"{elapsed:.2f} CPU s for {path.read_text()[:500]!r}"
    return result


# --- property tests ------------------------------------------------------------------------

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**40), 10**40),
    st.sampled_from([0, -1, -0.0, 1e-320, 1e308, -1e308, 10**30]),
)
SCALARS = st.one_of(
    NUMBERS,
    st.booleans(),
    st.none(),
    st.text(max_size=20),
    st.sampled_from(["nan", ".nan", "inf", "-inf", "1e999", "0x10", "1:30", "", "leg", "centipede"]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=25,
)
KINDS = st.sampled_from(["centipede", "worm", "hybrid", "claw", "snake", ""])


def _deep(depth: int) -> list:
    value: list = []
    for _ in range(depth):
        value = [value]
    return value


# Plausible numbers too, so that a good share of the mutants gets past validation into MuJoCo.
MILD = st.one_of(st.floats(1e-6, 10.0), st.integers(0, 40), st.floats(-200.0, 200.0))
HOSTILE_VALUES = st.one_of(
    MILD,
    MILD,
    VALUES,
    st.sampled_from([math.nan, math.inf, -math.inf, -1, 0, 1e300, -(10**30), "six", [], {}, None, True]),
    st.builds(_deep, st.integers(1, 2 * MAX_DEPTH)),
    st.builds(lambda n: list(range(n)), st.sampled_from([17, 100, 1000])),
)


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("hostile")


@HOSTILE
@given(
    doc=st.one_of(
        VALUES,
        st.builds(
            lambda kind, rest: {**rest, "name": "r", "kind": kind},
            KINDS,
            st.dictionaries(st.text(max_size=8), VALUES, max_size=6),
        ),
    )
)
def test_random_documents_give_a_robot_or_one_line_problems(work, doc):
    path = work / "random.yaml"
    path.write_text(yaml.safe_dump(doc))
    _outcome(path)


@HOSTILE
@given(raw=st.one_of(st.text(max_size=300), st.binary(max_size=300)))
def test_random_bytes_give_one_line_problems(work, raw):
    path = work / "raw.yaml"
    path.write_bytes(raw.encode("utf-8", "surrogatepass") if isinstance(raw, str) else raw)
    _outcome(path)


def _paths(value, prefix=()):
    """Every key path into a nested dict/list (the mutation points)."""
    found = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            found += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            found += _paths(item, (*prefix, i))
    return found


def _at(doc, path):
    for part in path:
        doc = doc[part]
    return doc


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _mutate(doc, path, op, value):
    """`doc` with one change at `path`: replace, delete, add an unknown key, or wrap in a list."""
    if not path:
        return value if op == "replace" else doc
    parent = doc
    for part in path[:-1]:
        parent = parent[part]
    last = path[-1]
    if op == "replace":
        parent[last] = value
    elif op == "delete":
        del parent[last]
    elif op == "unknown" and isinstance(parent, dict):
        parent[f"{last}_extra"] = value
    elif op == "wrap":
        parent[last] = [parent[last]]
    return doc


SHIPPED = {p.name: p for p in ROBOT_FILES}


@st.composite
def mutated_robots(draw):
    """(file text, base file to copy beside it or None): a shipped robot, changed 1-3 times."""
    name = draw(st.sampled_from(sorted(SHIPPED)))
    raw = yaml.safe_load(SHIPPED[name].read_text())
    # Either the file as written (with its extends, so the base is copied beside it) or its
    # every field spelled out (more places to break).
    if draw(st.booleans()) or "extends" not in raw:
        doc, base = load_robot(SHIPPED[name]).model_dump(mode="json"), None
    else:
        doc, base = raw, SHIPPED[raw["extends"]]
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)[1:] or [()]  # not the root: the random documents do that
        numbers = [p for p in paths if _is_number(_at(doc, p))] or paths
        path = draw(st.sampled_from(numbers) | st.sampled_from(paths))  # numbers: the builder's inputs
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown", "wrap"]))
        doc = _mutate(doc, path, op, draw(HOSTILE_VALUES))
    text = yaml.safe_dump(doc, sort_keys=False)
    trick = draw(st.sampled_from(["none"] * 6 + ["anchor", "merge", "deep", "long-number"]))
    if trick == "anchor":
        text += "shared: &s {x: 1}\nagain: *s\n"
    elif trick == "merge":
        text += "base: &b {density: 1}\nleg: {<<: *b}\n"
    elif trick == "deep":
        depth = draw(st.integers(MAX_DEPTH - 2, 3 * MAX_DEPTH))
        text += "nested: " + "[" * depth + "]" * depth + "\n"
    elif trick == "long-number":
        text += "segments: 1" + ":00" * draw(st.integers(30, 3000)) + "\n"
    return text, base


@HOSTILE
@given(case=mutated_robots())
def test_mutated_shipped_robots_give_a_robot_or_one_line_problems(work, case):
    text, base = case
    path = work / "mutated.yaml"
    path.write_text(text)
    also = []
    if base is not None:
        shutil.copy(base, work / base.name)
        also.append(work / base.name)
    _outcome(path, *also)


# --- explicit cases ------------------------------------------------------------------------


def _single(error) -> object:
    assert len(error.value.problems) == 1, error.value.problems
    problem = error.value.problems[0]
    assert "\n" not in str(problem)
    return problem


def test_billion_laughs_fails_in_milliseconds_naming_the_file(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(LAUGHS)
    assert len(LAUGHS) < 1200
    start = time.process_time()
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    assert time.process_time() - start < 0.5
    problem = _single(caught)
    assert problem.file == str(path) and problem.field == "a0"
    assert "anchors and aliases" in problem.message and "extends" in problem.message


def test_billion_laughs_in_task_and_experiment_files_too(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(LAUGHS.replace("kind: centipede", "kind: locomotion"))
    start = time.process_time()
    with pytest.raises(SpecError, match="anchors and aliases .* not supported in task files"):
        load_task(path)
    with pytest.raises(RunError, match="anchors and aliases .* not supported in experiment specs") as caught:
        load_experiment(path)
    assert time.process_time() - start < 1.0
    assert str(caught.value).count("\n") == 0 and str(caught.value).startswith(str(path))


def test_an_alias_alone_is_refused_with_its_field(tmp_path):
    path = tmp_path / "alias.yaml"
    path.write_text(
        "name: a\nkind: centipede\nsegment: {length: 0.2}\nleg:\n  links:\n    - {name: x, length: *l}\n"
    )
    with pytest.raises(SpecError) as caught:  # an undefined alias: refused before libyaml complains
        load_robot(path)
    assert _single(caught).field == "leg.links.0.length"


def test_a_file_over_the_size_limit_is_refused(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("name: big\nkind: worm\ndescription: '" + "x" * (2 * MAX_BYTES) + "'\n")
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    problem = _single(caught)
    assert problem.file == str(path) and "larger than 1 MiB" in problem.message


def test_nesting_past_the_depth_limit_is_refused(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("name: deep\nkind: worm\nsegment: " + "[" * 100 + "]" * 100 + "\n")
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    problem = _single(caught)
    assert problem.field.startswith("segment.0.0") and f"more than {MAX_DEPTH} levels" in problem.message
    path.write_text("name: ok\nkind: worm\nsegment: {joints: [{name: yaw, axis: [0, 0, 1]}]}\n")
    load_robot(path)  # the spec's own depth is well inside the limit


def test_too_many_values_are_refused(tmp_path):
    path = tmp_path / "wide.yaml"
    path.write_text("name: wide\nkind: worm\ndescription: [" + ", ".join(["1"] * (MAX_NODES + 5)) + "]\n")
    with pytest.raises(SpecError, match=f"more than {MAX_NODES} values"):
        load_robot(path)


def test_a_long_base_60_number_is_refused_fast(tmp_path):
    path = tmp_path / "sexagesimal.yaml"
    path.write_text("name: n\nkind: worm\nsegments: 1" + ":00" * 300_000 + "\n")
    start = time.process_time()
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    assert time.process_time() - start < 1.0
    assert _single(caught).field == "segments"


@pytest.mark.parametrize("written", [".nan", "'nan'", ".inf", "-.inf", "1.0e+999", "'1e999'", "!!float nan"])
def test_a_non_finite_length_is_refused_naming_the_field(tmp_path, written):
    path = tmp_path / "nan.yaml"
    path.write_text(
        "name: n\nkind: centipede\nleg:\n  links:\n    - {name: a, joints: [{name: j}]}\n"
        f"    - {{name: b, length: {written}}}\n"
    )
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    problem = _single(caught)
    assert problem.file == str(path) and problem.field == "leg.links.1.length"
    assert "finite number" in problem.message


@pytest.mark.parametrize(
    "field, text",
    [
        ("physics.friction", "physics: {friction: .inf}"),
        ("segment.joints.0.gear", "segment: {joints: [{name: y, gear: .nan}]}"),
        ("segment.joints.0.range.1", "segment: {joints: [{name: y, kind: slide, range: [0, 'inf']}]}"),
        ("segment.joints.0.axis.0", "segment: {joints: [{name: y, axis: ['nan', 0, 1]}]}"),
        ("segment.density", "segment: {density: '-inf'}"),
    ],
)
def test_non_finite_numbers_are_refused_wherever_they_are_read(tmp_path, field, text):
    path = tmp_path / "bad.yaml"
    path.write_text(f"name: n\nkind: worm\n{text}\n")
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    assert _single(caught).field == field


def test_new_bounds_on_counts_and_sizes(tmp_path):
    path = tmp_path / "bad.yaml"
    links = ", ".join(f"{{name: l{i}, joints: [{{name: j{i}}}]}}" for i in range(17))
    path.write_text(f"name: n\nkind: centipede\nleg: {{links: [{links}]}}\n")
    with pytest.raises(SpecError, match="at most 16"):
        load_robot(path)
    path.write_text("name: n\nkind: claw\narm: {joints: [{name: lift, kind: slide, range: [-1e300, 1]}]}\n")
    with pytest.raises(SpecError, match=r"slide range is in metres"):
        load_robot(path)
    path.write_text("name: n\nkind: worm\nsegment: {joints: [{name: y, axis: [1e200, 1e200, 0]}]}\n")
    with pytest.raises(SpecError, match="less than or equal to 1000"):
        load_robot(path)


def test_the_joint_total_is_bounded_and_the_largest_allowed_robot_builds_in_time(tmp_path):
    links = [{"name": f"l{i}", "joints": [{"name": f"j{i}_{k}"} for k in range(5)]} for i in range(3)]
    doc = {"name": "n", "kind": "centipede", "segments": 32, "leg": {"links": links}}
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump(doc))  # 32 x 2 x 15 + 31 x 2 = 1022 joints: allowed
    robot = _outcome(path)
    assert isinstance(robot, BuiltRobot) and robot.model.nu == 1022
    doc["leg"]["links"][0]["joints"].append({"name": "one_more"})
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(SpecError) as caught:
        load_robot(path)
    problem = _single(caught)
    assert problem.field == "segments" and "1086 actuated joints" in problem.message


def test_non_finite_numbers_in_task_and_experiment_files(tmp_path):
    task = tmp_path / "task.yaml"
    task.write_text("extends: locomotion-flat\nforward_weight: .nan\n")
    with pytest.raises(SpecError) as caught:
        load_task(task)
    assert _single(caught).field == "forward_weight"
    task.write_text("extends: locomotion-flat\naction_weight: 'inf'\n")  # ge=0 alone lets inf through
    with pytest.raises(SpecError) as caught:
        load_task(task)
    assert _single(caught).field == "action_weight"
    experiment = tmp_path / "experiment.yaml"
    experiment.write_text("name: e\nseeds: [0, .inf]\n")
    with pytest.raises(RunError, match=r"experiment.yaml: seeds.1: must be a finite number"):
        load_experiment(experiment)


def test_task_extends_names_a_task_never_a_file(tmp_path):
    task = tmp_path / "task.yaml"
    task.write_text(f"extends: {ROBOT_FILES[0]}\n")
    with pytest.raises(SpecError) as caught:
        load_task(task)
    problem = _single(caught)
    assert problem.field == "extends" and "built-in task" in problem.message


def _outside_layout(tmp_path: Path) -> tuple[Path, Path]:
    """tmp/outside/base.yaml (a valid robot) and tmp/tree/sub/ (where the writing file goes)."""
    (tmp_path / "outside").mkdir()
    base = tmp_path / "outside" / "base.yaml"
    base.write_text("name: base\nkind: worm\nsegments: 3\n")
    tree = tmp_path / "tree" / "sub"
    tree.mkdir(parents=True)
    return base, tree


@pytest.mark.parametrize("how", ["absolute", "dotdot", "symlink"])
def test_extends_outside_the_writing_files_folder_is_refused_unless_allowed(tmp_path, how):
    base, tree = _outside_layout(tmp_path)
    target = {"absolute": str(base), "dotdot": "../../outside/base.yaml", "symlink": "link.yaml"}[how]
    if how == "symlink":
        (tree / "link.yaml").symlink_to(base)
    robot = tree / "robot.yaml"
    robot.write_text(f"extends: {target}\nname: robot\n")
    with pytest.raises(SpecError) as caught:
        build_file(robot)
    problem = _single(caught)
    assert problem.file == str(robot) and problem.field == "extends"
    assert "outside" in problem.message and "--allow-outside" in problem.message
    assert build_file(robot, allow_outside=True).spec.kind == "worm"


def test_extends_to_a_system_file_is_refused_naming_the_writing_file(tmp_path):
    robot = tmp_path / "robot.yaml"
    robot.write_text("extends: /etc/passwd\nname: robot\n")
    with pytest.raises(SpecError) as caught:
        load_robot(robot)
    problem = _single(caught)
    assert problem.file == str(robot) and problem.field == "extends"
    assert "/etc/passwd" in problem.message and "outside" in problem.message
    if Path("/etc/passwd").is_file():  # allowed, it is read: and it is no robot, so says that, once
        with pytest.raises(SpecError) as caught:
            load_robot(robot, allow_outside=True)
        assert _single(caught).file == "/etc/passwd"


def test_dotdot_that_stays_inside_the_folder_is_fine(tmp_path):
    _, tree = _outside_layout(tmp_path)
    (tree / "deeper").mkdir()
    (tree / "deeper" / "base.yaml").write_text("name: base\nkind: worm\n")
    (tree / "deeper" / "deep.yaml").write_text("extends: ../deeper/base.yaml\nname: deep\n")
    (tree / "robot.yaml").write_text("extends: deeper/../deeper/deep.yaml\nname: robot\nsegments: 4\n")
    assert build_file(tree / "robot.yaml").spec.segments == 4  # robot -> deeper/deep -> deeper/base
    assert resolve_extends(tree / "robot.yaml")["kind"] == "worm"
    # Each file's own folder is its limit: deeper/deep.yaml may not reach back up to sub/.
    (tree / "base.yaml").write_text("name: base\nkind: worm\n")
    (tree / "deeper" / "deep.yaml").write_text("extends: ../base.yaml\nname: deep\n")
    with pytest.raises(SpecError) as caught:
        load_robot(tree / "robot.yaml")
    assert _single(caught).file.endswith("deep.yaml")


def test_the_shipped_files_read_within_the_limits():
    for path in [*ROBOT_FILES, *sorted(Path(ROBOT_FILES[0]).parents[1].glob("experiments/**/*.yaml"))]:
        assert isinstance(read_yaml(path), dict), path


CLI_CASES = {
    "billion_laughs": ({"bad.yaml": LAUGHS}, "anchors and aliases"),
    "too_big": ({"bad.yaml": "name: b\ndescription: '" + "x" * (2 * MAX_BYTES) + "'\n"}, "larger than"),
    "too_deep": ({"bad.yaml": "name: b\nx: " + "[" * 100 + "]" * 100 + "\n"}, "levels deep"),
    "nan_length": ({"bad.yaml": "name: b\nkind: worm\nsegment: {length: .nan}\n"}, "finite number"),
    "extends_system_file": ({"bad.yaml": "extends: /etc/passwd\nname: b\n"}, "outside"),
    "extends_dotdot": ({"bad.yaml": "extends: ../../outside.yaml\nname: b\n"}, "outside"),
    "invalid_yaml": ({"bad.yaml": "name: b\n\tkind: worm\n"}, "not valid YAML at line 2"),
}


@pytest.mark.parametrize("case", CLI_CASES, ids=list(CLI_CASES))
def test_cli_validate_prints_one_line_and_exits_non_zero(tmp_path, case):
    files, phrase = CLI_CASES[case]
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    result = CliRunner().invoke(app, ["validate", "--no-check", str(tmp_path / "bad.yaml")])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{tmp_path / 'bad.yaml'}: ") and phrase in lines[0], lines


def test_cli_allow_outside_lets_extends_leave_the_folder(tmp_path):
    base, tree = _outside_layout(tmp_path)
    robot = tree / "robot.yaml"
    robot.write_text(f"extends: {base}\nname: robot\n")
    refused = CliRunner().invoke(app, ["validate", "--no-check", str(robot)])
    assert refused.exit_code == 2 and "--allow-outside" in refused.stderr
    for command in (["validate", "--no-check"], ["summary"], ["diff", str(base)]):
        result = CliRunner().invoke(app, [*command, str(robot), "--allow-outside"])
        assert result.exit_code == 0, (command, result.output)

"""The experiment runner's driver-side scheduling (memo.experiments.runner._schedule), on a fake
Ray whose oldest running job always finishes first: the order jobs start in, how many run at
once, and what a failed dependency does."""

from pathlib import Path
from types import SimpleNamespace

from memo.experiments.runner import JobResult, Queued, _schedule


class FakeRay:
    """ray's cluster_resources / wait / get, and a remote that records what was started."""

    def __init__(self, cpus: int, failing: tuple[str, ...] = ()):
        self.cpus, self.failing = cpus, failing
        self.started: list[str] = []
        self.running = self.most_at_once = 0

    def cluster_resources(self) -> dict:
        return {"CPU": float(self.cpus)}

    def remote(self, job, root, driver, stored, *deps):
        self.started.append(job.name)
        self.running += 1
        self.most_at_once = max(self.most_at_once, self.running)
        assert all(d.ok for d in deps), f"{job.name} started after a failed dependency"
        return JobResult(job.name, job.name not in self.failing, False, 1.0, 1.0, "")

    def wait(self, refs: list, num_returns: int = 1):
        self.running -= 1
        return refs[:1], refs[1:]  # submission order: the oldest finishes first

    def get(self, ref):
        return ref


def queued(name: str, needs: tuple[str, ...] = ()) -> Queued:
    job = SimpleNamespace(name=name)
    return Queued(name, job, needs, (job, "root", ("host", 1), None))


def test_a_dependant_runs_before_a_later_experiments_independent_jobs():
    # Spec A's transfer needs its expert; spec B's job needs nothing. Submitted to Ray all at
    # once, B's job would run before A's transfer (Ray queues a task when its inputs are ready).
    ray = FakeRay(cpus=1)
    queue = [queued("A/expert"), queued("A/transfer", ("A/expert",)), queued("B/expert"), queued("B/other")]
    out = _schedule(ray, ray, queue, None)
    assert ray.started == ["A/expert", "A/transfer", "B/expert", "B/other"]
    assert list(out) == ray.started and all(r.ok for r in out.values())


def test_no_more_jobs_run_at_once_than_the_cluster_has_cpus():
    ray = FakeRay(cpus=2)
    queue = [queued(f"job{i}") for i in range(5)] + [queued("last", ("job0", "job4"))]
    seen = []
    out = _schedule(ray, ray, queue, lambda result, done, total, key: seen.append((key, done, total)))
    assert ray.most_at_once == 2 and len(out) == 6 and ray.started[-1] == "last"
    assert [d for _, d, _ in seen] == list(range(1, 7)) and {t for *_, t in seen} == {6}
    assert [k for k, *_ in seen] == list(out)  # each line names its job by its key


def test_on_a_cluster_twice_the_cpus_wait_so_an_autoscaler_sees_demand():
    ray = FakeRay(cpus=2)
    out = _schedule(ray, ray, [queued(f"job{i}") for i in range(9)], None, overbook=True)
    assert ray.most_at_once == 4 and len(out) == 9


def test_a_job_whose_dependency_failed_is_skipped_without_being_started():
    ray = FakeRay(cpus=2, failing=("A/expert",))
    queue = [queued("A/expert"), queued("A/transfer", ("A/expert",)), queued("B/job")]
    out = _schedule(ray, ray, queue, None)
    assert "A/transfer" not in ray.started and ray.started == ["A/expert", "B/job"]
    assert (
        not out["A/transfer"].ok
        and "skipped" in out["A/transfer"].error
        and "A/expert" in out["A/transfer"].error
    )


def test_method_order_runs_every_specs_main_methods_before_any_later_method(tmp_path):
    from memo.experiments.plan import job_dir, plan
    from memo.experiments.runner import by_method_across_specs
    from memo.experiments.spec import load_experiment

    experiments = Path(__file__).resolve().parents[2] / "experiments"
    specs = [load_experiment(experiments / f"{n}.yaml") for n in ("centipede-6-to-12", "centipede-6-to-24")]
    queue, names = [], {}
    for i, spec in enumerate(specs):  # as run_experiments queues them: spec by spec
        root = tmp_path / spec.name / "cpu"
        jobs = {j.name: j for j in plan(spec, "cpu", root)}
        for job in jobs.values():
            key = job_dir(root, job)
            if key not in names:
                names[key] = i
                queue.append(Queued(key, job, tuple(job_dir(root, jobs[d]) for d in job.after), ()))
    ordered = by_method_across_specs(queue, [s.methods for s in specs])
    seen = set()
    for item in ordered:
        assert set(item.needs) <= seen, f"{item.job.name} before what it needs"
        seen.add(item.key)
    methods = [item.job.method for item in ordered]
    first = list(dict.fromkeys(methods))
    assert first[:4] == ["", "memo", "rl-mlp", "rl-modular"] and first[-2:] == ["nervenet", "metamorph"]
    assert methods == sorted(methods, key=first.index)  # method by method
    memo_specs = [names[item.key] for item in ordered if item.job.method == "memo"]
    assert memo_specs == sorted(memo_specs) and set(memo_specs) == {0, 1}  # both specs' MeMo, spec order

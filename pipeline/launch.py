"""Fan the stale DVC stages out to a cluster (or to local processes) through submitit.

    python -m pipeline.launch --jobs 8 --cluster slurm --partition gpu   # a SLURM cluster
    python -m pipeline.launch --jobs 2                                   # local processes
    python -m pipeline.launch --dry-run                                  # print the waves only
    python -m pipeline.launch --jobs 2 report                            # only what `report` needs

``dvc repro`` holds one repository lock and runs one stage at a time. This launcher:

1. reads the stage graph (DVC's own) and ``dvc status``; the stages to run are the stale ones and
   everything downstream of them;
2. layers them into waves: a stage's wave is one more than the latest wave of a stage it depends on,
   so the stages of one wave are independent of each other;
3. submits the stages as submitit jobs (SLURM on a cluster, its local executor here), at most
   ``--jobs`` at a time, each as soon as a slot is free and the stages it reads from have ended
   (:func:`run_pool`: a slow stage does not hold the other slots idle until its wave ends). Each
   job runs ``dvc repro <stage>`` in its slot's git worktree of the current commit plus the
   working tree's changes (params.yaml, the locks, edited code), with the main workspace's DVC
   cache as its cache: the upstream stages that ran as earlier jobs are restored from the
   run-cache ("is cached"), the stage itself runs and enters the run-cache;
4. finally runs a plain ``dvc repro`` in the main workspace, which restores every stage from the
   run-cache and writes the locks (``dvc.lock``, ``usv/dvc.lock``). Locally, the plan's trailing
   stages that would run alone anyway (``usv_evaluate``, the reports) are left to it
   (:func:`split_tail`) rather than run as jobs that first restore all their upstream again.

On a cluster the worktrees (``--workdir``, by default a folder beside the repository) and the DVC
cache must be on a filesystem every node sees. Stages whose outputs DVC cannot put in the run-cache
(the report stages, whose tables are plain uncached files) simply run again in step 4; they are the
cheap ones.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterable, Mapping, Sequence

CLUSTERS = ("local", "slurm", "debug")


class LaunchError(RuntimeError):
    """A problem the user can fix, reported as one line."""


def waves(upstream: Mapping[str, Iterable[str]], todo: Iterable[str]) -> list[list[str]]:
    """Layer the stages ``todo`` so that every stage comes after the stages of ``todo`` it depends
    on (``upstream[s]``: the stages whose outputs ``s`` reads, directly); sorted within a wave."""
    todo = set(todo)
    depth: dict[str, int] = {}

    def level(s: str, trail: tuple[str, ...] = ()) -> int:
        if s in trail:
            raise LaunchError(f"stage graph has a cycle through {s}")
        if s not in depth:
            ups = [u for u in upstream.get(s, ()) if u in todo]
            depth[s] = 1 + max((level(u, trail + (s,)) for u in ups), default=-1)
        return depth[s]

    for s in todo:
        level(s)
    out: list[list[str]] = [[] for _ in range(1 + max(depth.values(), default=-1))]
    for s, d in depth.items():
        out[d].append(s)
    return [sorted(w) for w in out]


def split_tail(plan: Sequence[Sequence[str]]) -> tuple[list[list[str]], list[str]]:
    """``plan`` (:func:`waves`) as (the waves to run as jobs, the stages of its trailing waves of
    one stage each). Such a stage runs alone whatever the slots, and as a job it would first
    restore every stage upstream of it from the run-cache in a fresh worktree (a few seconds each:
    ``usv_evaluate`` and ``usv_report`` took 322 and 342 s so, on 2 cores, behind 71 USV stages),
    which the final ``dvc repro`` restores anyway; locally it is cheaper to leave them to that."""
    k = len(plan)
    while k > 0 and len(plan[k - 1]) == 1:
        k -= 1
    return [list(w) for w in plan[:k]], [w[0] for w in plan[k:]]


def run_pool(upstream: Mapping[str, Iterable[str]], plan: Sequence[Sequence[str]], jobs: int, submit, finished, *,
             poll_s: float = 1.0, sleep=time.sleep) -> list:
    """Run the stages of ``plan`` (:func:`waves`) on ``jobs`` slots, starting a stage as soon as a
    slot is free and every stage of the plan it reads from has finished (not when its whole wave
    has): one slow stage no longer holds the other slots idle until it ends. Ready stages start in
    plan order (earlier waves first). ``submit(stage, slot)`` starts a job (an object with
    ``done()``); ``finished(stage, slot, job)`` collects it and returns its result, or raises, in
    which case the jobs still running are cancelled (where they can be) and the error propagates.
    Returns the results in the order the jobs finished."""
    order = [s for w in plan for s in w]
    todo = set(order)
    needs = {s: {u for u in upstream.get(s, ()) if u in todo} for s in order}
    done: set[str] = set()
    pending = list(order)
    running: dict[int, tuple[str, object]] = {}
    results: list = []
    try:
        while pending or running:
            free = [k for k in range(jobs) if k not in running]
            for stage in [s for s in pending if needs[s] <= done]:
                if not free:
                    break
                slot = free.pop(0)
                pending.remove(stage)
                running[slot] = (stage, submit(stage, slot))
            if not running:
                raise LaunchError(f"stages {', '.join(pending[:3])} wait on stages that never run")
            ended = [k for k, (_, job) in running.items() if job.done()]
            if not ended:
                sleep(poll_s)
                continue
            for k in ended:
                stage, job = running.pop(k)
                results.append(finished(stage, k, job))
                done.add(stage)
    except BaseException:
        for _, job in running.values():
            cancel = getattr(job, "cancel", None)
            if cancel is not None:
                try:
                    cancel()
                except Exception:  # already ended, or an executor that cannot cancel
                    pass
        raise
    return results


def downstream_closure(upstream: Mapping[str, Iterable[str]], stale: Iterable[str]) -> set[str]:
    """``stale`` and every stage that depends on one of them, transitively."""
    down: dict[str, set[str]] = {}
    for s, ups in upstream.items():
        for u in ups:
            down.setdefault(u, set()).add(s)
    return _reachable(down, stale)


def _reachable(edges: Mapping[str, Iterable[str]], start: Iterable[str]) -> set[str]:
    """``start`` and every stage reached from it along ``edges``."""
    seen, stack = set(), list(start)
    while stack:
        s = stack.pop()
        if s not in seen:
            seen.add(s)
            stack.extend(edges.get(s, ()))
    return seen


def resolve_targets(upstream: Mapping[str, Iterable[str]], targets: Iterable[str]) -> list[str]:
    """``targets`` as the graph's addresses: a stage of another dvc.yaml may be named without its
    file (``usv_train@...`` for ``usv/dvc.yaml:usv_train@...``), which `dvc repro` at the root would
    not find; an unknown stage name is one :class:`LaunchError` listing a few valid ones."""
    by_name: dict[str, list[str]] = {}
    for s in upstream:
        by_name.setdefault(s.rsplit(":", 1)[-1], []).append(s)
    targets = [t if t in upstream or len(by_name.get(t, ())) != 1 else by_name[t][0] for t in targets]
    unknown = [t for t in targets if t not in upstream]
    if unknown:
        valid = sorted(upstream)
        raise LaunchError(f"stage {unknown[0]!r} is not in dvc.yaml; valid: {', '.join(valid[:8])}"
                          + (f" ... ({len(valid)} stages; `dvc stage list`)" if len(valid) > 8 else ""))
    return targets


def needed_for(upstream: Mapping[str, Iterable[str]], targets: Iterable[str]) -> set[str]:
    """``targets`` (:func:`resolve_targets`) and every stage they read from, transitively (what
    ``dvc repro TARGETS`` runs)."""
    return _reachable(upstream, resolve_targets(upstream, targets))


def stage_graph(repo: Path) -> dict[str, list[str]]:
    """``{stage: [stages it depends on]}`` from DVC's index of ``repo``."""
    from dvc.dvcfile import PROJECT_FILE
    from dvc.repo import Repo

    def address(stage) -> str:  # DVC's `addressing`, from the root rather than this process's directory
        where = Path(stage.path_in_repo).as_posix()
        return stage.name if where == PROJECT_FILE else f"{where}:{stage.name}"

    with Repo(str(repo)) as r:
        g = r.index.graph  # edges point from a stage to a stage it depends on
        graph = {address(s): [] for s in g.nodes}
        for a, b in g.edges:
            graph[address(a)].append(address(b))
    return graph


def stale_stages(repo: Path) -> list[str]:
    out = _dvc(repo, "status", "--json", quiet=True)
    try:
        return sorted(json.loads(out or "{}"))
    except json.JSONDecodeError as e:
        raise LaunchError(f"dvc status --json in {repo}: not JSON ({e}); run `dvc status` to see why") from e


def _dvc(cwd: Path, *args: str, quiet: bool = False, env: Mapping[str, str] | None = None) -> str:
    proc = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=cwd, capture_output=True, text=True,
                          env=dict(env) if env is not None else None)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        raise LaunchError(f"dvc {' '.join(args)} in {cwd} failed: {tail[0]}")
    return proc.stdout


def _git(cwd: Path, *args: str) -> str:
    proc = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise LaunchError(f"git {' '.join(args)} in {cwd} failed: {proc.stderr.strip()[:300]}")
    return proc.stdout


def working_changes(repo: Path) -> list[str]:
    """Files of the working tree that a worktree of HEAD lacks or holds differently: modified
    tracked files and untracked, not ignored ones; the lock files and ``params.yaml`` always."""
    from pipeline.lockfile import LOCKS

    names = set(_git(repo, "ls-files", "-m", "-o", "--exclude-standard", "-z").split("\0")) - {""}
    names |= {n for n in (*map(str, LOCKS), "params.yaml") if (repo / n).exists()}
    return sorted(n for n in names if (repo / n).is_file())


def prepare_worktree(repo: Path, path: Path, cache_dir: Path) -> Path:
    """A git worktree of HEAD at ``path`` (made once, reset on reuse) with the working tree's
    changes copied in and the main workspace's DVC cache as its cache (set once, when it is made:
    each ``dvc`` call costs seconds, and the worktrees are reset for every batch of jobs)."""
    if not (path / ".git").exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        _git(repo, "worktree", "add", "--detach", "--force", str(path), "HEAD")
    else:
        _git(path, "checkout", "--detach", "--force", _git(repo, "rev-parse", "HEAD").strip())
    local = path / ".dvc" / "config.local"
    if not (local.is_file() and str(cache_dir) in local.read_text()):
        _dvc(path, "cache", "dir", "--local", str(cache_dir))
    for rel in working_changes(repo):
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(repo / rel, path / rel)
    return path


def run_stage(worktree: str, stage: str, threads: int) -> dict:
    """One job: restore what the committed lock already has, then ``dvc repro <stage>`` (its
    upstream of earlier waves comes from the run-cache)."""
    env = dict(os.environ, PIPELINE_THREADS=str(threads), PYGLET_HEADLESS="true")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    t0 = time.perf_counter()
    from pipeline.lockfile import LOCKS

    if any((Path(worktree) / lock).is_file() for lock in LOCKS):  # nothing to restore without one (a first run)
        subprocess.run([sys.executable, "-m", "dvc", "checkout", "--quiet"], cwd=worktree, env=env,
                       capture_output=True)
    proc = subprocess.run([sys.executable, "-m", "dvc", "repro", stage], cwd=worktree, env=env,
                          capture_output=True, text=True)
    out = proc.stdout + proc.stderr
    return {"stage": stage, "rc": proc.returncode, "seconds": round(time.perf_counter() - t0, 2),
            "ran": f"Running stage '{stage}'" in out, "tail": out[-3000:]}


def make_executor(cluster: str, folder: Path, *, jobs: int, threads: int, timeout_min: int,
                  partition: str | None, extra: Sequence[str] = ()):
    import submitit

    ex = submitit.AutoExecutor(folder=str(folder), cluster=cluster)
    params: dict = {"timeout_min": timeout_min, "cpus_per_task": threads, "name": "dvc-stage"}
    if cluster == "slurm":
        if partition:
            params["slurm_partition"] = partition
        params["slurm_array_parallelism"] = jobs
        for kv in extra:  # --slurm key=value, passed to sbatch through submitit
            if "=" not in kv:
                raise LaunchError(f"--slurm: {kv!r}; expected key=value (e.g. mem=16G)")
            k, v = kv.split("=", 1)
            params.setdefault("slurm_additional_parameters", {})[k] = v
    ex.update_parameters(**params)
    return ex


def launch(repo: Path, *, jobs: int, cluster: str, workdir: Path | None = None, threads: int | None = None,
           timeout_min: int = 240, partition: str | None = None, extra: Sequence[str] = (),
           dry_run: bool = False, targets: Sequence[str] = (), log=print) -> dict:
    """Run the stale stages as jobs (:func:`run_pool`), then a final ``dvc repro`` in ``repo``; returns
    the waves, each job's result and the final repro's output. With ``targets``, only what those
    stages need, as ``dvc repro TARGETS`` would."""
    repo = repo.resolve()
    if jobs < 1:
        raise LaunchError(f"--jobs: {jobs}; expected a positive number of concurrent jobs")
    if cluster not in CLUSTERS:
        raise LaunchError(f"--cluster: {cluster!r}; valid: {', '.join(CLUSTERS)}")
    if not (repo / "dvc.yaml").is_file():
        raise LaunchError(f"{repo}: no dvc.yaml; run the launcher from the repository root")
    graph = stage_graph(repo)
    targets = resolve_targets(graph, targets)  # the final `dvc repro` needs the addresses too
    todo = downstream_closure(graph, stale_stages(repo))
    if targets:
        todo &= _reachable(graph, targets)  # needed_for, on the targets resolved once above
    plan = waves(graph, todo)
    log(f"{len(todo)} stages to run in {len(plan)} waves: " + "; ".join(f"{i}: {len(w)}" for i, w in enumerate(plan)))
    if dry_run:
        for i, w in enumerate(plan):
            log(f"wave {i}: {' '.join(w)}")
        return {"waves": plan, "jobs": [], "final": ""}
    if not threads:  # locally the jobs share this machine's cores; on SLURM each job has its own
        threads = 2 if cluster == "slurm" else max(1, (os.cpu_count() or 1) // jobs)
    workdir = (workdir or repo.parent / f".{repo.name}-launch").resolve()
    from dvc.repo import Repo

    with Repo(str(repo)) as r:
        # the cache's root (objects under files/md5/, the run-cache under runs/), not the object
        # directory r.cache.local.path: the run-cache must be the one the final repro reads
        cache_dir = Path(r.cache.local_cache_dir).resolve()
    executor = make_executor(cluster, workdir / "submitit", jobs=jobs, threads=threads, timeout_min=timeout_min,
                             partition=partition, extra=extra)
    wave_of = {s: i for i, w in enumerate(plan) for s in w}

    def submit(stage: str, slot: int):
        tree = prepare_worktree(repo, workdir / f"wt{slot}", cache_dir)
        return executor.submit(run_stage, str(tree), stage, threads)

    def finished(stage: str, slot: int, job) -> dict:
        try:
            res = job.result()
        except Exception as e:  # the job itself died (killed, timed out, node lost)
            raise LaunchError(f"job for stage {stage} failed: {str(e).strip().splitlines()[-1][:300]}; "
                              f"logs in {workdir / 'submitit'}") from e
        log(f"wave {wave_of[stage]}: {stage} {'ran' if res['ran'] else 'restored'} in {res['seconds']:.1f} s"
            + ("" if res["rc"] == 0 else " FAILED"))
        if res["rc"] != 0:
            raise LaunchError(f"stage {stage} failed in {workdir / f'wt{slot}'}: "
                              + res["tail"].strip().splitlines()[-1])
        return res

    # on a cluster the final repro runs where the launcher does (a login node): every stage is a job there
    job_plan, tail = split_tail(plan) if cluster != "slurm" else (plan, [])
    if tail:
        log(f"left to the final dvc repro (one stage at a time, nothing beside them): {' '.join(tail)}")
    results = run_pool(graph, job_plan, jobs, submit, finished, poll_s=1.0 if cluster == "local" else 10.0)
    env = dict(os.environ, PYGLET_HEADLESS="true")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    final = _dvc(repo, "repro", *targets, env=env)
    restored = re.findall(r"Stage '([^']+)' is cached - skipping run", final)
    ran = re.findall(r"Running stage '([^']+)'", final)
    log(f"final dvc repro in {repo}: {len(restored)} stages restored from the run-cache, {len(ran)} run"
        + (f" ({', '.join(ran)})" if ran else ""))
    return {"waves": plan, "jobs": results, "final": final, "restored": restored, "ran": ran}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2, help="concurrent jobs (default 2)")
    ap.add_argument("--cluster", default="local", help=f"submitit executor: {', '.join(CLUSTERS)} (default local)")
    ap.add_argument("--partition", help="SLURM partition")
    ap.add_argument("--slurm", action="append", default=[], metavar="KEY=VALUE", help="extra sbatch parameter")
    ap.add_argument("--threads", type=int, help="torch threads per job (default: cores / jobs locally, 2 on SLURM)")
    ap.add_argument("--timeout-min", type=int, default=240, help="wall-clock limit per job in minutes")
    ap.add_argument("--workdir", type=Path, help="worktrees and submitit logs (default: beside the repository)")
    ap.add_argument("--dry-run", action="store_true", help="print the waves and exit")
    ap.add_argument("targets", nargs="*", metavar="STAGE",
                    help="bring only these stages up to date, with what they need (default: every stage)")
    args = ap.parse_args(argv)
    try:
        launch(Path("."), jobs=args.jobs, cluster=args.cluster, workdir=args.workdir, threads=args.threads,
               timeout_min=args.timeout_min, partition=args.partition, extra=args.slurm, dry_run=args.dry_run,
               targets=args.targets)
    except LaunchError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""tools/device's evaluation scripts launch the processes a lease needs, with the names the merge here expects.

The scripts run on the GPU machine only, where a mistake costs a lease; here they run against stub ``python3``
and ``timeout`` commands that record each call (no evaluation runs), on runs laid out as on the device.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import tarfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLASSES = ("circle", "triangle", "half_circle", "gap")

STUB_PYTHON = """#!/bin/bash
echo "python3 $*" >> "$STUB_LOG"
"""
# timeout [-s SIG] DURATION CMD...: record the duration, run the command
STUB_TIMEOUT = """#!/bin/bash
while [[ $1 == -* ]]; do shift 2; done
echo "timeout $1 ${*:2}" >> "$STUB_LOG"
shift
exec "$@"
"""


def _stub(path: str, text: str) -> None:
    with open(path, "w") as f:
        f.write(text)
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)


@pytest.fixture
def device_tree(tmp_path):
    """A working tree with tools/device, no committed runs, and device-side runs of every experiment."""
    shutil.copytree(os.path.join(ROOT, "tools", "device"), tmp_path / "tools" / "device")
    (tmp_path / "logs").mkdir()
    runs = tmp_path / "squid_logs"
    for exp in [f"squid_{c}" for c in CLASSES] + ["squid_student", "squid_vrl", "go2_posture"]:
        for stamp, has_model in (("2026-12-20_10-00-00", True), ("2026-12-22_10-00-00", False)):
            d = runs / exp / stamp
            d.mkdir(parents=True)
            (d / "config.json").write_text("{}")
            if has_model:  # the newer folder has no checkpoint yet: latest_run must skip it
                (d / "model_10.pt").write_text("")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    _stub(str(bin_dir / "python3"), STUB_PYTHON)
    _stub(str(bin_dir / "timeout"), STUB_TIMEOUT)
    (tmp_path / "out").mkdir()
    return tmp_path


def _device_env(tree, **env: str) -> dict:
    """The environment a device script sees here: the stubs first on PATH, the tree's OUT and runs folder."""
    return dict(os.environ, PATH=f"{tree / 'bin'}:{os.environ['PATH']}", STUB_LOG=str(tree / "calls.txt"),
                OUT=str(tree / "out"), SQUID_LOGS_DIR=str(tree / "squid_logs"), **env)


def _run(tree, script: str, *args: str, **env: str) -> list[str]:
    log = tree / "calls.txt"
    log.unlink(missing_ok=True)  # this call's launches only
    subprocess.run(["bash", f"tools/device/{script}", *args], cwd=tree, env=_device_env(tree, **env), check=True,
                   capture_output=True)
    # the timeout stub records each launch (its python3 records it again, without the duration)
    return [line for line in log.read_text().splitlines() if line.startswith("timeout ")
            and any(s in line for s in ("evaluate.py", "distill.py", "train.py"))]


def _flag(call: str, name: str) -> str:
    words = call.split()
    return words[words.index(name) + 1]


def test_eval_all_launches_one_evaluation_per_seed_class_and_moved_expert(device_tree):
    calls = _run(device_tree, "eval_all.sh", SEEDS="0 1", EXPERT_CLASSES="triangle gap", NAME="t", TRIALS="5",
                 DEVICE="cpu")
    runs = device_tree / "squid_logs"
    names = sorted(_flag(c, "--name") for c in calls)
    expected = sorted([f"t_seed{s}_learned_{c}" for s in (0, 1) for c in CLASSES]
                      + [f"t_seed{s}_expert_{c}" for s in (0, 1) for c in ("triangle", "gap")] + ["t_scenarios"])
    assert names == expected
    for c in calls:
        assert c.startswith("timeout 420 python3 squid/scripts/evaluate.py")
        assert _flag(c, "--device") == "cpu" and _flag(c, "--out_root") == "/tmp/results"
        assert (runs / f"eval_{_flag(c, '--name')}.log").exists()  # each log named as its result folder
    learned = [c for c in calls if "_learned_" in c]
    old = "2026-12-20_10-00-00"  # the newest folder that holds a checkpoint
    assert all(f"student={runs}/squid_student/{old} vrl={runs}/squid_vrl/{old}" in c for c in learned)
    for c in learned:
        name = _flag(c, "--name")
        assert _flag(c, "--classes") == name.rsplit("_learned_", 1)[1]
        assert _flag(c, "--seed") == name[len("t_seed")] and _flag(c, "--trials") == "5"
    gap = next(c for c in calls if _flag(c, "--name") == "t_seed1_expert_gap")
    assert f"--policies gap={runs}/squid_gap/{old} --classes gap" in gap
    scen = next(c for c in calls if _flag(c, "--name") == "t_scenarios")
    assert _flag(scen, "--scenarios") == "all" and _flag(scen, "--trials") == "10"


def test_eval_all_switches(device_tree):
    calls = _run(device_tree, "eval_all.sh", SEEDS="1", VRL="0", SCENARIOS="0", NAME="t", EVAL_TIMEOUT="99")
    assert len(calls) == 5 and not any("vrl=" in c or "--scenarios" in c for c in calls)
    assert all(c.startswith("timeout 99 ") and _flag(c, "--seed") == "1" for c in calls)


def test_eval_all_without_experts_and_with_scenarios_on_both_seeds(device_tree):
    calls = _run(device_tree, "eval_all.sh", SEEDS="0 1", EXPERT_CLASSES="", SCENARIO_SEEDS="0 1", NAME="t")
    names = sorted(_flag(c, "--name") for c in calls)
    assert names == sorted([f"t_seed{s}_learned_{c}" for s in (0, 1) for c in CLASSES] + ["t_scenarios", "t_scenarios_seed1"])
    scen = {_flag(c, "--name"): _flag(c, "--seed") for c in calls if "--scenarios" in c}
    assert scen == {"t_scenarios": "0", "t_scenarios_seed1": "1"}


def test_eval_all_evaluates_hp_on_every_class_for_its_seeds_only(device_tree):
    calls = _run(device_tree, "eval_all.sh", SEEDS="0 1", HP_SEEDS="0", NAME="t", SCENARIOS="0")
    runs = device_tree / "squid_logs"
    hp = [c for c in calls if "_hp_" in _flag(c, "--name")]
    assert sorted(_flag(c, "--name") for c in hp) == sorted(f"t_seed0_hp_{c}" for c in CLASSES)
    for c in hp:
        assert f"--policies hp=hp:{runs}/go2_posture/2026-12-20_10-00-00 --classes" in c
        assert _flag(c, "--classes") == _flag(c, "--name").rsplit("_hp_", 1)[1] and _flag(c, "--seed") == "0"
    assert len(calls) == 8 + 2 + 4  # learned, the triangle expert (the default) on both seeds, HP on seed 0
    assert not any("hp=" in c for c in _run(device_tree, "eval_all.sh", SEEDS="0", NAME="t", SCENARIOS="0"))


def test_distill_eval_keeps_its_log_names_and_timeout(device_tree):
    calls = _run(device_tree, "distill_eval.sh", "0", NAME="t")  # budget 0: evaluations only, no distillation
    runs = device_tree / "squid_logs"
    assert not any("distill.py" in c for c in calls)
    assert sorted(_flag(c, "--name") for c in calls) == sorted(
        [f"t_experts_{c}" for c in CLASSES] + [f"t_student_{c}" for c in CLASSES])
    assert all(c.startswith("timeout 3000 ") for c in calls)
    for c in CLASSES:
        assert (runs / f"eval_experts_{c}.log").exists() and (runs / f"eval_student_{c}.log").exists()
    experts = next(c for c in calls if _flag(c, "--name") == "t_experts_gap")
    assert "hp=hp:" in experts and "--classes gap" in experts


def test_distill_eval_distills_from_the_newest_expert_of_each_class(device_tree):
    calls = _run(device_tree, "distill_eval.sh", "60", NAME="t", EXPERTS="0", STUDENT="0", RESUME="1")
    runs = device_tree / "squid_logs"
    (distill,) = calls
    teachers = " ".join(f"{runs}/squid_{c}/2026-12-20_10-00-00" for c in CLASSES)
    assert f"--teachers {teachers} --num_envs 4096" in distill
    assert "--resume --load_run 2026-12-20_10-00-00" in distill and _flag(distill, "--max_time") == "60"
    assert distill.startswith("timeout 260 ")  # DISTILL_LIMIT's default: budget + 200 s


def _add_run(tree, exp: str, stamp: str = "2026-12-21_10-00-00") -> str:
    d = tree / "squid_logs" / exp / stamp
    d.mkdir(parents=True)
    (d / "config.json").write_text("{}")
    (d / "model_10.pt").write_text("")
    return str(d)


def test_campaign_distils_the_single_teacher_ablation_in_its_own_experiment(device_tree):
    """ABLATION=single_teacher: a second distillation, circle-labelled, resumed from its own runs, not the student's."""
    env = dict(TASKS="squid_half_circle:8192", ABLATION="single_teacher")
    distills = [c for c in _run(device_tree, "campaign.sh", "60", **env) if "distill.py" in c]
    student = next(c for c in distills if "single_teacher" not in c)
    ablation = next(c for c in distills if "single_teacher" in c)
    assert "--resume --load_run 2026-12-20_10-00-00" in student and "experiment_name" not in student
    assert "train.runner.experiment_name=squid_student_single_teacher" in ablation
    assert "train.runner.single_teacher=circle" in ablation and "--resume" not in ablation  # its first leg
    assert "env.tunnel.num_cols=32" in ablation  # the student's recipe, so that the two compare
    _add_run(device_tree, "squid_student_single_teacher")  # a later leg resumes the ablation's own newest run
    distills = [c for c in _run(device_tree, "campaign.sh", "60", **env) if "distill.py" in c]
    ablation = next(c for c in distills if "single_teacher" in c)
    assert "--resume --load_run 2026-12-21_10-00-00" in ablation
    assert len([c for c in distills if "single_teacher" not in c]) == 1


def test_campaign_distils_an_expert_ablations_student_from_that_ablations_experts(device_tree):
    """ABLATION=no_procedural_generation: the student of the squid_<class>_no_procedural_generation experts, in its
    own experiment, on the fixed courses, beside the single-teacher ablation (ABLATION is a list)."""
    for c in CLASSES:
        _add_run(device_tree, f"squid_{c}_no_procedural_generation")
    env = dict(TASKS="squid_half_circle:8192", ABLATION="single_teacher no_procedural_generation", STUDENT_TRAIN="0")
    distills = [c for c in _run(device_tree, "campaign.sh", "60", **env) if "distill.py" in c]
    assert len(distills) == 2
    npg = next(c for c in distills if "teacher_ablation" in c)
    teachers = npg.split("--teachers ")[1].split(" --")[0].split()
    assert sorted(os.path.basename(os.path.dirname(t)) for t in teachers) == sorted(
        f"squid_{c}_no_procedural_generation" for c in CLASSES)
    assert "train.runner.experiment_name=squid_student_no_procedural_generation" in npg and "--resume" not in npg
    # the fixed courses come after the student's recipe (num_cols=32), so they win
    assert npg.index("env.tunnel.num_cols=4 ") > npg.index("env.tunnel.num_cols=32")
    single = next(c for c in distills if "single_teacher=circle" in c)
    assert all("_no_procedural_generation" not in t for t in single.split("--teachers ")[1].split(" --")[0].split())


def test_campaign_lets_the_student_rest(device_tree):
    """STUDENT_TRAIN=0: only the ablation distils; the experts' trainings still run."""
    env = dict(TASKS="squid_half_circle:8192", ABLATION="single_teacher", STUDENT_TRAIN="0")
    calls = _run(device_tree, "campaign.sh", "60", **env)
    distills = [c for c in calls if "distill.py" in c]
    assert len(distills) == 1 and "single_teacher" in distills[0]
    assert any("train.py --task=squid_half_circle" in c for c in calls)


def test_campaign_brings_back_one_runs_tarball_and_every_checkpoint(device_tree):
    """The student, the single-teacher ablation and one squid_experts_<ablation> process (4 checkpoints) fit the 8
    files a call returns: one tarball of the whole logs folder, packed after every process ended."""
    _add_run(device_tree, "squid_student_single_teacher")
    _run(device_tree, "campaign.sh", "60", TASKS="squid_experts_no_procedural_generation:16384 squid_vrl:2048",
         ABLATION="single_teacher")
    back = sorted(os.listdir(device_tree / "out"))
    assert [f for f in back if f.endswith(".tgz")] == ["campaign_runs.tgz"]
    assert "squid_student__2026-12-20_10-00-00__model_10.pt" in back
    assert "squid_student_single_teacher__2026-12-21_10-00-00__model_10.pt" in back
    assert "squid_vrl__2026-12-20_10-00-00__model_10.pt" in back and len(back) == 4  # no ablation expert run yet
    with tarfile.open(device_tree / "out" / "campaign_runs.tgz") as tar:
        names = tar.getnames()
    assert "./squid_student_single_teacher/2026-12-21_10-00-00/config.json" in names
    assert not any(n.endswith(".pt") for n in names)


def test_eval_all_evaluates_the_ablation_beside_the_student(device_tree):
    abl = _add_run(device_tree, "squid_student_single_teacher")
    calls = _run(device_tree, "eval_all.sh", SEEDS="0", NAME="t", SCENARIOS="0")
    learned = [c for c in calls if "_learned_" in c]
    assert len(learned) == 4 and all(f"--ablations single_teacher={abl} --classes" in c for c in learned)
    assert not any("--ablations" in c for c in calls if "_expert_" in c)
    calls = _run(device_tree, "eval_all.sh", SEEDS="0", NAME="u", SCENARIOS="0", ABLATIONS="0")
    assert not any("--ablations" in c for c in calls)


def test_train_resumes_each_task_with_its_own_flags(device_tree):
    calls = _run(device_tree, "train.sh", "300", TASKS="squid_triangle:8192 squid_vrl:2048", RESUME="1",
                 FLAGS_squid_triangle="env.tunnel.block_floor=0.85")
    calls = [c for c in calls if "train.py" in c]
    tri = next(c for c in calls if "--task=squid_triangle" in c)
    vrl = next(c for c in calls if "--task=squid_vrl" in c)
    assert tri.startswith("timeout 500 ") and _flag(tri, "--max_time") == "300" and _flag(tri, "--num_envs") == "8192"
    assert "--resume --load_run 2026-12-20_10-00-00" in tri and "--resume --load_run 2026-12-20_10-00-00" in vrl
    assert "env.tunnel.num_cols=16" in tri and "env.tunnel.num_cols=32" in vrl
    tops = 'env.tunnel.max_difficulty={"circle":1.6,"triangle":1.65,"gap":2.0}'  # one word: no quoting lost
    assert tops in tri.split() and tops in vrl.split()
    assert "env.tunnel.block_floor=0.85" in tri and "block_floor" not in vrl
    # the PPO update: rsl-rl's unless short_lease.sh's CUDA test passed, also for runs saved with the graph on
    assert all("train.runner.update_graph=False" in c.split() for c in (tri, vrl))
    calls = _run(device_tree, "train.sh", "300", TASKS="squid_gap:4096", RESUME="1", UPDATE_GRAPH="True")
    assert "train.runner.update_graph=True" in next(c for c in calls if "train.py" in c).split()


def test_train_starts_then_resumes_the_ablation_experts_in_one_process(device_tree):
    """squid_experts_<ablation>: the first leg (no runs) starts fresh, a later one resumes; the no-procedural-
    generation grid keeps one column per class; the four ablation experiments' checkpoints come back."""
    task = "squid_experts_no_procedural_generation"
    (call,) = [c for c in _run(device_tree, "train.sh", "300", TASKS=f"{task}:8192", RESUME="1") if "train.py" in c]
    assert f"--task={task}" in call and "--resume" not in call and "env.tunnel.num_cols=4" in call
    for c in CLASSES:  # a leg's runs, as the device keeps them
        d = device_tree / "squid_logs" / f"squid_{c}_no_procedural_generation" / "2026-12-24_10-00-00"
        d.mkdir(parents=True)
        (d / "config.json").write_text("{}")
        (d / "model_5.pt").write_text("")
    (call,) = [c for c in _run(device_tree, "train.sh", "300", TASKS=f"{task}:8192", RESUME="1") if "train.py" in c]
    assert "--resume" in call and "--load_run" not in call
    # the four come back in one tar (one of the 8 files a call returns)
    assert not [f for f in os.listdir(device_tree / "out") if f.endswith(".pt")]
    with tarfile.open(device_tree / "out" / f"{task}__models.tar") as tar:
        back = sorted(os.path.basename(n) for n in tar.getnames() if n.endswith(".pt"))
    assert back == sorted(f"squid_{c}_no_procedural_generation__2026-12-24_10-00-00__model_5.pt" for c in CLASSES)
    (call,) = [c for c in _run(device_tree, "train.sh", "300", TASKS="squid_gap_two_layer_map:2048") if "train.py" in c]
    assert "env.tunnel.num_cols=16" in call


def _git(repo, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout


def _git_repo(tmp_path, files: dict[str, str]):
    """A repository holding tools/device and ``files`` (path: text), all committed."""
    repo = tmp_path / "repo"
    shutil.copytree(os.path.join(ROOT, "tools", "device"), repo / "tools" / "device")
    for f, text in files.items():
        (repo / f).parent.mkdir(parents=True, exist_ok=True)
        (repo / f).write_text(text)
    _git(tmp_path, "init", "-q", str(repo))
    for key, value in (("user.email", "t@t"), ("user.name", "t")):
        _git(repo, "config", key, value)
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "base")
    return repo


@pytest.mark.parametrize("in_tar", [False, True])  # a checkpoint file, or one inside bring_back_tar's tar
def test_keep_commits_the_brought_back_checkpoints_while_the_index_is_slimmed(tmp_path, in_tar):
    """keep.sh commits a call's checkpoint (released) and config, and nothing of slim_tree's staged removals."""
    import torch

    repo = _git_repo(tmp_path, {"docs/a.md": "kept\n"})
    _git(repo, "rm", "-q", "--cached", "docs/a.md")  # as slim_tree.sh on leaves the index
    hooks = repo / ".git" / "hooks"
    hooks.mkdir(exist_ok=True)
    _stub(str(hooks / "pre-commit"), "#!/bin/sh\nexit 1\n")  # slim_tree's guard refuses every plain commit
    files_at, run = tmp_path / "files", "2026-12-22_10-00-00"
    files_at.mkdir()
    name = f"squid_student__{run}__model_5.pt"
    torch.save({"model_state_dict": {"w": torch.ones(3)}, "optimizer_state_dict": {"m": torch.ones(1000)}, "iter": 5},
               tmp_path / name)
    if in_tar:
        with tarfile.open(files_at / "squid_experts__models.tar", "w") as tar:
            tar.add(tmp_path / name, arcname=f"./{name}")
    else:
        shutil.copy(tmp_path / name, files_at / name)
    cfg = tmp_path / "squid_student" / run / "config.json"
    cfg.parent.mkdir(parents=True)
    cfg.write_text("{}")
    with tarfile.open(files_at / "distill_runs.tgz", "w:gz") as tar:
        tar.add(tmp_path / "squid_student", arcname="./squid_student")
    subprocess.run(["bash", "tools/device/keep.sh", str(files_at), "keep test"], cwd=repo, check=True,
                   capture_output=True)
    committed = _git(repo, "show", "--name-status", "--format=%s", "HEAD").split()
    assert committed[:2] == ["keep", "test"]
    assert sorted(committed[2:]) == sorted(["A", f"logs/squid_student/{run}/config.json",
                                            "A", f"logs/squid_student/{run}/model_5.pt"])
    assert "docs/a.md" in _git(repo, "ls-tree", "-r", "--name-only", "HEAD")  # the removal was not committed
    assert "docs/a.md" not in _git(repo, "ls-files")  # and is still staged, for slim_tree.sh off to undo
    saved = torch.load(repo / "logs" / "squid_student" / run / "model_5.pt", weights_only=True)
    assert "optimizer_state_dict" not in saved and saved["iter"] == 5


def test_a_kernel_cache_past_16_mb_comes_back_in_parts_that_keep_joins(device_tree, tmp_path):
    """save_kernel_cache splits a cache past a returned file's 16 MB; keep.sh joins the parts into the same tarball."""
    cache = tmp_path / "warp_cache"
    (cache / "mod_a").mkdir(parents=True)
    (cache / "mod_a" / "a.cubin").write_bytes(os.urandom(17_000_000))  # random: gzip cannot shrink it
    (cache / "mod_a" / "a.cu").write_text("// sources stay behind")
    out = device_tree / "out"
    script = "source tools/device/common.sh; save_kernel_cache"
    subprocess.run(["bash", "-c", script], cwd=device_tree, env=_device_env(device_tree, WARP_CACHE=str(cache)),
                   check=True, capture_output=True)
    parts = sorted(f for f in os.listdir(out) if f.startswith("warp_cache"))
    assert parts == ["warp_cache.tgz.part0", "warp_cache.tgz.part1"]
    assert all(os.path.getsize(out / p) <= 16_000_000 for p in parts)
    repo = _git_repo(tmp_path, {})
    subprocess.run(["bash", "tools/device/keep.sh", str(out)], cwd=repo, check=True, capture_output=True)
    with tarfile.open(repo / ".device" / "warp_cache.tgz") as tar:
        names = sorted(n for n in tar.getnames() if n.endswith((".cubin", ".cu")))
        assert names == ["./mod_a/a.cubin"]
        assert tar.extractfile("./mod_a/a.cubin").read() == (cache / "mod_a" / "a.cubin").read_bytes()


def test_campaign_leaves_the_kernel_cache_behind_past_eight_files(device_tree):
    """A call returns 8 files at most: the kernel cache's parts go first (it is carried in anyway)."""
    out = device_tree / "out"
    for i in range(7):
        (out / f"squid_x{i}__2026-12-24_10-00-00__model_1.pt").write_text("")
    for p in ("warp_cache.tgz.part0", "warp_cache.tgz.part1"):
        (out / p).write_text("")
    _run(device_tree, "campaign.sh", "60", TASKS="squid_half_circle:8192", STUDENT_TRAIN="0")
    back = os.listdir(out)
    assert not [f for f in back if f.startswith("warp_cache")] and "campaign_runs.tgz" in back


def test_slim_tree_takes_named_experiments_out_whole_and_puts_everything_back(tmp_path):
    """slim_tree.sh on EXP: docs, every run's checkpoints but the newest of each experiment, and all of EXP's; off
    restores the index; an unknown experiment is refused before anything leaves the index."""
    files = ["docs/a.md", "logs/e1/r1/model_1.pt", "logs/e1/r2/model_2.pt", "logs/e2/r1/model_3.pt"]
    repo = _git_repo(tmp_path, {f: f for f in files})
    run = lambda *a: subprocess.run(["bash", "tools/device/slim_tree.sh", *a], cwd=repo, capture_output=True, text=True)
    bad = run("on", "nope")
    assert bad.returncode == 2 and "logs/nope" in bad.stderr
    assert all(f in _git(repo, "ls-files") for f in files)
    assert run("on", "e2").returncode == 0
    tracked = _git(repo, "ls-files").split()
    assert "logs/e1/r2/model_2.pt" in tracked
    assert not {"docs/a.md", "logs/e1/r1/model_1.pt", "logs/e2/r1/model_3.pt"} & set(tracked)
    assert run("off").returncode == 0
    assert sorted(f for f in _git(repo, "ls-files").split() if not f.startswith("tools/")) == sorted(files)

"""Teacher lookup and per-class routing: each sample is labelled by its class's teacher; bad teacher sets refuse."""

import os
import runpy
import sys

import pytest
import torch
from distill_helpers import NUM_ACTIONS, DummyTunnelEnv, teacher_bias, write_teacher

from squid.distill import MultiTeacher, TeacherError, build_multi_teacher, load_teacher, resolve_teachers
from squid.tunnels import TUNNEL_CLASSES

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_resolve_from_experiment_glob_skips_non_experts(logs):
    write_teacher(logs, "flat", 0.0, env_cfg={"env": {"num_envs": 4}})  # a non-tunnel experiment (like go2_flat)
    open(os.path.join(logs, "README.md"), "w").close()
    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    assert [s.tunnel_class for s in specs] == list(TUNNEL_CLASSES)
    assert all(s.checkpoint.endswith("model_10.pt") for s in specs)  # the latest checkpoint


def test_ablation_experts_beside_the_full_sets_own_teachers(logs):
    """``logs/*`` holding Table IV's squid_<class>_two_layer_map experts beside the full SQUID's: each set is
    taken only when asked for (train.runner.teacher_ablation), the other is skipped with a note."""
    for k, c in enumerate(TUNNEL_CLASSES):
        write_teacher(logs, f"{c}_two_layer_map", 50.0 + k, env_cfg={"tunnel": {"tunnel_classes": [c]}})
    pattern = [os.path.join(logs, "*")]
    full = resolve_teachers(pattern, verbose=False)
    assert [s.task for s in full] == [f"squid_{c}" for c in TUNNEL_CLASSES]
    ablated = resolve_teachers(pattern, verbose=False, ablation="two_layer_map")
    assert [s.task for s in ablated] == [f"squid_{c}_two_layer_map" for c in TUNNEL_CLASSES]
    assert [s.tunnel_class for s in ablated] == list(TUNNEL_CLASSES)
    with pytest.raises(TeacherError, match="not a 'no_procedural_generation' ablation expert"):
        resolve_teachers(pattern, verbose=False, ablation="no_procedural_generation")


def test_resolve_named_checkpoint_and_run(logs):
    ckpt = os.path.join(logs, "squid_circle", "2026-01-01_00-00-00", "model_5.pt")
    others = [os.path.join(logs, f"squid_{c}", "2026-01-01_00-00-00") for c in TUNNEL_CLASSES if c != "circle"]
    specs = resolve_teachers([ckpt, *others, ckpt], verbose=False)  # a path listed twice is one teacher
    assert specs[1].checkpoint == os.path.abspath(ckpt)


def test_missing_class_raises(logs):
    paths = [os.path.join(logs, f"squid_{c}") for c in TUNNEL_CLASSES if c != "gap"]
    with pytest.raises(TeacherError, match="no teacher for tunnel class 'gap'"):
        resolve_teachers(paths, verbose=False)


def test_two_teachers_for_one_class_raise(logs):
    write_teacher(logs, "circle", 99.0, run="2026-02-02_00-00-00")
    with pytest.raises(TeacherError, match="two teachers claim tunnel class 'circle'"):
        resolve_teachers([os.path.join(logs, "squid_*", "*")], verbose=False)


def test_missing_checkpoint_raises(logs, tmp_path):
    with pytest.raises(TeacherError, match="does not exist"):
        resolve_teachers([str(tmp_path / "nowhere" / "model_3.pt")], verbose=False)
    run = os.path.join(logs, "squid_gap", "2026-01-01_00-00-00")
    for f in os.listdir(run):
        if f.endswith(".pt"):
            os.remove(os.path.join(run, f))
    with pytest.raises(TeacherError, match="has no checkpoint"):
        resolve_teachers([run], verbose=False)


def test_named_run_that_is_not_an_expert_raises(tmp_path):
    run = write_teacher(str(tmp_path), "flat", 0.0, env_cfg={"env": {"num_envs": 4}})
    with pytest.raises(TeacherError, match="not a tunnel expert"):
        resolve_teachers([run], verbose=False)
    mixed = write_teacher(str(tmp_path), "mixed", 0.0, env_cfg={"tunnel": {"tunnel_classes": list(TUNNEL_CLASSES)}})
    with pytest.raises(TeacherError, match="not a tunnel expert"):
        resolve_teachers([mixed], verbose=False)


def test_shape_mismatch_raises(tmp_path):
    write_teacher(str(tmp_path), "circle", 1.0, policy_dim=11)  # trained on an 11-dim policy group, env gives 10
    spec = resolve_teachers([str(tmp_path / "squid_circle")], ["circle"], verbose=False)[0]
    obs = DummyTunnelEnv().get_observations()
    with pytest.raises(TeacherError, match="observation layout differs"):
        load_teacher(spec, obs, NUM_ACTIONS, "cpu")


def test_routing_gives_each_sample_its_class_teacher(logs):
    env = DummyTunnelEnv()
    obs = env.get_observations()
    obs["tunnel_class"] = torch.tensor([3, 0, 0, 2, 1, 3, 3, 0]).view(-1, 1)  # uneven class counts
    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    teacher = build_multi_teacher(specs, obs, NUM_ACTIONS, "cpu")
    labels = teacher(obs, obs["tunnel_class"])
    singles = [load_teacher(s, obs, NUM_ACTIONS, "cpu") for s in specs]
    for i, k in enumerate(obs["tunnel_class"].flatten().tolist()):
        expected = singles[k](obs[i : i + 1])[0]
        torch.testing.assert_close(labels[i], expected)
        assert (labels[i] - teacher_bias(k)).abs().max() < 5.0  # teacher k's action, not another's
    assert teacher.last_counts.tolist() == [3, 1, 1, 3]


def test_routing_rejects_a_class_without_teacher(logs):
    obs = DummyTunnelEnv().get_observations()
    specs = resolve_teachers([os.path.join(logs, "*")], ["triangle", "circle", "half_circle"], verbose=False)
    teacher = build_multi_teacher(specs, obs, NUM_ACTIONS, "cpu")
    assert isinstance(teacher, MultiTeacher)
    with pytest.raises(TeacherError, match="gap"):
        teacher(obs, obs["tunnel_class"])


def test_script_refuses_in_one_line(logs, monkeypatch):
    paths = [os.path.join(logs, f"squid_{c}") for c in TUNNEL_CLASSES if c != "triangle"]
    monkeypatch.setenv("SQUID_LOGS_DIR", logs)
    monkeypatch.setattr(sys, "argv", ["distill.py", "--teachers", *paths])
    with pytest.raises(SystemExit) as exit_info:  # sys.exit(message): Python prints it as one line, exit status 1
        runpy.run_path(os.path.join(REPO, "squid", "scripts", "distill.py"), run_name="__main__")
    message = str(exit_info.value.code)
    assert message.startswith("[distill] no teacher for tunnel class 'triangle'") and "\n" not in message


def test_single_teacher_ablation_labels_every_class_with_one_expert(logs, capsys):
    """single_teacher='circle': every class gets the circle checkpoint, and routing returns its actions."""
    from squid.distill.teacher_runs import single_teacher_specs

    specs = single_teacher_specs([os.path.join(logs, "*")], "circle", verbose=True)
    notes = [line for line in capsys.readouterr().out.splitlines() if "skipped" in line]
    # the other experts are left out because one expert labels every class, not because their class is not distilled
    assert notes and all("is not the single teacher ('circle' labels every class)" in n for n in notes)
    assert [s.tunnel_class for s in specs] == list(TUNNEL_CLASSES)
    assert len({s.checkpoint for s in specs}) == 1 and "squid_circle" in specs[0].checkpoint
    env = DummyTunnelEnv()
    obs = env.get_observations()
    teacher = build_multi_teacher(specs, obs, NUM_ACTIONS, "cpu")
    circle = load_teacher(specs[1], obs, NUM_ACTIONS, "cpu")
    torch.testing.assert_close(teacher(obs, obs["tunnel_class"]), circle(obs))
    with pytest.raises(TeacherError, match="hexagon"):
        single_teacher_specs([os.path.join(logs, "*")], "hexagon", verbose=False)

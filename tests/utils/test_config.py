"""Config plumbing: class_to_dict / update_class_from_dict round trips and ``key.path=value`` overrides."""

from __future__ import annotations

import copy
import inspect
import json

import pytest

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.utils.config import apply_overrides, class_to_dict, update_class_from_dict


def _class_mutables(cls, seen=None):
    """Yield every dict/list stored as a class attribute anywhere in a nested config class tree."""
    seen = set() if seen is None else seen
    for klass in inspect.getmro(cls):
        if klass is object or id(klass) in seen:
            continue
        seen.add(id(klass))
        for value in vars(klass).values():
            if isinstance(value, (dict, list)):
                yield value
            elif inspect.isclass(value):
                yield from _class_mutables(value, seen)


@pytest.fixture(autouse=True)
def _restore_config_classes():
    """Put back the contents of the config classes' dicts and lists (an override may write through to them)."""
    saved = [(obj, copy.deepcopy(obj)) for cls in (Go2FlatCfg, Go2FlatCfgPPO) for obj in _class_mutables(cls)]
    yield
    for obj, value in saved:
        if isinstance(obj, dict):
            obj.clear()
            obj.update(value)
        else:
            obj[:] = value


def test_class_to_dict_gives_the_nested_values():
    d = class_to_dict(Go2FlatCfg())
    assert d["env"]["num_envs"] == 4096
    assert d["control"]["stiffness"] == {"joint": 20.0} and d["control"]["damping"] == {"joint": 0.5}
    assert d["control"]["decimation"] == 4 and d["sim"]["dt"] == 0.005
    assert d["rewards"]["scales"]["torques"] == -0.0002  # Go2 override of the base -1e-5
    assert d["rewards"]["scales"]["tracking_lin_vel"] == 1.0  # inherited from the base
    assert d["init_state"]["default_joint_angles"]["RL_thigh_joint"] == 1.0
    json.dumps(d)  # plain data only (it goes into config.json)


def test_dict_round_trip_rebuilds_an_edited_config():
    cfg = Go2FlatCfg()
    cfg.env.num_envs = 7
    cfg.rewards.scales.collision = -3.0
    cfg.sim.gravity = [0.0, 0.0, -1.62]
    d = json.loads(json.dumps(class_to_dict(cfg)))
    fresh = Go2FlatCfg()
    update_class_from_dict(fresh, d)
    assert fresh.env.num_envs == 7 and fresh.rewards.scales.collision == -3.0 and fresh.sim.gravity[2] == -1.62
    assert class_to_dict(fresh) == d


def test_overrides_reach_nested_classes_dicts_and_parse_literals():
    cfg, train = Go2FlatCfg(), Go2FlatCfgPPO()
    apply_overrides(cfg, [
        "env.num_envs=16", "sim.device=cpu", "sim.dt=0.0025", "rewards.only_positive_rewards=False",
        "rewards.scales.torques=-1e-3", "init_state.pos=[0.0, 0.0, 0.5]",
        "init_state.default_joint_angles.FL_hip_joint=0.2", "asset.file=a=b.urdf",
    ])
    assert cfg.env.num_envs == 16 and isinstance(cfg.env.num_envs, int)
    assert cfg.sim.device == "cpu"  # not a Python literal: kept as the raw string
    assert cfg.sim.dt == 0.0025 and cfg.rewards.only_positive_rewards is False
    assert cfg.rewards.scales.torques == -1e-3
    assert cfg.init_state.pos == [0.0, 0.0, 0.5]
    assert cfg.init_state.default_joint_angles["FL_hip_joint"] == 0.2
    assert cfg.init_state.default_joint_angles["FR_hip_joint"] == -0.1
    assert cfg.asset.file == "a=b.urdf"  # split at the first '=' only
    apply_overrides(train, ["runner.max_iterations=3", "policy.actor_hidden_dims=[64, 32]"])
    assert train.runner.max_iterations == 3 and train.policy.actor_hidden_dims == [64, 32]


@pytest.mark.parametrize("override, missing", [
    ("env.num_env=16", "num_env"),
    ("sim.nope.deeper=1", "nope"),
    ("init_state.default_joint_angles.FL_knee_joint=0.2", "FL_knee_joint"),
    ("rewards.scales.jump=1.0", "jump"),
])
def test_unknown_override_keys_raise_keyerror_naming_them(override, missing):
    cfg = Go2FlatCfg()
    with pytest.raises(KeyError, match=missing):
        apply_overrides(cfg, [override], "env")
    assert not hasattr(cfg.rewards.scales, "jump")


def test_override_without_equals_sign_is_rejected():
    with pytest.raises(ValueError, match="env.num_envs"):
        apply_overrides(Go2FlatCfg(), ["env.num_envs"])


def test_editing_an_instance_leaves_the_class_and_other_instances_alone():
    """BaseConfig promises per-instance edits (CLI overrides) that never touch the class."""
    a = Go2FlatCfg()
    apply_overrides(a, ["env.num_envs=8", "control.stiffness.joint=33.0",
                        "init_state.default_joint_angles.FL_hip_joint=0.3"])
    a.init_state.pos[2] = 0.5
    ta = Go2FlatCfgPPO()
    ta.runner.obs_groups["actor"].append("extra")
    b, tb = Go2FlatCfg(), Go2FlatCfgPPO()
    leaks = []
    if b.env.num_envs != 4096:
        leaks.append(f"env.num_envs={b.env.num_envs}")
    if b.control.stiffness != {"joint": 20.0}:
        leaks.append(f"control.stiffness={b.control.stiffness}")
    if b.init_state.default_joint_angles["FL_hip_joint"] != 0.1:
        leaks.append(f"default_joint_angles.FL_hip_joint={b.init_state.default_joint_angles['FL_hip_joint']}")
    if b.init_state.pos != [0.0, 0.0, 0.42]:
        leaks.append(f"init_state.pos={b.init_state.pos}")
    if tb.runner.obs_groups != {"actor": ["policy"], "critic": ["critic"]}:
        leaks.append(f"runner.obs_groups={tb.runner.obs_groups}")
    assert not leaks, f"edits of one instance leaked into fresh instances: {leaks}"


@pytest.mark.parametrize("path, value, kind", [
    ("env.num_envs", "abc", "an integer"),
    ("env.num_envs", "2.5", "an integer"),
    ("rewards.scales.torques", "'strong'", "a number"),
    ("rewards.only_positive_rewards", "1", "True or False"),
    ("asset.penalize_contacts_on", "'calf'", "a list"),
    ("asset.name", "3", "a string"),
])
def test_overrides_must_fit_the_type_of_the_field(path, value, kind):
    cfg = Go2FlatCfg()
    with pytest.raises(ValueError, match=f"'{path}' takes {kind}") as err:
        apply_overrides(cfg, [f"{path}={value}"], "env")
    assert value in str(err.value)


def test_typed_overrides_still_take_what_fits():
    cfg, train = Go2FlatCfg(), Go2FlatCfgPPO()
    apply_overrides(cfg, ["rewards.scales.torques=-1", "env.num_envs=8", "asset.penalize_contacts_on=['base']"], "env")
    assert cfg.rewards.scales.torques == -1.0 and isinstance(cfg.rewards.scales.torques, float)
    assert cfg.env.num_envs == 8 and cfg.asset.penalize_contacts_on == ["base"]
    apply_overrides(train, ["runner.load_run='2026-12-13_12-46-59'"], "train")  # -1 = latest also takes a name
    assert train.runner.load_run == "2026-12-13_12-46-59"

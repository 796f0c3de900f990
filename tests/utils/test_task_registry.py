"""The task registry: names map to (env class, configs); bad names fail with the list of registered tasks."""

from __future__ import annotations

import pytest

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.envs import task_registry
from squid.utils.task_registry import TaskRegistry


def test_go2_flat_is_registered_with_fresh_configs():
    """Each get_cfgs call gives new instances: editing one (as the CLI does) leaves the next one at the defaults."""
    assert "go2_flat" in task_registry.names
    a_env, a_train = task_registry.get_cfgs("go2_flat")
    b_env, _ = task_registry.get_cfgs("go2_flat")
    assert isinstance(a_env, Go2FlatCfg) and isinstance(a_train, Go2FlatCfgPPO)
    default = b_env.env.num_envs
    a_env.env.num_envs = default + 1
    assert a_env is not b_env and a_env.env is not b_env.env
    assert b_env.env.num_envs == default == task_registry.get_cfgs("go2_flat")[0].env.num_envs


@pytest.mark.parametrize("name", ["go2_flatt", "Go2_Flat", ""])
def test_unknown_task_raises_keyerror_listing_the_registered_ones(name):
    with pytest.raises(KeyError) as err:
        task_registry.get(name)
    assert "go2_flat" in str(err.value) and f"'{name}'" in str(err.value)
    with pytest.raises(KeyError, match="go2_flat"):
        task_registry.get_cfgs(name)


def test_make_env_with_an_unknown_task_fails_before_building_anything():
    from squid.rl.training import make_env

    with pytest.raises(KeyError, match="go2_flat"):
        make_env("nope")


def test_registering_a_name_twice_is_an_error():
    reg = TaskRegistry()
    reg.register("a", object, Go2FlatCfg, Go2FlatCfgPPO)
    with pytest.raises(ValueError, match="'a'"):
        reg.register("a", object, Go2FlatCfg, Go2FlatCfgPPO)
    assert reg.names == ["a"]

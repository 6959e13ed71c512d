"""The env passes PettingZoo's and Gymnasium's own API checkers, with no warning raised."""

from __future__ import annotations

import types
import warnings
from collections.abc import Iterator
from typing import Any

import pytest

pytest.importorskip("pettingzoo")

import gymnasium  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import (  # noqa: E402
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    state_test,
)

import patchsort.env as penv  # noqa: E402
from tests.env.env_helpers import light_config  # noqa: E402


@pytest.fixture(autouse=True)
def warnings_are_errors() -> Iterator[None]:
    """The checkers report most API problems as warnings: fail on any."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def light(**kwargs: Any) -> dict[str, Any]:
    return {"config": light_config(), **kwargs}


def test_parallel_api_test() -> None:
    parallel_api_test(penv.parallel_env(**light()), num_cycles=25)


def test_parallel_api_test_with_every_observation_mode() -> None:
    parallel_api_test(penv.parallel_env(**light(obs="rgb+labels+percept")), num_cycles=5)


def test_parallel_seed_test() -> None:
    parallel_seed_test(lambda: penv.parallel_env(**light(max_cycles=25)), num_cycles=25)


def test_render_test_through_parallel_to_aec() -> None:
    render_test(lambda render_mode=None: penv.env(**light(render_mode=render_mode)))


def test_max_cycles_test() -> None:
    module = types.SimpleNamespace(
        parallel_env=lambda **kw: penv.parallel_env(**light(**kw)),
        env=lambda **kw: penv.env(**light(**kw)))
    max_cycles_test(module)


def test_state_test() -> None:
    state_test(penv.env(**light()), penv.parallel_env(**light()), num_cycles=5)


def test_gymnasium_check_env() -> None:
    env = gymnasium.make(penv.ENV_ID, **light(max_cycles=50))
    check_env(env.unwrapped)

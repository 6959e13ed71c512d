"""Train robots to sort from what their cameras see: PPO over the PettingZoo env.

Every robot is an agent with the same policy (parameter sharing): SuperSuit turns the
ParallelEnv into a vector env of its agents (``--copies`` trials x ``--robots`` agents) and
Stable-Baselines3's PPO learns on the ``"percept"`` observation (backup-zone proportions,
zone counts, carried colour, the largest blobs; scaled to [0, 1] by its bounds) with the
completion-delta reward. The model is saved, loaded back, and drives the robots of a fresh
trial for one episode (``--episode-steps``), which prints the completion it reached.

Install from the checkout root, in a virtualenv of its own (the ``train`` extra: SB3,
SuperSuit and torch, which the lock pins to 2.13.0: the CPU build on this project's machines,
where it lies on disk; elsewhere see the README's "Versions")::

    python3 -m venv .venv-train && . .venv-train/bin/activate
    pip install -c requirements/lock.txt pip
    pip install -c requirements/lock.txt -e ".[train]"
    python examples/train_ppo.py --timesteps 20000 --out ppo_patchsort.zip

Measured 2026-12-22 on 2 cores (AMD EPYC, torch 2.13.0+cpu, SB3 2.9.2, SuperSuit 3.11.0)
shared with other work, with the defaults (3 robots, 2 trials, 128 steps a rollout, torch
and the camera on one thread); two sittings, at ``uptime`` load averages 3.9-4.7 and
5.8-6.5 (more work than 2 cores: a quiet machine runs faster):

- the install above into a new virtualenv (torch's wheel on the local disk, load 1.3-2.8):
  2 min 9 s;
- ``--timesteps 2048``: 2,304 agent-steps (3 rollouts and updates of 768), trained in
  3.2 s / 7.0 s (711 / 330 agent-steps/s); the reloaded model's 1,000-step episode
  2.6 s / 6.1 s; 16 s / 32 s wall in all, about 10 s / 18 s of it importing torch and SB3
  and building the model;
- ``--timesteps 20000``: 20,736 agent-steps (27 rollouts), 49 s / 66 s (423 / 314
  agent-steps/s); 68 s / 90 s wall.

Neither learns to sort yet (completion on trial 1000: 13.3 % -> 16.7 % after 2,048,
13.3 % -> 13.3 % after 20,000; a random policy: 13.3 % -> 16.7 %): they show that the
route works, not a policy.

``--random`` runs the same pipeline without torch or SB3: the SuperSuit vector env is built
(the env copied after its reset), reset and stepped with random actions, then a random
policy drives the episode. The test suite runs it (tests/test_examples.py reads this line):

Short run: python examples/train_ppo.py --random --max-cycles 8 --steps 10
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from patchsort.env import parallel_env
from patchsort.metrics import sorting_metrics

#: a policy for every robot at once: the observations (one row per agent) to the actions
Act = Callable[[np.ndarray], np.ndarray]


def make_env(robots: int, max_cycles: int) -> Any:
    """One trial as a ParallelEnv whose percept vectors are scaled to [0, 1] by the space's
    bounds (blob areas reach 5e4 cm^2: unscaled, they saturate the policy's tanh units)."""
    import supersuit as ss

    env = parallel_env(robots=robots, obs="percept", reward="completion_delta",
                       max_cycles=max_cycles)
    return ss.normalize_obs_v0(env)


def make_vec_env(robots: int, max_cycles: int, copies: int, seed: int) -> Any:
    """The agents of ``copies`` trials as one Gymnasium vector env of ``copies * robots``
    sub-envs (SuperSuit's ConcatVecEnv, stepped in this process); needs no SB3 or torch.

    SuperSuit copies the env (cloudpickle) once per trial; it is reset first, as PettingZoo's
    SB3 tutorial does. ``reset(seed=s)`` of the vector env starts copy i on trial s + i, and
    each copy's later episodes come from its own seed stream.
    """
    import supersuit as ss

    env = make_env(robots, max_cycles)
    env.reset(seed=seed)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    return ss.concat_vec_envs_v1(vec, copies, num_cpus=1, base_class="gymnasium")


def sb3_vec_env(venv: Any) -> Any:
    """``venv`` (``make_vec_env``) for SB3 2.x: SuperSuit's SB3 adapter plus what it lacks,
    in SB3's VecMonitor (episode returns in the training log).

    - ``seed``: ``PPO(seed=s)`` calls ``env.seed(s)``, which SuperSuit's adapter hands to
      ConcatVecEnv, which has no ``seed`` (AttributeError). Here the seed is kept for the
      next ``reset``, as SB3's own vector envs do, and reaches ConcatVecEnv through it.
    - truncation: the adapter merges terminations and truncations into SB3's ``dones``.
      Every episode here ends by truncation (``max_cycles``), so such a done is marked
      ``TimeLimit.truncated``: PPO then bootstraps from the last observation's value
      instead of taking the cut as the end of the task.
    - ``get_attr("render_mode")``, which SB3's wrappers read when built: the adapter asks
      ConcatVecEnv, which has no ``get_attr`` (SB3 then warns and takes None).
    """
    from stable_baselines3.common.vec_env import VecMonitor
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    class SeededSB3VecEnv(SB3VecEnvWrapper):
        """SuperSuit's SB3VecEnvWrapper with ``seed``, truncations and ``render_mode``."""

        def __init__(self, venv: Any) -> None:
            super().__init__(venv)
            self._next_seed: int | None = None

        def seed(self, seed: int | None = None) -> list[int | None]:
            """Seed the next ``reset``: copy i of the trials runs trial ``seed + i``."""
            self._next_seed = seed
            per_copy = self.venv.vec_envs[0].num_envs
            return [None if seed is None else seed + k // per_copy
                    for k in range(self.num_envs)]

        def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
                  ) -> np.ndarray:
            seed = self._next_seed if seed is None else seed
            self._next_seed = None
            obs, self.reset_infos = self.venv.reset(seed=seed, options=options)
            return obs

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            if attr_name == "render_mode":
                return [self.render_mode] * self.num_envs
            return super().get_attr(attr_name, indices)

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
            obs, rewards, terms, truncs, infos = self.venv.step_wait()
            terms, truncs = np.asarray(terms, dtype=bool), np.asarray(truncs, dtype=bool)
            for i in np.flatnonzero(truncs & ~terms):
                infos[i]["TimeLimit.truncated"] = True
            return obs, rewards, terms | truncs, infos

    return VecMonitor(SeededSB3VecEnv(venv))


def completion(env: Any) -> float:
    """The trial's completion now, percent of pucks in their colour's largest cluster."""
    base = env.unwrapped
    state = base.simulation.state()
    return sorting_metrics(state.puck_xy, state.puck_colour, base.config).completion


def drive(act: Act, robots: int, steps: int, seed: int) -> tuple[float, float]:
    """Drive every robot of a fresh trial ``seed`` with ``act`` for one episode of ``steps``;
    the completion (%) at its start and at its end."""
    env = make_env(robots, steps)
    obs, _ = env.reset(seed=seed)
    start = completion(env)
    agents = list(env.possible_agents)
    while env.agents:
        actions = act(np.stack([obs[a] for a in agents]))
        obs, *_ = env.step(dict(zip(agents, actions, strict=True)))
    end = completion(env)
    env.close()
    return start, end


def random_run(args: argparse.Namespace) -> None:
    """The pipeline without torch: the vector env stepped by random actions, then a random
    policy's episode."""
    venv = make_vec_env(args.robots, args.max_cycles, args.copies, args.seed)
    rng = np.random.default_rng(args.seed)
    venv.reset(seed=args.seed)
    ends = 0
    t0 = time.perf_counter()
    for _ in range(args.steps):
        actions = rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32)
        _, _, terms, truncs, _ = venv.step(actions)
        ends += int(np.sum(np.logical_or(terms, truncs)))
    wall = time.perf_counter() - t0
    venv.close()
    agent_steps = args.steps * venv.num_envs
    print(f"random policy, {args.steps} steps of {args.copies} trials x {args.robots} robots: "
          f"{agent_steps} agent-steps in {wall:.1f} s ({agent_steps / wall:.0f}/s), "
          f"{ends} agent episodes ended")

    def act(obs: np.ndarray) -> np.ndarray:
        return rng.uniform(-1, 1, (len(obs), 2)).astype(np.float32)

    episode("random policy", act, args)


def train(args: argparse.Namespace) -> None:
    """Train PPO on the vector env, save it to ``args.out``, reload it and drive an episode."""
    import torch
    from stable_baselines3 import PPO

    # torch's OpenMP threads spin while they wait: on a busy machine they starve each other
    # and the env (the camera's kernels run on one thread unless PATCHSORT_THREADS asks for
    # more: patchsort.camera.threads). Measured on the machine above (load 3.8-6.3, 768
    # agent-steps, runs alternated): 15-253 agent-steps/s on 2 threads, 263-439 on 1; the
    # 64 x 64 MLP on 6 observations a step gains nothing from a second thread.
    torch.set_num_threads(args.torch_threads)
    venv = sb3_vec_env(make_vec_env(args.robots, args.max_cycles, args.copies, args.seed))
    # batch_size = n_steps: a rollout (n_steps * copies * robots) is a whole number of batches
    model = PPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.n_steps,
                learning_rate=3e-4, seed=args.seed, verbose=1)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    wall = time.perf_counter() - t0
    model.save(args.out)
    venv.close()
    done = model.num_timesteps
    rollouts = done // (args.n_steps * venv.num_envs)
    print(f"trained {done} agent-steps ({rollouts} rollouts and updates) in {wall:.1f} s "
          f"({done / wall:.0f} agent-steps/s) -> {args.out}")

    loaded = PPO.load(args.out, device="cpu")

    def act(obs: np.ndarray) -> np.ndarray:
        return loaded.predict(obs, deterministic=True)[0]

    episode("reloaded model", act, args)


def episode(who: str, act: Act, args: argparse.Namespace) -> None:
    """Drive the episode of ``args`` with ``act`` and print what it reached."""
    t0 = time.perf_counter()
    start, end = drive(act, args.robots, args.episode_steps, args.episode_seed)
    print(f"{who} drove {args.robots} robots for {args.episode_steps} steps "
          f"(trial {args.episode_seed}) in {time.perf_counter() - t0:.1f} s: "
          f"completion {start:.1f} % -> {end:.1f} %")


def main(argv: list[str] | None = None) -> int:
    """The command line: train, save, reload and drive (or ``--random``); exit status 0."""
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--robots", type=int, default=3)
    p.add_argument("--max-cycles", type=int, default=1000, help="steps per training episode")
    p.add_argument("--copies", type=int, default=2, help="trials stepped together")
    p.add_argument("--timesteps", type=int, default=20_000,
                   help="agent-steps of training (rounded up to whole rollouts)")
    p.add_argument("--n-steps", type=int, default=128,
                   help="PPO steps per rollout per agent (a rollout: n_steps*copies*robots)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="ppo_patchsort.zip", help="where the model is saved")
    p.add_argument("--episode-steps", type=int, default=None,
                   help="steps of the episode driven at the end (default --max-cycles)")
    p.add_argument("--episode-seed", type=int, default=1000,
                   help="its trial (the training starts on trials seed .. seed+copies-1)")
    p.add_argument("--random", action="store_true",
                   help="a random policy, no training (no torch or SB3 needed)")
    p.add_argument("--steps", type=int, default=50, help="with --random: vector env steps")
    p.add_argument("--torch-threads", type=int, default=1,
                   help="torch's threads (the camera's: PATCHSORT_THREADS, default 1)")
    args = p.parse_args(argv)
    if args.episode_steps is None:
        args.episode_steps = args.max_cycles
    if args.random:
        random_run(args)
    else:
        train(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Train robots to sort from what their cameras see: PPO over the PettingZoo env.

Every robot is an agent with the same policy (parameter sharing): SuperSuit turns the
ParallelEnv into a vector env of its agents (``--copies`` trials x ``--robots`` agents) and
Stable-Baselines3's PPO learns on the ``"percept"`` observation (backup-zone proportions,
zone counts, carried colour, the largest blobs; scaled to [0, 1] by its bounds) with the
reward ``--reward`` (``completion_delta``, ``clusters`` or ``shaped``:
patchsort.env.rewards). Everything of a run is in its folder ``--out DIR``
(patchsort.env.training): ``settings.json``, ``checkpoints/step_N.zip`` (every
``--checkpoint-every`` agent-steps, after the next rollout's update), ``curve.csv`` (per
rollout: agent_steps, wall_s, episodes ended, their mean return per agent, their mean
completion at the end (%), agent-steps/s), ``model.zip`` and, with ``--plot``,
``curve.png``. The same command again continues from the last checkpoint (SB3's count goes
on: ``reset_num_timesteps=False``; ``--timesteps`` is the total, so a larger one trains
further); other settings on DIR exit 2 with one line, writing nothing. At the end the
policy drives every robot of trial ``--episode-seed`` for ``--episode-steps`` as the
controller ``sb3:DIR/model.zip`` (what ``patchsort run --controller sb3:DIR/model.zip``
runs), which prints the completion it reached.

Seeds: ``--seed`` seeds the trials (copy i starts on trial seed + i, its later episodes
from its own stream) and SB3 (torch, the action sampling); the same settings give the same
curve and weights. A continued run reseeds both from (seed, agent-steps of the
checkpoint): fresh trials, the same on every rerun, but not the uninterrupted run's steps.

Install from the checkout root, in a virtualenv of its own (the ``train`` extra: SB3,
SuperSuit and torch, which the lock pins to 2.13.0: the CPU build on this project's machines,
where it lies on disk; elsewhere see the README's "Versions")::

    python3 -m venv .venv-train && . .venv-train/bin/activate
    pip install -c requirements/lock.txt pip
    pip install -c requirements/lock.txt -e ".[train]"
    python examples/train_ppo.py --out runs/ppo --plot          # the budget, 600,000 steps

Budget: ``BUDGET`` = 600,000 agent-steps, the default ``--timesteps`` (782 rollouts of 768
= 600,576, 100 episodes of 1,000 steps per trial copy). Measured 2026-12-22 on the 2 shared
cores below, defaults otherwise (3 robots, 2 copies, 128 steps a rollout, one thread):
40,704 agent-steps in 85.4 s, 477/s (load 2.7-3.4), and a resumed run's 36,096 in 58.2 s,
620/s. 600,576 / 477 = 1,259 s = 21 min, / 620 = 16 min, and / 330 (the busiest sitting
below) = 30 min; plus about 10 s to start and 4 s for the final 1,000-step episode.
docs/learning/README.md has the short run's curve and the commands.

Earlier figures (the same machine, two sittings at ``uptime`` load averages 3.9-4.7 and
5.8-6.5; torch 2.13.0+cpu, SB3 2.9.2, SuperSuit 3.11.0): the install above into a new
virtualenv 2 min 9 s; 2,304 agent-steps trained in 3.2 s / 7.0 s (711 / 330 agent-steps/s),
20,736 in 49 s / 66 s (423 / 314); about 10 s / 18 s of a run is importing torch and SB3
and building the model. Such short runs learn nothing (completion on trial 1000 stays
13.3 % -> 13.3-16.7 %, as a random policy's): they show that the route works.

``--random`` runs the same pipeline without torch or SB3: the SuperSuit vector env is built
(the env copied after its reset), reset and stepped with random actions, then a random
policy drives the episode. The test suite runs it (tests/test_examples.py reads this line):

Short run: python examples/train_ppo.py --random --max-cycles 8 --steps 10
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from patchsort.env import parallel_env
from patchsort.metrics import sorting_metrics

#: the documented budget, agent-steps (module docstring: "Budget")
BUDGET = 600_000

#: PPO's step size (SB3's default), one of the run's settings
LEARNING_RATE = 3e-4

#: a policy for every robot at once: the observations (one row per agent) to the actions
Act = Callable[[np.ndarray], np.ndarray]


def make_env(robots: int, max_cycles: int, reward: str = "completion_delta") -> Any:
    """One trial as a ParallelEnv whose percept vectors are scaled to [0, 1] by the space's
    bounds (``PerceptVector.unit``'s arithmetic: the controller ``sb3:PATH`` scales so), its
    last step's infos holding the completion reached (``"completion"``, %: the curve's)."""
    import supersuit as ss
    from pettingzoo.utils import BaseParallelWrapper

    class CompletionAtEnd(BaseParallelWrapper):  # type: ignore[misc]
        """Adds ``info["completion"]`` to every agent's info of an episode's last step."""

        def step(self, actions: dict[str, Any]) -> tuple[Any, ...]:
            obs, rewards, terms, truncs, infos = super().step(actions)
            if not self.env.agents:
                reached = completion(self.env)
                infos = {a: {**i, "completion": reached} for a, i in infos.items()}
            return obs, rewards, terms, truncs, infos

    env = parallel_env(robots=robots, obs="percept", reward=reward, max_cycles=max_cycles)
    return ss.normalize_obs_v0(CompletionAtEnd(env))


def make_vec_env(robots: int, max_cycles: int, copies: int, seed: int,
                 reward: str = "completion_delta") -> Any:
    """The agents of ``copies`` trials as one Gymnasium vector env of ``copies * robots``
    sub-envs (SuperSuit's ConcatVecEnv, stepped in this process); needs no SB3 or torch.

    SuperSuit copies the env (cloudpickle) once per trial; it is reset first, as PettingZoo's
    SB3 tutorial does. ``reset(seed=s)`` of the vector env starts copy i on trial s + i, and
    each copy's later episodes come from its own seed stream.
    """
    import supersuit as ss

    env = make_env(robots, max_cycles, reward)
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


def settings_of(args: argparse.Namespace) -> dict[str, Any]:
    """What makes a run the run it is: a rerun on its folder must repeat these. Not among
    them: ``--timesteps`` (a rerun with more trains further), ``--checkpoint-every``, the
    threads and the final episode's flags, which change no trained step."""
    return {"robots": args.robots, "max_cycles": args.max_cycles, "copies": args.copies,
            "n_steps": args.n_steps, "seed": args.seed, "reward": args.reward,
            "learning_rate": LEARNING_RATE}


def resume_seed(seed: int, steps: int) -> int:
    """The seed of the env and of SB3 when a run continues after ``steps`` agent-steps:
    fresh trials (not a replay of the run's first ones), the same for every rerun."""
    return int(np.random.SeedSequence([seed, steps]).generate_state(1)[0])


def train(args: argparse.Namespace) -> None:
    """Train PPO on the vector env in ``args.out`` (fresh, or continued from its last
    checkpoint), save the model, then drive an episode with it as the controller
    ``sb3:OUT/model.zip``."""
    import torch
    from stable_baselines3 import PPO

    from patchsort.env.training import open_run

    run = open_run(Path(args.out), settings_of(args), args.resume)
    # torch's OpenMP threads spin while they wait: on a busy machine they starve each other
    # and the env (the camera's kernels run on one thread unless PATCHSORT_THREADS asks for
    # more: patchsort.camera.threads). Measured on the machine above (load 3.8-6.3, 768
    # agent-steps, runs alternated): 15-253 agent-steps/s on 2 threads, 263-439 on 1; the
    # 64 x 64 MLP on 6 observations a step gains nothing from a second thread.
    torch.set_num_threads(args.torch_threads)
    venv = sb3_vec_env(make_vec_env(args.robots, args.max_cycles, args.copies, args.seed,
                                    args.reward))
    if run.resume_from is None:
        # batch_size = n_steps: a rollout (n_steps * copies * robots) is whole batches
        model = PPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.n_steps,
                    learning_rate=LEARNING_RATE, seed=args.seed, verbose=0)
    else:
        model = PPO.load(run.resume_from, env=venv, device="cpu")
        model.set_random_seed(resume_seed(args.seed, run.steps))
        print(f"resuming {run.out} from {run.resume_from.name} ({run.steps} agent-steps)")
    left = args.timesteps - model.num_timesteps
    t0 = time.perf_counter()
    if left > 0:
        # reset_num_timesteps=False: SB3 counts on from the checkpoint (``left`` more)
        model.learn(total_timesteps=left, reset_num_timesteps=False,
                    callback=progress_callback(run, args.checkpoint_every))
        save_checkpoint(model, run)
    wall = time.perf_counter() - t0
    model.save(run.model)
    venv.close()
    done = model.num_timesteps - run.steps
    print(f"trained {done} agent-steps in {wall:.1f} s "
          f"({done / max(wall, 1e-9):.0f} agent-steps/s), {model.num_timesteps} in all "
          f"-> {run.model}")
    if args.plot:
        from patchsort.env.training import plot_curve

        print(f"curve -> {plot_curve(run.out)}")
    controller_episode(f"sb3:{run.model}", args)


def save_checkpoint(model: Any, run: Any) -> None:
    """``checkpoints/step_N.zip`` of the model now, written whole and then renamed (a kill
    mid-write leaves no broken checkpoint to resume from)."""
    target = run.checkpoints / f"step_{model.num_timesteps}.zip"
    if target.exists():
        return
    partial = run.checkpoints / f"partial_{model.num_timesteps}.zip"
    model.save(partial)
    os.replace(partial, target)


def progress_callback(run: Any, every: int) -> Any:
    """The SB3 callback that writes a curve row at each rollout's end and a checkpoint at
    the first rollout start (after PPO's update) ``every`` agent-steps past the last."""
    from stable_baselines3.common.callbacks import BaseCallback

    from patchsort.env.training import append_curve

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0, self.wall0 = time.perf_counter(), run.wall
            self.last_steps, self.last_t = self.num_timesteps, self.t0
            self.next_checkpoint = self.num_timesteps + every
            self.returns: list[float] = []
            self.completions: list[float] = []

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.returns.append(float(info["episode"]["r"]))
                if "completion" in info:
                    self.completions.append(float(info["completion"]))
            return True

        def _on_rollout_end(self) -> None:
            now = time.perf_counter()
            fps = (self.num_timesteps - self.last_steps) / max(now - self.last_t, 1e-9)
            append_curve(run.curve, {
                "agent_steps": self.num_timesteps, "wall_s": self.wall0 + now - self.t0,
                "episodes": len(self.returns),
                "mean_return": float(np.mean(self.returns)) if self.returns else np.nan,
                "mean_completion": (float(np.mean(self.completions)) if self.completions
                                    else np.nan),
                "fps": fps})
            self.last_steps, self.last_t = self.num_timesteps, now
            self.returns, self.completions = [], []

        def _on_rollout_start(self) -> None:
            if self.num_timesteps >= self.next_checkpoint:
                save_checkpoint(self.model, run)
                self.next_checkpoint = self.num_timesteps + every

    return Progress()


def controller_episode(name: str, args: argparse.Namespace) -> None:
    """Run trial ``--episode-seed`` for ``--episode-steps`` with every robot on the
    controller ``name`` (the saved policy, as ``patchsort run --controller`` runs it)."""
    from patchsort.config import Config
    from patchsort.simulation import Simulation

    config = Config.paper().with_overrides({"robots.count": args.robots,
                                            "controller.name": name})
    t0 = time.perf_counter()
    sim = Simulation(config, args.episode_seed)
    start = sim_completion(sim, config)
    sim.step(args.episode_steps)
    print(f"controller {name} drove {args.robots} robots for {args.episode_steps} steps "
          f"(trial {args.episode_seed}) in {time.perf_counter() - t0:.1f} s: "
          f"completion {start:.1f} % -> {sim_completion(sim, config):.1f} %")


def sim_completion(sim: Any, config: Any) -> float:
    state = sim.state()
    return sorting_metrics(state.puck_xy, state.puck_colour, config).completion


def episode(who: str, act: Act, args: argparse.Namespace) -> None:
    """Drive the episode of ``args`` with ``act`` and print what it reached."""
    t0 = time.perf_counter()
    start, end = drive(act, args.robots, args.episode_steps, args.episode_seed)
    print(f"{who} drove {args.robots} robots for {args.episode_steps} steps "
          f"(trial {args.episode_seed}) in {time.perf_counter() - t0:.1f} s: "
          f"completion {start:.1f} % -> {end:.1f} %")


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block), exit status 2."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        print(f"train_ppo.py: {message}", file=sys.stderr)
        raise SystemExit(2)


def at_least(low: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``low``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} must be at least {low}")
        return value
    return parse


def main(argv: list[str] | None = None) -> int:
    """The command line: train (fresh or continued), save, drive (or ``--random``); exit
    status 0, or 2 with one line for a bad flag or an --out that holds another run."""
    from patchsort.env.rewards import NAMES

    p = OneLineParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--robots", type=at_least(1), default=3)
    p.add_argument("--max-cycles", type=at_least(1), default=1000,
                   help="steps per training episode")
    p.add_argument("--copies", type=at_least(1), default=2, help="trials stepped together")
    p.add_argument("--timesteps", type=at_least(1), default=BUDGET,
                   help=f"agent-steps of training in all, counting a resumed run's "
                        f"(rounded up to whole rollouts; default the budget, {BUDGET})")
    p.add_argument("--n-steps", type=at_least(2), default=128,
                   help="PPO steps per rollout per agent (a rollout: n_steps*copies*robots)")
    p.add_argument("--seed", type=at_least(0), default=0,
                   help="the env's trial seeds and SB3's seed")
    p.add_argument("--reward", choices=NAMES, default="completion_delta",
                   help="the env's reward (patchsort.env.rewards)")
    p.add_argument("--out", default="runs/ppo", metavar="DIR",
                   help="the run's folder: settings.json, checkpoints/, curve.csv, model.zip")
    p.add_argument("--resume", action="store_true",
                   help="continue DIR's run from its last checkpoint (a rerun on DIR with "
                        "its settings does so anyway; --resume fails if there is none)")
    p.add_argument("--checkpoint-every", type=at_least(1), default=20_000, metavar="N",
                   help="agent-steps between checkpoints (at the next rollout's end)")
    p.add_argument("--plot", action="store_true", help="write DIR/curve.png at the end")
    p.add_argument("--episode-steps", type=at_least(1), default=None,
                   help="steps of the episode driven at the end (default --max-cycles)")
    p.add_argument("--episode-seed", type=at_least(0), default=1000,
                   help="its trial (the training starts on trials seed .. seed+copies-1)")
    p.add_argument("--random", action="store_true",
                   help="a random policy, no training (no torch or SB3 needed)")
    p.add_argument("--steps", type=at_least(1), default=50,
                   help="with --random: vector env steps")
    p.add_argument("--torch-threads", type=at_least(1), default=1,
                   help="torch's threads (the camera's: PATCHSORT_THREADS, default 1)")
    args = p.parse_args(argv)
    if args.episode_steps is None:
        args.episode_steps = args.max_cycles
    if args.random:
        random_run(args)
        return 0
    from patchsort.env.training import RunError

    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as err:
        print(f"train_ppo.py: training needs the train extra (pip install -e '.[train]'): "
              f"{err}", file=sys.stderr)
        return 2
    try:
        train(args)
    except RunError as err:
        print(f"train_ppo.py: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

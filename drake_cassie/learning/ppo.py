"""PPO fine-tuning of a walking policy on its own reward: ``drake-cassie finetune <recipe.yaml>``.

stable-baselines3's PPO over :class:`~drake_cassie.learning.walking_env.CassieWalkingEnv`,
vectorised over processes (``SubprocVecEnv``, one environment per core).
The actor is the starting checkpoint's MLP (2 x 512, tanh), copied into
SB3's policy network and action head, with a fixed exploration standard
deviation (``action_std``, in the network's normalised action units); the
critic (2 x 512, tanh) is warmed up first: for ``critic_warmup_samples``
the actor's parameters are frozen, so the first updates do not undo the
starting policy.

The run lives in ``run_dir``::

    progress.json        samples, updates, wall time, per-rollout return and
                         reward components (mean per step), written as it goes
    state.pt             policy and optimiser state, torch RNG (a resume
                         point, loaded with weights_only=True)
    stages/ppo_<samples> WalkingPolicy checkpoints at the stage sample counts
                         (also kept, float16, in ``stage_destination``)
    final                the WalkingPolicy checkpoint of the last update
                         (also written, float16, to ``ship_destination``)
    progress.png         return, its components and the share of episodes that
                         fell against samples

Rerunning the recipe resumes from ``state.pt``: the optimiser, policy and
torch RNG are restored (a recipe changed in anything but its sample counts,
stage and ship destinations and threads is refused unless ``allow_config_change``),
and the environments are re-seeded from the recipe's seed and the sample
count, so a resumed run is reproducible (it is not bit-identical to an
uninterrupted one: the environments' episodes restart at the resume point).
"""

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from drake_cassie.figures import save_figure_png
from drake_cassie.learning.walking_env import REWARD_TERMS, CassieWalkingEnv, WalkingEnvConfig
from drake_cassie.paths import REPOSITORY_ROOT
from drake_cassie.records import load_typed_yaml, write_json_atomic, write_torch_atomic

import torch  # after pydrake (Drake issue 12073)

# Recipe fields a resumed run may change without asking: how far it goes and where its
# records go, not what it learns.
RESUMABLE_CHANGES = ("total_samples", "checkpoint_samples", "stage_samples",
                     "stage_destination", "stage_name", "ship_destination", "threads")


class PpoFault(RuntimeError):
    """Training stopped on a fault (a non-finite observation or reward); the run's last
    good checkpoint (state.pt) is kept."""


def _recorded_config(config: "PpoConfig") -> dict:
    return {k: v for k, v in dataclasses.asdict(config).items() if k not in RESUMABLE_CHANGES}


def _flatten(data: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in data.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


@dataclasses.dataclass
class PpoConfig:
    """A PPO fine-tuning recipe.

    Attributes:
      run_dir: where the run's records go (relative to the repository).
      env: the environment (starting policy, plant, episodes, reward).
      seed: seeds SB3, torch and the environments.
      total_samples: environment steps (policy ticks) to train for.
      num_envs: environment processes.
      rollout_steps: steps per environment per PPO update.
      batch_size, epochs, learning_rate, gamma, gae_lambda, clip_range,
      target_kl: PPO's; max_grad_norm: gradient clipping.
      action_std: fixed exploration std (normalised action units).
      critic_warmup_samples: samples with the actor frozen.
      checkpoint_samples: save state.pt at least this often (samples).
      stage_samples: sample counts at which a stage checkpoint is kept.
      stage_destination: where each stage checkpoint is also kept for study
        (relative to the repository; float16 weights, named
        ``<stage_name>_<samples, 7 digits>``); empty: only in ``run_dir``.
      stage_name: the stem of those checkpoints.
      ship_destination: where the final actor is also written (relative to the
        repository, float16) whenever a training call ends; empty: only
        ``run_dir/final``.
      threads: torch threads of the learner.
    """

    run_dir: str = "runs/mlp_walking_ppo"
    env: WalkingEnvConfig = dataclasses.field(default_factory=WalkingEnvConfig)
    seed: int = 31
    total_samples: int = 10_000_000
    num_envs: int = 2
    rollout_steps: int = 1024
    batch_size: int = 512
    epochs: int = 5
    learning_rate: float = 3e-5
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.1
    target_kl: float = 0.02
    max_grad_norm: float = 0.5
    action_std: float = 0.1
    critic_warmup_samples: int = 100_000
    checkpoint_samples: int = 20_000
    stage_samples: list[int] = dataclasses.field(
        default_factory=lambda: [300_000, 1_000_000, 3_000_000, 10_000_000])
    stage_destination: str = ""
    stage_name: str = "mlp_walking_ppo"
    ship_destination: str = ""
    threads: int = 1

    def validate(self) -> None:
        self.env.validate()
        for name in ("total_samples", "num_envs", "rollout_steps", "batch_size", "epochs",
                     "checkpoint_samples", "threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"PpoConfig.{name} must be >= 1; got {getattr(self, name)}")
        if not self.action_std > 0.0:
            raise ValueError(f"PpoConfig.action_std must be > 0; got {self.action_std}")


def load_ppo_config(path) -> PpoConfig:
    """The PPO recipe in a YAML file (unknown keys are errors), validated."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"PPO recipe {path} does not exist")
    return load_typed_yaml(path, PpoConfig, "PPO recipe")


def _make_env(config: WalkingEnvConfig, seed: int):
    def make():
        torch.set_num_threads(1)
        env = CassieWalkingEnv(config)
        env.reset(seed=seed)
        return env
    return make


def _actor_parameters(policy) -> list:
    return list(policy.mlp_extractor.policy_net.parameters()) + \
        list(policy.action_net.parameters())


def copy_network_into_actor(network, policy) -> None:
    """The checkpoint's MLP (linear layers 0, 2, 4) into SB3's policy_net and action_net."""
    linears = [m for m in network.mlp if isinstance(m, torch.nn.Linear)]
    targets = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    targets.append(policy.action_net)
    if [tuple(l.weight.shape) for l in linears] != [tuple(t.weight.shape) for t in targets]:
        raise ValueError(f"the checkpoint's layers {[tuple(l.weight.shape) for l in linears]} "
                         f"do not match the actor's {[tuple(t.weight.shape) for t in targets]}")
    with torch.no_grad():
        for source, target in zip(linears, targets):
            target.weight.copy_(source.weight)
            target.bias.copy_(source.bias)


def copy_actor_into_network(policy, network) -> None:
    """SB3's actor back into a checkpoint's PolicyNetwork (the inverse of the above)."""
    linears = [m for m in network.mlp if isinstance(m, torch.nn.Linear)]
    sources = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    sources.append(policy.action_net)
    with torch.no_grad():
        for source, target in zip(sources, linears):
            target.weight.copy_(source.weight)
            target.bias.copy_(source.bias)


class PpoRun:
    """One fine-tuning run (see the module docstring)."""

    def __init__(self, config: PpoConfig, *, allow_config_change: bool = False):
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
        from drake_cassie.policy.checkpoint import load_policy

        self.config = config
        self.run_dir = REPOSITORY_ROOT / config.run_dir  # an absolute run_dir stays as it is
        self.run_dir.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(config.threads)
        policy_path = REPOSITORY_ROOT / config.env.policy
        self.base = load_policy(policy_path)
        self.progress = self._read_progress(allow_config_change)
        samples = self.progress["samples"]
        env_config = dataclasses.replace(config.env, policy=str(policy_path))
        makers = [_make_env(env_config, config.seed * 1_000_003 + samples + i)
                  for i in range(config.num_envs)]
        self.env = (SubprocVecEnv(makers, start_method="spawn") if config.num_envs > 1
                    else DummyVecEnv(makers))
        self.model = PPO(
            "MlpPolicy", self.env, learning_rate=config.learning_rate,
            n_steps=config.rollout_steps, batch_size=config.batch_size, n_epochs=config.epochs,
            gamma=config.gamma, gae_lambda=config.gae_lambda, clip_range=config.clip_range,
            target_kl=config.target_kl, max_grad_norm=config.max_grad_norm, seed=config.seed,
            device="cpu", verbose=0,
            policy_kwargs=dict(net_arch=dict(pi=list(self.base.spec.network.hidden_sizes),
                                             vf=list(self.base.spec.network.hidden_sizes)),
                               activation_fn=torch.nn.Tanh, ortho_init=False,
                               log_std_init=math.log(config.action_std)))
        policy = self.model.policy
        policy.log_std.requires_grad_(False)
        state_path = self.run_dir / "state.pt"
        if state_path.exists():
            state = torch.load(state_path, weights_only=True)
            policy.load_state_dict(state["policy"])
            policy.optimizer.load_state_dict(state["optimizer"])
            torch.set_rng_state(state["torch_rng"])
        else:
            copy_network_into_actor(self.base.network, policy)
        self.model.num_timesteps = samples

    # -- records --
    def _read_progress(self, allow_config_change: bool) -> dict:
        path = self.run_dir / "progress.json"
        recorded = _recorded_config(self.config)
        if not path.exists():
            return {"seed": self.config.seed, "samples": 0, "updates": 0, "wall_time_s": 0.0,
                    "starting_policy": self.config.env.policy, "config": recorded,
                    "config_changes": [], "rollouts": [], "stages": []}
        progress = json.loads(path.read_text())
        if progress.get("seed") != self.config.seed:
            raise ValueError(f"{path} belongs to a run with seed {progress.get('seed')}; "
                             f"this recipe's seed is {self.config.seed}: use another run_dir")
        # A run recorded before its recipe was kept is taken as made by this one.
        stored = _flatten(json.loads(json.dumps(progress.get("config", recorded))))
        requested = _flatten(json.loads(json.dumps(recorded)))
        changed = sorted(k for k in stored.keys() | requested.keys()
                         if stored.get(k) != requested.get(k))
        if changed and not allow_config_change:
            details = "; ".join(f"{k}: run has {stored.get(k)!r}, recipe {requested.get(k)!r}"
                                for k in changed)
            raise ValueError(f"{path}: the recipe differs from the run's ({details}); resume "
                             f"with the same recipe, allow the change "
                             f"(--allow-config-change), or use another run_dir")
        progress["config"] = recorded
        if changed:  # allowed: recorded at once
            progress.setdefault("config_changes", []).append(
                {"samples": progress["samples"], "fields": changed})
            write_json_atomic(path, progress)
        return progress

    def _save_state(self) -> None:
        policy = self.model.policy
        write_torch_atomic(self.run_dir / "state.pt",
                           {"policy": policy.state_dict(),
                            "optimizer": policy.optimizer.state_dict(),
                            "torch_rng": torch.get_rng_state()})
        write_json_atomic(self.run_dir / "progress.json", self.progress)

    def export(self, path, weights_dtype: str = "float32") -> Path:
        """The current actor as a WalkingPolicy checkpoint at ``path`` (its sidecar says how;
        ``weights_dtype`` as :func:`save_policy`'s)."""
        import copy
        from drake_cassie.policy.checkpoint import PolicyModel, save_policy
        network = copy.deepcopy(self.base.network)
        copy_actor_into_network(self.model.policy, network)
        training = {
            "algorithm": "PPO (stable-baselines3)", "starting_policy": self.config.env.policy,
            "samples": self.progress["samples"], "updates": self.progress["updates"],
            "wall_time_s": self.progress["wall_time_s"], "seed": self.config.seed,
            "reward": dataclasses.asdict(self.config.env.reward),
            "env": {k: v for k, v in dataclasses.asdict(self.config.env).items()
                    if k != "reward"},
            "ppo": {k: v for k, v in dataclasses.asdict(self.config).items() if k != "env"},
        }
        spec = dataclasses.replace(self.base.spec, training=training,
                                   plant_time_step=self.base.spec.plant_time_step,
                                   plant_leg_contact=self.config.env.leg_contact)
        return save_policy(PolicyModel(spec, network), path, weights_dtype=weights_dtype)

    def keep_stages(self) -> list[Path]:
        """Every stage checkpoint of the run, kept in ``stage_destination`` (float16) unless
        it is there already; returns the kept sidecars' paths."""
        from drake_cassie.policy.checkpoint import load_policy, save_policy
        if not self.config.stage_destination:
            return []
        destination = REPOSITORY_ROOT / self.config.stage_destination
        kept = []
        for stage in self.progress["stages"]:
            path = destination / f"{self.config.stage_name}_{stage['samples']:07d}"
            if not path.with_suffix(".json").exists():
                save_policy(load_policy(stage["checkpoint"]), path, weights_dtype="float16")
            kept.append(path.with_suffix(".json"))
        return kept

    # -- training --
    def train(self, max_wall_s: float | None = None) -> dict:
        """Train until ``total_samples`` (or ``max_wall_s`` of wall time this call)."""
        from stable_baselines3.common.callbacks import BaseCallback

        config = self.config
        terms_sum = {name: 0.0 for name in REWARD_TERMS}
        counters = {"steps": 0, "episodes": 0, "falls": 0, "return": 0.0}
        returns = np.zeros(config.num_envs)

        state_path = self.run_dir / "state.pt"

        class Record(BaseCallback):
            def _on_step(self) -> bool:
                for i, info in enumerate(self.locals["infos"]):
                    if "non_finite" in info:  # before the step reaches a PPO update
                        raise PpoFault(
                            f"sample {self.num_timesteps}: environment {i} returned a "
                            f"non-finite {info['non_finite']}; training stopped, the last "
                            f"good checkpoint {state_path} is kept")
                    for name, value in info["reward_terms"].items():
                        terms_sum[name] += value
                    returns[i] += self.locals["rewards"][i]
                    counters["steps"] += 1
                    if self.locals["dones"][i]:
                        counters["episodes"] += 1
                        counters["return"] += returns[i]
                        counters["falls"] += int("fall_reason" in info)
                        returns[i] = 0.0
                return True

        start = time.perf_counter()
        per_update = config.rollout_steps * config.num_envs
        while self.progress["samples"] < config.total_samples:
            if max_wall_s is not None and time.perf_counter() - start > max_wall_s:
                break
            warm = self.progress["samples"] < config.critic_warmup_samples
            for parameter in _actor_parameters(self.model.policy):
                parameter.requires_grad_(not warm)
            for key in terms_sum:
                terms_sum[key] = 0.0
            counters.update(steps=0, episodes=0, falls=0, **{"return": 0.0})
            chunk_start = time.perf_counter()
            self.model.learn(total_timesteps=per_update, reset_num_timesteps=False,
                             callback=Record(), progress_bar=False)
            self.progress["samples"] = int(self.model.num_timesteps)
            self.progress["updates"] += 1
            self.progress["wall_time_s"] += time.perf_counter() - chunk_start
            steps = max(counters["steps"], 1)
            logger = self.model.logger.name_to_value
            record = {
                "samples": self.progress["samples"], "critic_warmup": warm,
                "wall_time_s": round(self.progress["wall_time_s"], 1),
                "samples_per_s": round(per_update / (time.perf_counter() - chunk_start), 1),
                "reward_per_step": sum(terms_sum.values()) / steps,
                "reward_terms_per_step": {k: v / steps for k, v in terms_sum.items()},
                "episodes": counters["episodes"], "falls": counters["falls"],
                "mean_episode_return": (counters["return"] / counters["episodes"]
                                        if counters["episodes"] else None),
                "approx_kl": float(logger.get("train/approx_kl", float("nan"))),
                "value_loss": float(logger.get("train/value_loss", float("nan"))),
            }
            self.progress["rollouts"].append(record)
            print(f"samples {record['samples']:>9} reward/step {record['reward_per_step']:.3f} "
                  f"episodes {record['episodes']} falls {record['falls']} "
                  f"kl {record['approx_kl']:.4f} {record['samples_per_s']:.0f} samples/s"
                  + (" (critic warm-up)" if warm else ""), flush=True)
            for stage in config.stage_samples:
                if (self.progress["samples"] >= stage
                        and stage not in [s["target"] for s in self.progress["stages"]]):
                    path = self.run_dir / "stages" / f"ppo_{stage}"
                    self.export(path)
                    self.progress["stages"].append({"target": stage,
                                                    "samples": self.progress["samples"],
                                                    "checkpoint": str(path)})
                    self.keep_stages()
            if (self.progress["samples"] // config.checkpoint_samples
                    != (self.progress["samples"] - per_update) // config.checkpoint_samples):
                self._save_state()
        self._save_state()
        self.keep_stages()
        self.export(self.run_dir / "final")
        if config.ship_destination:
            self.export(REPOSITORY_ROOT / config.ship_destination, weights_dtype="float16")
        plot_progress(self.progress, self.run_dir / "progress.png")
        return self.progress

    def close(self) -> None:
        self.env.close()


def plot_progress(progress: dict, path, *, bin_samples: int = 20_000) -> None:
    """Reward per step, its weighted components and the share of episodes that fell,
    averaged over bins of ``bin_samples`` environment samples, against samples (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rollouts = progress["rollouts"]
    if not rollouts:
        return
    bins: dict[int, list[dict]] = {}
    for record in rollouts:
        bins.setdefault(record["samples"] // bin_samples, []).append(record)
    groups = [bins[key] for key in sorted(bins)]
    samples = [np.mean([r["samples"] for r in group]) for group in groups]

    def mean(value):
        return [np.mean([value(r) for r in group]) for group in groups]

    figure, (top, middle, bottom) = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    top.plot(samples, mean(lambda r: r["reward_per_step"]))
    top.set_ylabel("reward per step")
    top.set_title(f"PPO fine-tuning (means over {bin_samples:,} samples)")
    for name in REWARD_TERMS:
        middle.plot(samples, mean(lambda r: r["reward_terms_per_step"][name]), label=name)
    middle.set_ylabel("weighted term per step")
    middle.legend(fontsize=7, ncol=3)
    falls = [sum(r["falls"] for r in group) / max(sum(r["episodes"] for r in group), 1)
             for group in groups]
    bottom.plot(samples, falls)
    bottom.set_ylabel("episodes that fell")
    bottom.set_xlabel("environment samples")
    figure.tight_layout()
    save_figure_png(figure, path, dpi=80)
    plt.close(figure)


def main(argv=None) -> int:
    import argparse
    parser = argparse.ArgumentParser(
        prog="drake-cassie finetune",
        description="PPO fine-tuning of a walking policy (see drake_cassie.learning.ppo).")
    parser.add_argument("recipe", help="PPO recipe YAML, e.g. models/recipes/mlp_walking_ppo.yaml")
    parser.add_argument("--max-wall-s", type=float, default=None,
                        help="stop (resumable) after this much wall time, s")
    parser.add_argument("--allow-config-change", action="store_true",
                        help="resume a run although the recipe changed (recorded in "
                             "progress.json's config_changes)")
    args = parser.parse_args(argv)
    try:
        config = load_ppo_config(args.recipe)
    except (FileNotFoundError, ValueError, RuntimeError) as error:
        print(f"drake-cassie finetune: error: {error}", file=sys.stderr)
        return 2
    try:
        run = PpoRun(config, allow_config_change=args.allow_config_change)
    except ValueError as error:
        print(f"drake-cassie finetune: error: {error}", file=sys.stderr)
        return 2
    try:
        progress = run.train(args.max_wall_s)
    except PpoFault as fault:
        print(f"drake-cassie finetune: {fault}", file=sys.stderr)
        return 1
    finally:
        run.close()
    print(f"samples {progress['samples']}, wall time {progress['wall_time_s']:.0f} s, "
          f"run {run.run_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""USV speed benchmark: this package vs. sb3-contrib TRPO, measured side by side in one run.

  python benchmarks/usv_bench.py                 # env steps/s and TRPO iteration/update times
  python benchmarks/usv_bench.py --pendulum      # + GAIL+TRPO sanity run on Pendulum-v1 (slow)

Both TRPOs get the radar Gaussian setup, the same network (conv 10x7x7/4 + ReLU, joined with the
goal vector, FC 400-300 tanh; separate critic), 16 envs x 128 steps per iteration, CG 10 steps,
Fisher subsampling 4, 3 critic epochs of 256-minibatches, max KL 0.01. Ours runs twice: with the
default low-rank CG (``fisher_form=auto``) and with jvp/vjp Fisher-vector products
(``fisher_form=generic``, what a categorical policy uses). Not a test: no timing is asserted
anywhere. Runs on one thread.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from pipeline.usv.algorithms import trpo
from pipeline.usv.env import EnvConfig, RewardConfig, USVEnv, USVVecEnv
from pipeline.usv.policy import Actor, Critic

N_ENVS, N_STEPS = 16, 128


def bench_env(cfg: EnvConfig, seconds: float = 2.0) -> tuple[float, float]:
    """(vectorised numpy steps/s for 16 vessels, single gymnasium env steps/s)."""
    venv = USVVecEnv(cfg, N_ENVS, np.random.default_rng(0))
    venv.reset()
    rng = np.random.default_rng(1)
    acts = rng.uniform(-30, 30, (1000, N_ENVS))
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(acts[n % 1000])
        n += 1
    vec = n * N_ENVS / (time.perf_counter() - t0)
    env = USVEnv(cfg)
    env.reset(seed=0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, _ = env.step(acts[n % 1000, :1].astype(np.float32))
        if term or trunc:
            env.reset()
        n += 1
    return vec, n / (time.perf_counter() - t0)


def bench_ours(cfg: EnvConfig, iters: int, fisher_form: str = "auto") -> dict:
    torch.manual_seed(0)
    actor, critic = Actor(cfg.obs_dim, cfg.radar_size, "gaussian"), Critic(cfg.obs_dim, cfg.radar_size)
    tcfg = trpo.TRPOConfig(n_envs=N_ENVS, n_steps=N_STEPS, fisher_form=fisher_form)
    venv = USVVecEnv(cfg, N_ENVS, np.random.default_rng(0), RewardConfig())
    gen = torch.Generator().manual_seed(0)
    opt = trpo.critic_optimizer(critic, tcfg)
    tracker = trpo.EpisodeTracker(N_ENVS)
    obs = venv.reset()
    collect_t = update_t = 0.0
    for _ in range(iters):
        t0 = time.perf_counter()
        ro, obs = trpo.collect(actor, critic, venv, obs, N_STEPS, gen, tracker, tcfg.value_scale)
        t1 = time.perf_counter()
        tv = trpo.absorbing_values(ro.end, ro.terminated, 0.0, RewardConfig().r_min, tcfg.gamma)
        trpo.update(actor, critic, opt, ro, ro.rewards, tv, tcfg, gen)
        t2 = time.perf_counter()
        collect_t += t1 - t0
        update_t += t2 - t1
    steps = iters * N_ENVS * N_STEPS
    return {"steps_per_s": steps / (collect_t + update_t), "update_s": update_t / iters,
            "collect_steps_per_s": steps / collect_t}


def sb3_trpo(venv, radar_size: int | None, tcfg: trpo.TRPOConfig, seed: int):
    """sb3-contrib's TRPO with the study's networks and the settings of ``tcfg``."""
    import gymnasium as gym
    from sb3_contrib import TRPO
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class RadarExtractor(BaseFeaturesExtractor):
        """The study's conv trunk front: image conv + ReLU, flattened, joined with the vector."""

        def __init__(self, space: gym.spaces.Box):
            side = (radar_size - 7) // 4 + 1
            super().__init__(space, features_dim=10 * side * side + space.shape[0] - radar_size**2)
            self.conv = torch.nn.Sequential(torch.nn.Conv2d(1, 10, 7, 4), torch.nn.ReLU())

        def forward(self, obs):
            img = obs[:, : radar_size**2].reshape(-1, 1, radar_size, radar_size)
            return torch.cat([self.conv(img).flatten(1), obs[:, radar_size**2:]], dim=1)

    extractor = {} if radar_size is None else {"features_extractor_class": RadarExtractor}
    return TRPO("MlpPolicy", venv, n_steps=tcfg.n_steps, batch_size=tcfg.vf_batch, n_critic_updates=tcfg.vf_epochs,
                cg_max_steps=tcfg.cg_iters, cg_damping=tcfg.cg_damping, target_kl=tcfg.max_kl,
                sub_sampling_factor=tcfg.fisher_subsample, line_search_max_iter=tcfg.line_search_steps,
                line_search_shrinking_factor=tcfg.line_search_shrink, gamma=tcfg.gamma, gae_lambda=tcfg.gae_lambda,
                learning_rate=tcfg.vf_lr,
                policy_kwargs=dict(**extractor, share_features_extractor=False, log_std_init=tcfg.log_std_init,
                                   net_arch=dict(pi=[400, 300], vf=[400, 300]), activation_fn=torch.nn.Tanh),
                seed=seed, verbose=0, device="cpu")


def bench_sb3(cfg: EnvConfig, iters: int) -> dict:
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda i=i: USVEnv(cfg) for i in range(N_ENVS)])
    venv.seed(0)
    model = sb3_trpo(venv, cfg.radar_size, trpo.TRPOConfig(n_envs=N_ENVS, n_steps=N_STEPS), seed=0)
    train_time = [0.0]
    orig = model.train

    def timed_train():
        t0 = time.perf_counter()
        orig()
        train_time[0] += time.perf_counter() - t0

    model.train = timed_train
    t0 = time.perf_counter()
    model.learn(total_timesteps=iters * N_ENVS * N_STEPS)
    total = time.perf_counter() - t0
    steps = iters * N_ENVS * N_STEPS
    return {"steps_per_s": steps / total, "update_s": train_time[0] / iters,
            "collect_steps_per_s": steps / (total - train_time[0])}


# ---------------------------------------------------------------- Pendulum-v1 sanity check
PENDULUM_RANDOM, PENDULUM_EXPERT_REF = -1248.0, -109.0  # reference scores quoted in the brief


def pendulum_expert(obs: np.ndarray) -> np.ndarray:
    """Energy-pumping swing-up, PD balance near the top; torque in [-2, 2]."""
    cos, sin, thdot = obs[:, 0], obs[:, 1], obs[:, 2]
    th = np.arctan2(sin, cos)
    # thddot = 15 sin(th) + 3 u, so E = thdot^2 / 2 + 15 (cos th - 1) is 0 at rest upright and
    # dE/dt = 3 u thdot: push along thdot while E < 0.
    energy = 0.5 * thdot**2 + 15.0 * (cos - 1.0)
    pump = np.clip(-1.0 * energy * np.sign(thdot), -2, 2)
    balance = np.clip(-(20.0 * th + 5.0 * thdot), -2, 2)
    return np.where(cos > 0.85, balance, np.where(np.abs(thdot) < 1e-3, 2.0, pump))


class PendulumVec:
    """Pendulum-v1 vectorised for pipeline.usv.algorithms.trpo: actions arrive in the +-30 'degree' range."""

    def __init__(self, n: int, seed: int):
        import gymnasium as gym
        self.envs = [gym.make("Pendulum-v1") for _ in range(n)]
        self.n, self.seed, self.obs_dim = n, seed, 3

    def reset(self):
        return np.stack([e.reset(seed=self.seed + i)[0] for i, e in enumerate(self.envs)]).astype(np.float32)

    def step(self, deg):
        out, rew, term, trunc, final = [], np.zeros(self.n), np.zeros(self.n, bool), np.zeros(self.n, bool), []
        for i, e in enumerate(self.envs):
            o, r, te, tr, _ = e.step(np.array([deg[i] / 30.0 * 2.0], np.float32))
            rew[i], term[i], trunc[i] = r, te, tr
            final.append(o)
            if te or tr:
                o, _ = e.reset()
            out.append(o)
        return (np.stack(out).astype(np.float32), rew, term, trunc,
                {"final_obs": np.stack(final).astype(np.float32), "end": np.zeros(self.n, dtype=np.int64)})


def pendulum_score(policy_fn, episodes: int = 10, seed: int = 100) -> float:
    import gymnasium as gym
    env = gym.make("Pendulum-v1")
    total = []
    for k in range(episodes):
        o, _ = env.reset(seed=seed + k)
        ret, done = 0.0, False
        while not done:
            o, r, te, tr, _ = env.step(np.asarray(policy_fn(o[None])[0:1], np.float32))
            ret += r
            done = te or tr
        total.append(ret)
    return float(np.mean(total))


def bench_pendulum(total_steps: int) -> None:
    from pipeline.usv.algorithms import gail
    from pipeline.usv.policy import Discriminator
    expert_score = pendulum_score(pendulum_expert)
    # demonstrations: 20 expert episodes
    import gymnasium as gym
    env = gym.make("Pendulum-v1")
    obs, acts = [], []
    for k in range(20):
        o, _ = env.reset(seed=k)
        for _ in range(200):
            a = pendulum_expert(o[None])
            obs.append(o); acts.append(a[0] / 2.0 * 30.0)
            o, *_ = env.step(a.astype(np.float32))
    torch.manual_seed(0)
    actor, critic, disc = Actor(3, None, "gaussian"), Critic(3, None), Discriminator(3, None)
    gcfg = gail.GAILConfig(reward_form="positive")
    tcfg = trpo.TRPOConfig(n_envs=8, n_steps=256, gamma=0.95, max_kl=0.02, value_scale=0.1)
    expert = gail.ExpertSet(np.array(obs, np.float32), np.array(acts), np.zeros(0, np.int64), "gaussian", True)
    t0 = time.perf_counter()
    marks = []

    def prog(info):
        if len(marks) == 0 or info["steps"] - marks[-1][0] >= total_steps // 10:
            marks.append((info["steps"], info["env_return"]))
            print(f"  pendulum GAIL {info['steps']:7d} steps: training return {info['env_return']:8.1f} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)

    gail.learn(actor, critic, disc, PendulumVec(8, 0), expert, tcfg, gcfg, total_steps, torch.Generator().manual_seed(0), prog)

    def act(o):
        with torch.no_grad():
            return actor.to_degrees(actor.mode(torch.as_tensor(o, dtype=torch.float32))) / 30.0 * 2.0

    score = pendulum_score(act)
    norm = (score - PENDULUM_RANDOM) / (expert_score - PENDULUM_RANDOM)
    norm_ref = (score - PENDULUM_RANDOM) / (PENDULUM_EXPERT_REF - PENDULUM_RANDOM)
    print(f"Pendulum-v1: scripted expert {expert_score:.1f} (reference {PENDULUM_EXPERT_REF}), random "
          f"{PENDULUM_RANDOM}, GAIL {score:.1f} after {total_steps} steps -> normalised {norm:.2f} vs. "
          f"our expert, {norm_ref:.2f} vs. the reference expert (aim >= 0.8)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iters", type=int, default=3, help="TRPO iterations timed per implementation")
    parser.add_argument("--pendulum", action="store_true", help="also run GAIL+TRPO on Pendulum-v1 (slow)")
    parser.add_argument("--pendulum-steps", type=int, default=250_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = EnvConfig(obs_kind="radar")
    vec, single = bench_env(cfg)
    ours = bench_ours(cfg, args.iters)
    generic = bench_ours(cfg, args.iters, "generic")
    sb3 = bench_sb3(cfg, args.iters)
    print(f"env steps/s (radar {cfg.radar_size}x{cfg.radar_size}): numpy batch of {N_ENVS}: {vec:,.0f}; "
          f"single gymnasium env: {single:,.0f}")
    print(f"{'':28s}{'ours':>10s}{'ours generic':>14s}{'sb3-contrib':>13s}{'ours/sb3':>10s}{'generic/sb3':>13s}")
    for key, label in [("steps_per_s", "training steps/s (all in)"), ("collect_steps_per_s", "rollout steps/s"),
                       ("update_s", "update time / iteration (s)")]:
        a, g, b = ours[key], generic[key], sb3[key]
        r1, r2 = (a / b, g / b) if key != "update_s" else (b / a, b / g)
        print(f"{label:28s}{a:10.2f}{g:14.2f}{b:13.2f}{r1:9.1f}x{r2:12.1f}x")
    if args.pendulum:
        bench_pendulum(args.pendulum_steps)


if __name__ == "__main__":
    main()

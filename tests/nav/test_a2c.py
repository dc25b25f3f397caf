"""A2C math against hand-computed numbers, the original's flags, and learning on a corridor."""

import math

import torch

from pipeline.nav.algorithms.a2c import A2C, A2CConfig, a2c_loss, nstep_returns
from pipeline.nav.optim import RMSPropConfig, ZhuRMSProp, clip_gradients, linear_lr, make_optimizer, optimizer_step
from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic
from tests.nav.conftest import corridor_scene


def test_nstep_returns_bootstrap_and_terminal_cut():
    rewards = torch.tensor([[-0.01, -0.01], [-0.01, 1.0], [-0.01, -0.01]])
    dones = torch.tensor([[False, False], [False, True], [False, False]])
    out = nstep_returns(rewards, dones, torch.tensor([2.0, 5.0]), gamma=0.9)
    # agent 0: R2 = -0.01 + 0.9 * 2 = 1.79, R1 = -0.01 + 0.9 * 1.79, R0 = -0.01 + 0.9 * R1
    # agent 1: R2 = -0.01 + 0.9 * 5 = 4.49 (a new episode), R1 = 1.0 (cut), R0 = -0.01 + 0.9 * 1.0
    expected = torch.tensor([[1.4309, 0.89], [1.601, 1.0], [1.79, 4.49]])
    assert torch.allclose(out, expected, atol=1e-6)


def test_a2c_loss_and_advantages_by_hand():
    logp = torch.log(torch.tensor([[0.5, 0.25]]))
    ent = torch.tensor([[1.0, 2.0]])
    values = torch.tensor([[1.0, 3.0]], requires_grad=True)
    returns = torch.tensor([[2.0, 2.0]])
    loss, parts = a2c_loss(logp, ent, values, returns, beta=0.01, value_coef=0.5)
    # advantages +1, -1; policy = -mean(log .5 * 1, log .25 * -1) = -(log 2) / 2; value = mean(1, 1)
    assert math.isclose(parts["policy_loss"], -math.log(2) / 2, rel_tol=1e-6)
    assert math.isclose(parts["value_loss"], 1.0, rel_tol=1e-6) and math.isclose(parts["advantage"], 0.0, abs_tol=1e-7)
    assert math.isclose(float(loss.detach()), -math.log(2) / 2 + 0.5 - 0.01 * 1.5, rel_tol=1e-6)
    loss.backward()  # d/dV 0.5 * mean_b (R - V)^2 * 2 ... = value_coef * 2 (V - R) / B
    assert torch.allclose(values.grad, torch.tensor([[-0.5, 0.5]]))


def test_frame_mean_reduction_divides_by_t_max():
    # two steps, one agent: agent_mean sums over t, frame_mean averages over the 2 frames
    logp = torch.log(torch.tensor([[0.5], [0.25]]))
    ent = torch.tensor([[1.0], [2.0]])
    values = torch.tensor([[1.0], [3.0]])
    returns = torch.tensor([[2.0], [2.0]])
    _, a = a2c_loss(logp, ent, values, returns, beta=0.01, value_coef=0.25, reduction="agent_mean")
    loss, f = a2c_loss(logp, ent, values, returns, beta=0.01, value_coef=0.25, reduction="frame_mean")
    # policy: -(log .5 * 1 + log .25 * -1) = -log 2 summed; value: 1 + 1 summed
    assert math.isclose(a["policy_loss"], -math.log(2), rel_tol=1e-6) and math.isclose(a["value_loss"], 2.0)
    assert math.isclose(f["policy_loss"], -math.log(2) / 2, rel_tol=1e-6) and math.isclose(f["value_loss"], 1.0)
    assert math.isclose(float(loss), -math.log(2) / 2 + 0.25 * 1.0 - 0.01 * 1.5, rel_tol=1e-6)


def test_zhu_value_loss_is_quarter_sum_of_squares():
    # Zhu: value_loss = 0.5 * tf.nn.l2_loss(R - V) = 0.5 * sum((R - V)^2) / 2; our term is value_coef * sum
    values = torch.tensor([[1.0], [4.0]])
    returns = torch.tensor([[3.0], [1.0]])
    zero = torch.zeros(2, 1)
    loss, _ = a2c_loss(zero, zero, values, returns, beta=0.0, value_coef=0.25)
    assert math.isclose(float(loss), 0.5 * (2.0 ** 2 + 3.0 ** 2) / 2, rel_tol=1e-6)


def test_per_variable_clip_scales_each_tensor_alone():
    a = torch.nn.Parameter(torch.zeros(2))
    b = torch.nn.Parameter(torch.zeros(1))
    a.grad = torch.tensor([30.0, 40.0])  # norm 50 > 40: scaled to 40
    b.grad = torch.tensor([30.0])        # norm 30: unchanged
    norm = clip_gradients([a, b], 40.0, "per_variable")
    assert math.isclose(norm, math.sqrt(50.0 ** 2 + 30.0 ** 2), rel_tol=1e-6)
    assert torch.allclose(a.grad, torch.tensor([24.0, 32.0])) and torch.allclose(b.grad, torch.tensor([30.0]))
    a.grad, b.grad = torch.tensor([30.0, 40.0]), torch.tensor([30.0])
    clip_gradients([a, b], 40.0, "global")  # one norm sqrt(3400) ~ 58.3 for both
    scale = 40.0 / math.sqrt(3400.0)
    assert torch.allclose(a.grad, torch.tensor([30.0, 40.0]) * scale) and torch.allclose(b.grad, torch.tensor([30.0]) * scale)


def test_adam_first_step_moves_by_lr():
    p = torch.nn.Parameter(torch.tensor([1.0]))
    p.grad = torch.tensor([0.5])
    opt = make_optimizer([p], "adam", RMSPropConfig(), 1e-8, "train.drl")
    optimizer_step(opt, 0.01)  # bias-corrected Adam: first step is lr * sign(g)
    assert math.isclose(float(p.detach()), 0.99, rel_tol=1e-6)


def test_zhu_rmsprop_one_step_by_hand():
    p = torch.nn.Parameter(torch.tensor([1.0]))
    p.grad = torch.tensor([2.0])
    ZhuRMSProp([p], RMSPropConfig()).step(lr=0.1)
    ms = 0.99 * 1.0 + 0.01 * 4.0  # running average starts at 1.0
    assert math.isclose(float(p.detach()), 1.0 - 0.1 * 2.0 / math.sqrt(ms + 0.1), rel_tol=1e-6)
    q = torch.nn.Parameter(torch.tensor([1.0]))
    q.grad = torch.tensor([2.0])
    ZhuRMSProp([q], RMSPropConfig(init_square_avg=0.0, eps_inside_sqrt=False)).step(lr=0.1)
    assert math.isclose(float(q.detach()), 1.0 - 0.1 * 2.0 / (math.sqrt(0.04) + 0.1), rel_tol=1e-6)


def test_lr_annealing_reaches_zero():
    assert linear_lr(7e-4, 0, 100) == 7e-4
    assert math.isclose(linear_lr(7e-4, 50, 100), 3.5e-4)
    assert linear_lr(7e-4, 100, 100) == 0.0 and linear_lr(7e-4, 150, 100) == 0.0


def _corridor_a2c(cfg: A2CConfig, seed=0):
    ss = SceneSet([NavScene.from_scene(corridor_scene(), [4])])
    g = torch.Generator().manual_seed(seed)
    model = SiameseActorCritic(16, ss.names, 64, generator=g)
    return ss, model, A2C(model, ss, cfg, EnvConfig(progress_reward=0.0, max_episode_steps=100), g)


def test_clip_reward_flag_changes_returns():
    seen = {}
    for clip in (True, False):
        _, _, a2c = _corridor_a2c(A2CConfig(num_envs_per_scene=64, clip_reward=clip))
        a2c.update(7e-4)
        ro = a2c.last_rollout
        goal = ro["rewards"] > 0.5  # the step that reached the target (same seed: same steps)
        assert goal.any()
        seen[clip] = (ro["rewards"][goal], ro["returns"][goal])
    assert torch.allclose(seen[True][0], torch.tensor(1.0)) and torch.allclose(seen[False][0], torch.tensor(10.0))
    assert torch.allclose(seen[True][1], torch.tensor(1.0)) and torch.allclose(seen[False][1], torch.tensor(10.0))


def _mean_steps(ss, model, policy: str, episodes=200, cap=100) -> float:
    g = torch.Generator().manual_seed(99)
    env = NavEnv(ss, episodes, EnvConfig(progress_reward=0.0, max_episode_steps=cap), g)
    env.state[:] = 0
    env.history[:] = 0
    lengths = torch.full((episodes,), cap)
    alive = torch.ones(episodes, dtype=torch.bool)
    with torch.no_grad():
        t = model.tables(ss.features)
        for k in range(cap):
            if policy == "random":
                a = torch.randint(0, 4, (episodes,), generator=g)
            else:
                logits, _ = model.heads_forward(model.trunk(t, env.history, env.target), [(0, slice(0, episodes))])
                a = torch.multinomial(torch.softmax(logits, 1), 1, generator=g).squeeze(1)
            _, done, _ = env.step(a)
            lengths[done & alive] = k + 1
            alive &= ~done
    return float(lengths.float().mean())


def test_drl_beats_random_on_corridor():
    cfg = A2CConfig(num_envs_per_scene=32, lr=0.05)
    ss, model, a2c = _corridor_a2c(cfg)
    random_steps = _mean_steps(ss, model, "random")
    n = 100
    for i in range(n):
        a2c.update(linear_lr(cfg.lr, i * a2c.frames_per_update, n * a2c.frames_per_update))
    trained = _mean_steps(ss, model, "policy")
    assert random_steps > 25  # from state 0, four steps from the goal
    assert trained < 0.5 * random_steps, (trained, random_steps)


def test_per_frame_update_equals_tables_update():
    # Two scenes, several agents, episodes ending inside rollouts: both ways of computing the
    # siamese layer, each with the rollout recomputed or differentiated where it was acted
    # (loss_from_rollout), give the same rollout, loss and weights after three updates. With the
    # original's RMSProp, whose step shrinks with the gradient, equal weights mean equal gradients;
    # torch-style RMSProp's first steps are about lr x sign(g), which turns a rounding difference
    # in a near-zero gradient into a full step.
    from tests.nav.conftest import grid_scene

    results = {}
    for mode in ("tables", "frames"):
        for fused in (False, True):
            ss = SceneSet([NavScene.from_scene(grid_scene(dim=16), [0, 5, 7]),
                           NavScene.from_scene(corridor_scene(dim=16, seed=1), [4])])
            g = torch.Generator().manual_seed(5)
            model = SiameseActorCritic(16, ss.names, 32, generator=g)
            cfg = A2CConfig(num_envs_per_scene=6, first_layer=mode, loss_from_rollout=fused, rmsprop=RMSPropConfig())
            a2c = A2C(model, ss, cfg, EnvConfig(progress_reward=0.0, max_episode_steps=50), g)
            assert a2c.first_layer == mode
            stats = [a2c.update(1e-2) for _ in range(3)]
            results[mode, fused] = (stats, a2c.last_rollout, {k: v.detach().clone() for k, v in model.state_dict().items()})
    st_t, ro_t, w_t = results["tables", False]
    assert ro_t["dones"].any()
    for key in [("frames", False), ("tables", True), ("frames", True)]:
        st_f, ro_f, w_f = results[key]
        assert torch.equal(ro_t["rewards"], ro_f["rewards"]) and torch.equal(ro_t["dones"], ro_f["dones"]), key
        for a, b in zip(st_t, st_f):
            assert math.isclose(a["loss"], b["loss"], rel_tol=1e-4, abs_tol=1e-5), key
        for k in w_t:
            assert torch.allclose(w_t[k], w_f[k], atol=1e-5), (key, k)


def test_auto_first_layer_picks_frames_below_state_count():
    ss = SceneSet([NavScene.from_scene(corridor_scene(dim=16), [4])])
    g = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(16, ss.names, 32, generator=g)
    small = A2C(model, ss, A2CConfig(num_envs_per_scene=1, t_max=2), EnvConfig(progress_reward=0.0), g)
    big = A2C(model, ss, A2CConfig(num_envs_per_scene=64), EnvConfig(progress_reward=0.0), g)
    assert small.frames_per_update < ss.num_states and small.first_layer == "frames"
    assert big.frames_per_update >= ss.num_states and big.first_layer == "tables"


def test_batched_update_gives_the_per_worker_reference_gradient():
    """One agent, one rollout that reaches no goal: A2C.update (tables or sparse first layer; rollout
    without autograd, then one recomputed forward, or the acting passes differentiated) gives the loss and gradient of the original's
    per-worker step (:func:`per_worker_loss`, plain per-frame forward), with the shipped config."""
    import copy

    from pipeline.config import compose
    from pipeline.nav.algorithms.a2c import per_worker_loss
    from pipeline.nav.schedule import train_config

    shipped = train_config(compose()["train"]).drl
    for first_layer, fused in [("tables", False), ("frames", False), ("tables", True), ("frames", True)]:
        cfg = A2CConfig(**{**shipped.__dict__, "num_envs_per_scene": 1, "first_layer": first_layer,
                           "loss_from_rollout": fused, "grad_clip_norm": 0.0})
        ss = SceneSet([NavScene.from_scene(corridor_scene(n=40), [0])])
        for seed in range(100):  # a start more than t_max steps from the target: no episode ends
            g = torch.Generator().manual_seed(seed)
            model = SiameseActorCritic(16, ss.names, 32, generator=g)
            a2c = A2C(model, ss, cfg, EnvConfig(progress_reward=0.0, max_episode_steps=100), g)
            if int(a2c.env.start_dist[0]) > cfg.t_max:
                break
        reference_model = copy.deepcopy(model)
        env = NavEnv(ss, 1, EnvConfig(progress_reward=0.0, max_episode_steps=100), torch.Generator())
        env.load_state_dict(a2c.env.state_dict())
        gen = torch.Generator()
        gen.set_state(g.get_state())
        stats = a2c.update(0.0)  # lr 0: the weights stay, the gradient stays in .grad
        loss, frames = per_worker_loss(reference_model, env, gen, t_max=cfg.t_max, gamma=cfg.gamma,
                                       beta=cfg.entropy_beta, value_coef=cfg.value_coef)
        loss.backward()
        assert frames == cfg.t_max and stats["frames"] == cfg.t_max
        assert math.isclose(stats["loss"], float(loss.detach()), rel_tol=1e-4, abs_tol=1e-6), (first_layer, fused)
        for (name, p), q in zip(model.named_parameters(), reference_model.parameters()):
            if q.grad is None:
                assert p.grad is None or not p.grad.any(), name
                continue
            assert torch.allclose(p.grad, q.grad, rtol=1e-3, atol=1e-6), (first_layer, fused, name)


def test_an_episode_cut_at_the_step_cap_is_terminal_as_in_the_original():
    """Zhu's code merges the cap and the goal into one `done`: the return at the capped step is its
    reward alone (no bootstrap from the value of the state it stopped in)."""
    ss = SceneSet([NavScene.from_scene(corridor_scene(n=40), [0])])
    g = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(16, ss.names, 32, generator=g)
    cfg = A2CConfig(num_envs_per_scene=8, t_max=5)
    a2c = A2C(model, ss, cfg, EnvConfig(progress_reward=0.0, max_episode_steps=3), g)
    a2c.update(0.0)
    ro = a2c.last_rollout
    capped = ro["dones"] & (ro["rewards"] < 0)  # done without the goal reward: the cap
    assert capped.any()
    assert torch.allclose(ro["returns"][capped], ro["rewards"][capped])


def test_bootstrap_truncation_adds_the_value_of_the_state_an_episode_was_cut_in():
    """With every value V = c (a value head of zero weights and bias c), a step cut at the cap has
    return r + gamma * c with ``bootstrap_truncation``, r without (Zhu); steps that reach the
    goal are terminal either way."""
    c = 2.5
    seen = {}
    for flag in (False, True):
        ss = SceneSet([NavScene.from_scene(corridor_scene(n=12), [0])])
        g = torch.Generator().manual_seed(1)
        model = SiameseActorCritic(16, ss.names, 32, generator=g)
        with torch.no_grad():
            model.heads[0].value.weight.zero_()
            model.heads[0].value.bias.fill_(c)
        cfg = A2CConfig(num_envs_per_scene=16, t_max=5, bootstrap_truncation=flag)
        a2c = A2C(model, ss, cfg, EnvConfig(progress_reward=0.0, max_episode_steps=3), g)
        a2c.update(0.0)
        seen[flag] = a2c.last_rollout
    for ro in seen.values():
        capped = ro["dones"] & (ro["rewards"] < 0)  # done without the goal reward: the cap
        reached = ro["dones"] & (ro["rewards"] > 0)
        assert capped.any()
        assert torch.allclose(ro["returns"][reached], ro["rewards"][reached])
    off, on = seen[False], seen[True]
    assert torch.equal(off["rewards"], on["rewards"]) and torch.equal(off["dones"], on["dones"])  # same rollout
    capped = off["dones"] & (off["rewards"] < 0)
    assert torch.allclose(off["returns"][capped], off["rewards"][capped])
    assert torch.allclose(on["returns"][capped], on["rewards"][capped] + cfg.gamma * c)
    # before a cut the return discounts it: R_{t-1} = r_{t-1} + gamma R_t
    t, b = capped.nonzero()[0].tolist()
    if t > 0 and not bool(on["dones"][t - 1, b]):
        assert torch.isclose(on["returns"][t - 1, b], on["rewards"][t - 1, b] + cfg.gamma * on["returns"][t, b])

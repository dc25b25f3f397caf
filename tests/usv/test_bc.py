"""USV behavioural cloning: the loss is the expert actions' negative log-likelihood, computed by
hand here, and training on demonstrations makes the policy reproduce them."""

import math

import numpy as np
import pytest
import torch

from pipeline.usv.algorithms import bc
from pipeline.usv.env import SetupError, bin_to_degrees
from pipeline.usv.policy import Actor


def test_targets_are_the_raw_action_and_the_bin():
    deg = np.array([-30.0, -0.5, 0.0, 15.0, 29.9])
    assert bc.targets(deg, "gaussian").tolist() == pytest.approx([-1.0, -0.5 / 30, 0.0, 0.5, 29.9 / 30])
    bins = bc.targets(deg, "categorical").numpy()
    assert bins.tolist() == [0, 19, 20, 30, 39]
    assert np.all(np.abs(bin_to_degrees(bins) - deg) <= 0.75 + 1e-9)  # bins are 1.5 degrees wide


def test_loss_by_hand():
    torch.manual_seed(0)
    g = Actor(6, None, "gaussian", log_std_init=math.log(0.5))
    with torch.no_grad():
        g.head.weight.zero_()
        g.head.bias.fill_(0.2)  # mean 0.2 for every observation, std 0.5
    x, z = torch.zeros(2, 6), torch.tensor([0.2, 0.7])
    nll = [0.5 * ((zi - 0.2) / 0.5) ** 2 + math.log(0.5) + 0.5 * math.log(2 * math.pi) for zi in (0.2, 0.7)]
    assert float(bc.loss(g, x, z).detach()) == pytest.approx(np.mean(nll), abs=1e-6)
    c = Actor(6, None, "categorical")
    with torch.no_grad():
        c.head.weight.zero_()
        c.head.bias.zero_()
        c.head.bias[3] = math.log(2.0)  # bin 3 twice as likely as each of the other 39
    assert float(bc.loss(c, torch.zeros(1, 6), torch.tensor([3])).detach()) == pytest.approx(-math.log(2 / 41), abs=1e-6)


@pytest.mark.parametrize("action_type", ["gaussian", "categorical"])
def test_training_reproduces_the_demonstrations(action_type):
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(400, 6)).astype(np.float32)
    deg = np.clip(20.0 * np.tanh(obs[:, 0] - obs[:, 1]), -30, 30)  # an expert that is a function of x
    torch.manual_seed(1)
    actor = Actor(6, None, action_type)
    before = float(bc.loss(actor, torch.as_tensor(obs), bc.targets(deg, action_type)).detach())
    cfg = bc.BCConfig(batch_size=64, lr=1e-3, log_every=100)  # the default lr
    log = bc.learn(actor, obs, deg, action_type, cfg, 600, torch.Generator().manual_seed(0))
    assert [r["steps"] for r in log] == [100, 200, 300, 400, 500, 600]
    assert log[-1]["loss"] < before and log[-1]["match"] > 0.9  # share of pairs reproduced (bin, or 1.5 degrees)


def test_bad_settings_are_named():
    from pipeline import usv as usvlib
    from pipeline.common.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^usv\.bc\.batch_size: 0; must be"):
        usvlib.bc_config({"bc": {"batch_size": 0}})
    with pytest.raises(SetupError, match="total_steps.bc"):
        bc.learn(Actor(6, None, "gaussian"), np.zeros((4, 6), np.float32), np.zeros(4), "gaussian", bc.BCConfig(), 0,
                 torch.Generator())

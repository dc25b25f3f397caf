"""Encoders: registry, real ImageNet weights for EfficientNet-Lite0, ResNet-50 loading, random CNN."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.common.errors import ConfigError
from pipeline.scenes.encoders import ENCODERS, ResNet50, get_encoder

torch.set_num_threads(1)


def _grace_hopper_224() -> np.ndarray:
    from matplotlib import cbook
    from PIL import Image

    with cbook.get_sample_data("grace_hopper.jpg") as fh:
        img = Image.open(fh).convert("RGB")
    w, h = img.size
    s = min(w, h)
    img = img.crop(((w - s) // 2, (h - s) // 2, (w - s) // 2 + s, (h - s) // 2 + s)).resize((224, 224), Image.BILINEAR)
    return np.asarray(img, dtype=np.uint8)[None]


def test_unknown_encoder_lists_valid_names():
    with pytest.raises(ValueError) as err:
        get_encoder("resnet_fake")
    for name in ENCODERS:
        assert name in str(err.value)


def test_efficientnet_lite0_weights_are_real():
    enc = get_encoder("efficientnet_lite0")
    img = _grace_hopper_224()
    top5 = np.argsort(enc.logits(img)[0])[::-1][:5]
    assert 652 in top5  # ImageNet 652 = military uniform (Grace Hopper in uniform)
    feat = enc.encode(np.concatenate([img, img[:, ::-1]]), batch_size=1)
    assert feat.shape == (2, 1, 1280) and feat.dtype == np.float32
    assert np.isfinite(feat).all() and not np.allclose(feat[0], feat[1])
    assert enc.attrs["encoder"] == "efficientnet_lite0" and enc.attrs["encoder_dim"] == 1280
    assert "ImageNet" in enc.attrs["encoder_weights"]


def test_resnet50_missing_weights_names_the_path(tmp_path):
    missing = tmp_path / "nope" / "resnet50.pth"
    with pytest.raises(ConfigError, match=str(missing)):
        get_encoder("resnet50", weights=missing)
    with pytest.raises(ValueError, match="weights"):
        get_encoder("resnet50")


def test_resnet50_loads_a_torchvision_layout_state_dict(tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "resnet50_random.pth"
    torch.save(ResNet50().state_dict(), path)
    enc = get_encoder("resnet50", weights=path, weights_origin="random test")
    rng = np.random.default_rng(0)
    imgs = rng.integers(0, 256, size=(2, 60, 80, 3), dtype=np.uint8)
    feat = enc.encode(imgs, batch_size=2)
    assert feat.shape == (2, 1, 2048) and feat.dtype == np.float32 and np.isfinite(feat).all()
    assert enc.attrs["encoder"] == "resnet50" and "random test" in enc.attrs["encoder_weights"]


def test_resnet50_rejects_a_foreign_state_dict(tmp_path):
    path = tmp_path / "other.pth"
    torch.save({"weight": torch.zeros(3)}, path)
    with pytest.raises(ValueError, match="not a torchvision ResNet-50"):
        get_encoder("resnet50", weights=path)


def test_random_cnn_is_seeded_and_honest():
    rng = np.random.default_rng(1)
    imgs = rng.integers(0, 256, size=(5, 40, 40, 3), dtype=np.uint8)
    a = get_encoder("random_cnn", dim=16, seed=7).encode(imgs, batch_size=2)
    b = get_encoder("random_cnn", dim=16, seed=7).encode(imgs, batch_size=5)
    c = get_encoder("random_cnn", dim=16, seed=8).encode(imgs)
    assert a.shape == (5, 1, 16)
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    assert not np.allclose(a, c)
    assert not np.allclose(a[0], a[1])  # different images, different features
    attrs = get_encoder("random_cnn", dim=16, seed=7).attrs
    assert "resnet" not in " ".join(str(v) for v in attrs.values()).lower()
    assert "random" in attrs["encoder_weights"]


def test_encode_rejects_bad_images():
    enc = get_encoder("random_cnn", dim=4)
    with pytest.raises(ValueError, match="uint8"):
        enc.encode(np.zeros((1, 8, 8, 3), np.float32))
    with pytest.raises(ValueError, match="shape"):
        enc.encode(np.zeros((8, 8, 3), np.uint8))

"""The scene-dump contract: round trip, accepted dtypes, and every refusal names file, key, index."""

import dataclasses

import h5py
import numpy as np
import pytest

from pipeline.scenes.contract import KEYS, Scene, SceneError, read_scene, validate_scene, write_scene
from pipeline.scenes.sources.grid import make_grid_scene


@pytest.fixture
def scene():
    return make_grid_scene(4, 3, obstacle_fraction=0.1, seed=2)


def _write_raw(path, scene, **replace):
    arrays = {
        "observation": scene.observation,
        "resnet_feature": scene.resnet_feature,
        "location": scene.location,
        "rotation": scene.rotation,
        "graph": scene.graph,
        "shortest_path_distance": scene.distance,
    }
    arrays.update(replace)
    with h5py.File(path, "w") as fh:
        for k, v in arrays.items():
            if v is not None:
                fh.create_dataset(k, data=v)


def test_roundtrip_identical(tmp_path, scene):
    path = tmp_path / "s.h5"
    write_scene(path, scene)
    back = read_scene(path)
    for key, a, b in [("observation", scene.observation, back.observation),
                      ("resnet_feature", scene.resnet_feature, back.resnet_feature),
                      ("location", scene.location, back.location), ("rotation", scene.rotation, back.rotation),
                      ("graph", scene.graph, back.graph), ("distance", scene.distance, back.distance)]:
        assert np.array_equal(a, b), key
    assert back.attrs["source"] == "grid" and back.attrs["seed"] == 2
    assert back.name == "s"


def test_accepts_int32_float64_and_many_crops(tmp_path, scene):
    path = tmp_path / "thor_like.h5"
    feats = np.repeat(scene.resnet_feature.astype(np.float64), 10, axis=1)  # K = 10 like THOR
    _write_raw(path, scene, graph=scene.graph.astype(np.int32), resnet_feature=feats,
               shortest_path_distance=scene.distance.astype(np.int64), location=scene.location.astype(np.float64),
               rotation=scene.rotation.astype(np.float32))
    back = read_scene(path)
    assert back.resnet_feature.shape[1] == 10 and back.resnet_feature.dtype == np.float32
    assert back.graph.dtype == np.int64 and np.array_equal(back.graph, scene.graph)


@pytest.mark.parametrize("key", KEYS)
def test_missing_key(tmp_path, scene, key):
    path = tmp_path / "bad.h5"
    _write_raw(path, scene, **{key: None})
    with pytest.raises(SceneError, match=rf"bad.h5: key '{key}': missing"):
        read_scene(path)


def test_graph_id_out_of_range_names_first_index(tmp_path, scene):
    g = scene.graph.copy()
    g[3, 2] = scene.num_states
    g[5, 0] = -7
    path = tmp_path / "bad.h5"
    _write_raw(path, scene, graph=g)
    with pytest.raises(SceneError, match=r"key 'graph': index \[3, 2\]"):
        read_scene(path)


def test_inconsistent_distance_names_first_index(tmp_path, scene):
    d = scene.distance.copy()
    d[2, 4] += 1
    path = tmp_path / "bad.h5"
    _write_raw(path, scene, shortest_path_distance=d)
    with pytest.raises(SceneError, match=r"shortest_path_distance': index \[2, 4\]"):
        read_scene(path)


def test_nan_feature(tmp_path, scene):
    f = scene.resnet_feature.copy()
    f[6, 0, 1] = np.nan
    path = tmp_path / "bad.h5"
    _write_raw(path, scene, resnet_feature=f)
    with pytest.raises(SceneError, match=r"resnet_feature': non-finite value nan at index \[6, 0, 1\]"):
        read_scene(path)


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("graph", lambda s: s.graph[:, :3], r"graph': shape"),
        ("graph", lambda s: s.graph.astype(np.float32), r"graph': dtype float32"),
        ("observation", lambda s: s.observation.astype(np.float32), r"observation': dtype float32"),
        ("resnet_feature", lambda s: s.resnet_feature[:-1], r"resnet_feature': shape"),
        ("resnet_feature", lambda s: s.resnet_feature.astype(np.int32), r"resnet_feature': dtype int32"),
        ("location", lambda s: s.location[:, :1], r"location': shape"),
        ("rotation", lambda s: s.rotation + 45, r"rotation': index \[0\]"),
        ("shortest_path_distance", lambda s: s.distance[:-1], r"shortest_path_distance': shape"),
    ],
)
def test_wrong_shape_or_dtype(tmp_path, scene, key, value, message):
    path = tmp_path / "bad.h5"
    _write_raw(path, scene, **{key: value(scene)})
    with pytest.raises(SceneError, match=message):
        read_scene(path)


def test_empty_scene_refused(tmp_path):
    empty = Scene(np.zeros((0, 4, 4, 3), np.uint8), np.zeros((0, 1, 2), np.float32), np.zeros((0, 2), np.float32),
                  np.zeros(0, np.int64), np.zeros((0, 4), np.int64), np.zeros((0, 0), np.int32))
    with pytest.raises(SceneError, match="empty"):
        write_scene(tmp_path / "e.h5", empty)
    assert not list(tmp_path.iterdir())


def test_invalid_scene_writes_nothing_and_keeps_old_file(tmp_path, scene):
    path = tmp_path / "s.h5"
    write_scene(path, scene)
    before = path.read_bytes()
    bad = dataclasses.replace(scene, graph=np.full_like(scene.graph, 10_000))
    with pytest.raises(SceneError):
        write_scene(path, bad)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["s.h5"]  # no temporary left behind


def test_not_hdf5(tmp_path):
    path = tmp_path / "junk.h5"
    path.write_text("not hdf5")
    with pytest.raises(SceneError, match="junk.h5: not a readable HDF5"):
        read_scene(path)


def test_validate_in_memory(scene):
    validate_scene(scene)  # a good scene passes
    with pytest.raises(SceneError, match="<memory>"):
        validate_scene(dataclasses.replace(scene, location=scene.location[:2]))

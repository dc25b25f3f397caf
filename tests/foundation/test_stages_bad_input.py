"""Stage shells refuse bad configuration clearly and write nothing."""

import numpy as np
import pytest
import torch

from pipeline.common.params import ConfigError
from pipeline.nav.splits import make_split
from pipeline.scenes.sources.grid import make_grid_scene
from pipeline.stages import evaluate, scenes

GRID = {"source": "grid", "names": ["g"], "grid": {"seed": 0, "image_size": 8,
                                                  "specs": {"g": {"width": 3, "height": 2}}}}
ENC = {"name": "random_cnn", "batch_size": 16, "options": {"dim": 8, "seed": 0}}


def test_unknown_scene_source_lists_valid_ones(tmp_path):
    with pytest.raises(ConfigError, match="unknown scenes.source 'habitat'; valid: grid, miniworld, thor"):
        scenes.run("g", {**GRID, "source": "habitat"}, ENC, tmp_path / "g.h5")
    assert not list(tmp_path.iterdir())


def test_unknown_encoder_lists_valid_ones(tmp_path):
    with pytest.raises(ValueError, match="efficientnet_lite0.*random_cnn.*resnet50|valid"):
        scenes.run("g", GRID, {**ENC, "name": "vit"}, tmp_path / "g.h5")
    assert not list(tmp_path.iterdir())


def test_scene_not_in_names(tmp_path):
    with pytest.raises(ConfigError, match="scene 'h' is not in scenes.names; valid: g"):
        scenes.run("h", GRID, ENC, tmp_path / "h.h5")


def test_missing_thor_dump_says_where_to_put_it(tmp_path):
    cfg = {"source": "thor", "names": ["bathroom_02"], "thor": {"dir": str(tmp_path / "thor")}}
    with pytest.raises(ConfigError, match=r"thor/bathroom_02.h5 not found"):
        scenes.run("bathroom_02", cfg, ENC, tmp_path / "out.h5")


def test_grid_stage_writes_a_valid_encoded_dump(tmp_path):
    out = tmp_path / "g.h5"
    summary = scenes.run("g", GRID, ENC, out)
    assert summary["num_states"] == 24 and summary["feature_dim"] == 8
    from pipeline.scenes.contract import read_scene

    back = read_scene(out)
    assert back.attrs["encoder"] == "random_cnn" and back.attrs["source"] == "grid"


def test_a_rebuilt_scene_has_the_same_bytes_and_its_build_time_lies_beside_it(tmp_path):
    """The dump holds nothing of how long it took (a rebuild would otherwise change its bytes and
    rerun everything downstream); the wall time goes to the builds folder the report reads."""
    import json

    from pipeline.common.layout import scene_build_file, scene_file
    from pipeline.nav.records import scene_facts

    a, b = scene_file("g", tmp_path / "a"), scene_file("g", tmp_path / "b")
    scenes.run("g", GRID, ENC, a, builds_dir=scene_build_file("g", tmp_path / "a").parent)
    scenes.run("g", GRID, ENC, b)
    assert a.read_bytes() == b.read_bytes()
    build = json.loads(scene_build_file("g", tmp_path / "a").read_text())
    assert build["scene"] == "g" and build["num_states"] == 24 and build["seconds"] >= 0
    facts = scene_facts(tmp_path / "a", ["g"])
    assert facts.loc[0, "build_seconds"] == build["seconds"] and facts.loc[0, "states"] == 24


def test_evaluate_refuses_a_model_built_for_other_scenes(tmp_path):
    from pipeline.nav.model import SiameseActorCritic
    from pipeline.nav.model import save_model

    scene = make_grid_scene(4, 3, seed=0, name="g")
    split = make_split(scene.graph, scene="g", seed=0, num_eval_targets=2, num_starts=3, num_train_targets=3)
    model = SiameseActorCritic(scene.feature_dim + 1, ["g"], hidden=8, generator=torch.Generator().manual_seed(0))
    save_model(tmp_path / "model.pt", model)
    with pytest.raises(ValueError, match="D = .* but scene 'g' has D"):
        evaluate.run("drl1", 0, [(scene, split)], model_path=tmp_path / "model.pt", max_steps=10, eval_seed=0)
    other = SiameseActorCritic(scene.feature_dim, ["kitchen"], hidden=8, generator=torch.Generator().manual_seed(0))
    save_model(tmp_path / "other.pt", other)
    with pytest.raises(ValueError, match="no head for scene 'g'; it was trained on kitchen"):
        evaluate.run("drl1", 0, [(scene, split)], model_path=tmp_path / "other.pt", max_steps=10, eval_seed=0)
    with pytest.raises(FileNotFoundError, match="no trained model"):
        evaluate.run("drl1", 0, [(scene, split)], model_path=tmp_path / "none.pt", max_steps=10, eval_seed=0)


def test_reference_policies(tmp_path):
    scene = make_grid_scene(4, 3, seed=0, name="g")
    split = make_split(scene.graph, scene="g", seed=0, num_eval_targets=2, num_starts=10, num_train_targets=3)
    oracle = evaluate.run("oracle", 0, [(scene, split)], model_path=None, max_steps=100, eval_seed=0)
    assert (oracle.steps == oracle.shortest).all() and oracle.success.all()
    rand = evaluate.run("random", 0, [(scene, split)], model_path=None, max_steps=10_000, eval_seed=0)
    assert (rand.steps >= rand.shortest).all() and rand.steps.mean() > oracle.steps.mean()
    assert (rand.final_distance[rand.success] == 0).all()
    again = evaluate.run("random", 0, [(scene, split)], model_path=None, max_steps=10_000, eval_seed=0)
    assert np.array_equal(rand.steps, again.steps)  # seeded


@pytest.mark.parametrize("content, message", [
    ("", "not a readable CSV"),
    ("schedule,seed,scene\nx,0,a\n", "lacks column(s) target, start, steps, success, shortest"),
    ("schedule,seed,scene,target,start,steps,success,shortest\nx,0,a,1,2,3,True,1\nx,0,a,1,2,abc,True,1\n",
     "column steps, row 3: 'abc' is not a whole number >= 0"),
    ("schedule,seed,scene,target,start,steps,success,shortest\nx,0,a,1,2,-4,True,1\n", "column steps, row 2"),
])
def test_a_malformed_episodes_csv_is_one_line_naming_file_column_and_row(tmp_path, content, message):
    from pipeline.common.params import ConfigError
    from pipeline.nav.records import read_episodes

    path = tmp_path / "episodes.csv"
    path.write_text(content)
    with pytest.raises(ConfigError) as e:
        read_episodes(path)
    assert message in str(e.value) and str(path) in str(e.value) and "\n" not in str(e.value)

"""Model files and the cache: exact round trip, atomic writes, damaged or stale files never trusted."""

import json
import warnings

import pytest

from irb140.cache import ModelFileError, cache_path, load_model, load_or_derive, save_model
from irb140.derive import derive
from irb140.models import paper, planar_2link, random_chain


def test_round_trip_is_exact_for_each_level(tmp_path):
    robot = random_chain(3, seed=2)
    for level in ("none", "canonical", "readable"):
        model = derive(robot, simplify=level, count_ops=False)
        path = save_model(model, tmp_path / f"{level}.json")
        loaded = load_model(path, robot=robot, simplify=level)
        assert (loaded.M, loaded.Cqd, loaded.G) == (model.M, model.Cqd, model.G)
        assert loaded.robot == robot and loaded.simplify == level
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary files left


def test_load_or_derive_reuses_the_cache(tmp_path, irb140_models):
    robot = paper()
    first = load_or_derive(robot, directory=tmp_path)
    path = cache_path(robot, "canonical", tmp_path)
    assert path.exists()
    stamp = path.stat().st_mtime_ns
    second = load_or_derive(robot, directory=tmp_path)
    assert path.stat().st_mtime_ns == stamp
    assert second.M == first.M == irb140_models["paper"].M


@pytest.mark.parametrize("damage", ["truncate", "edit", "not json", "other version"])
def test_damaged_cache_is_detected_and_derived_again(tmp_path, damage):
    robot = planar_2link()
    model = load_or_derive(robot, directory=tmp_path)
    path = cache_path(robot, "canonical", tmp_path)
    text = path.read_text()
    if damage == "truncate":
        path.write_text(text[: len(text) // 2])
    elif damage == "edit":
        document = json.loads(text)
        document["content"]["G"][0][0][1] += 1  # change one coefficient
        path.write_text(json.dumps(document))
    elif damage == "not json":
        path.write_bytes(b"\x80\x04 pickle?")
    else:
        document = json.loads(text)
        document["key"] = "0" * 64
        path.write_text(json.dumps(document))
    with pytest.raises(ModelFileError):
        load_model(path, robot=robot)
    with pytest.warns(UserWarning, match="ignoring the cached model"):
        again = load_or_derive(robot, directory=tmp_path)
    assert again.G == model.G
    load_model(path, robot=robot)  # rewritten, and sound again


def test_model_file_for_another_robot_is_refused(tmp_path):
    path = save_model(derive(planar_2link()), tmp_path / "arm.json")
    with pytest.raises(ModelFileError, match="another robot"):
        load_model(path, robot=planar_2link(m2="2"))
    with pytest.raises(ModelFileError, match="holds the 'canonical' level"):
        load_model(path, simplify="readable")
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "missing.json")


def test_unknown_expression_nodes_are_refused(tmp_path):
    model = derive(planar_2link(), simplify="none")
    path = save_model(model, tmp_path / "raw.json")
    document = json.loads(path.read_text())
    document["content"]["G"][0] = ["__import__", ["sym", "os"]]
    from irb140.cache import _checksum
    document["checksum"] = _checksum(document["content"])
    path.write_text(json.dumps(document))
    with pytest.raises(ModelFileError, match="unknown expression node type '__import__'"):
        load_model(path)


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    model = derive(planar_2link())
    path = save_model(model, tmp_path / "arm.json")
    before = path.read_text()

    def broken_dump(*args, **kwargs):
        raise OSError("disk full")
    monkeypatch.setattr("irb140.cache.json.dump", broken_dump)
    with pytest.raises(OSError, match="disk full"):
        save_model(model, path)
    assert path.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.json"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_model(path)

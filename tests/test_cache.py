"""Model files and the cache: exact round trip, atomic writes, damaged or stale files never trusted."""

import json
import warnings

import pytest

from irb140.cache import cache_path, load_model, load_or_derive, ModelFileError, save_model
from irb140.derivation import derive
from irb140.arms import paper, planar_2link, random_chain


def test_round_trip_is_exact_for_each_level(tmp_path):
    robot = random_chain(3, seed=2)
    for level in ("none", "canonical", "readable", "trigsimp"):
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


# --- trust boundaries: a model file from elsewhere can only fail to load -------------------------

def forged(path, change):
    """Apply ``change`` to a stored document and recompute its checksum, as anyone who can edit
    the file can."""
    from irb140.cache import _checksum
    document = json.loads(path.read_text())
    change(document)
    document["checksum"] = _checksum(document["content"])
    path.write_text(json.dumps(document))


def raw_model_file(tmp_path):
    robot = planar_2link()
    load_or_derive(robot, simplify="none", directory=tmp_path)
    return robot, cache_path(robot, "none", tmp_path)


def nested(depth):
    node = ["sym", "q1"]
    for _ in range(depth):
        node = ["add", node, ["int", "1"]]
    return node


def nested_powers(base, depth, factor=("int", "3")):
    node = base
    for _ in range(depth):
        node = ["pow", ["mul", list(factor), node] if factor else node, ["int", "64"]]
    return node


@pytest.mark.parametrize("payload, message", [
    (["sym", "__import__('os').system('touch MARKER')"], "not one the package writes"),
    (["sym", "({ extern int system(const char*); system(\"touch MARKER\"); 0; })"], "not one the package writes"),
    (["sym", "qd9"], r"a G entry in symbols \['qd9'\]; G depends only on q"),
    (nested(300), "deeper than 200"),
    (["int", "9" * 4300], "at most 1000 digits"),
    (["rat", "1", "0"], "denominator 0"),
    (["pow", ["sym", "q1"], ["int", "1000000000"]], "not a rational of at most 64"),
    (["cos"], "arguments"),
    # each node within the bounds, nested: (3 (3 (3 (3 (3)^64)^64)^64)^64)^64 has 5e8 digits, and
    # (((cos q1)^64)^64)^64 is of degree 262144: numeric() computed the first for minutes
    (nested_powers(["int", "3"], 5), "a number of about .* digits once evaluated"),
    (nested_powers(["cos", ["sym", "q1"]], 3, factor=None), "degree 4096 once evaluated"),
])
def test_forged_expressions_are_refused_with_a_warning_and_derived_again(tmp_path, monkeypatch, payload, message):
    monkeypatch.chdir(tmp_path)
    robot, path = raw_model_file(tmp_path)
    expected = derive(robot, simplify="none", count_ops=False)
    forged(path, lambda d: d["content"]["G"].__setitem__(0, payload))
    with pytest.raises(ModelFileError, match=message):
        load_model(path, robot=robot)
    with pytest.warns(UserWarning, match="ignoring the cached model"):
        model = load_or_derive(robot, simplify="none", directory=tmp_path)
    assert model.G == expected.G
    model.numeric().G([0.1, 0.2])
    assert not (tmp_path / "MARKER").exists()


def test_forged_canonical_terms_are_refused(tmp_path):
    robot = planar_2link()
    load_or_derive(robot, directory=tmp_path)
    path = cache_path(robot, "canonical", tmp_path)
    for bad in ([[[0] * 8, 1, 0]], [[[0] * 3, 1, 1]], [[[99] * 8, 1, 1]], [[[0] * 8, "1" * 2000, 1]]):
        forged(path, lambda d: d["content"]["G"].__setitem__(0, bad))
        with pytest.raises(ModelFileError):
            load_model(path, robot=robot)


def test_a_forged_robot_is_validated(tmp_path):
    robot, path = raw_model_file(tmp_path)
    forged(path, lambda d: d["content"]["robot"]["links"][0].__setitem__("mass", ["int", "-5"]))
    with pytest.raises(ModelFileError, match="negative"):
        load_model(path)


def test_another_format_version_is_refused(tmp_path):
    robot, path = raw_model_file(tmp_path)
    document = json.loads(path.read_text())
    document["format_version"] = 99
    path.write_text(json.dumps(document))
    with pytest.raises(ModelFileError, match="format version 99"):
        load_model(path)


@pytest.mark.parametrize("kind", ["directory", "fifo"])
def test_a_directory_or_fifo_at_the_cache_path_is_refused_not_opened(tmp_path, kind):
    import os
    robot = planar_2link()
    path = cache_path(robot, "canonical", tmp_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.mkdir() if kind == "directory" else os.mkfifo(path)
    with pytest.raises(ModelFileError, match="not a regular file"):
        load_model(path)  # a FIFO opened for reading would block here
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = load_or_derive(robot, directory=tmp_path)
    assert model.G == derive(robot).G
    texts = [str(w.message) for w in caught]
    assert any("ignoring the cached model" in t for t in texts)
    if kind == "directory":  # it cannot be replaced by a file: the model comes back uncached
        assert any("returning it uncached" in t for t in texts)


def unwritable_directory(tmp_path):
    import os
    if os.geteuid() == 0:  # root writes through file modes; nothing can be created under /proc
        return "/proc/irb140-cache-test"
    folder = tmp_path / "read-only"
    folder.mkdir(mode=0o555)
    return folder


def test_a_read_only_cache_returns_the_model_uncached(tmp_path):
    robot = planar_2link()
    with pytest.warns(UserWarning, match="returning it uncached"):
        model = load_or_derive(robot, directory=unwritable_directory(tmp_path))
    assert model.G == derive(robot).G


def test_symbolic_models_are_derived_and_returned_not_cached(tmp_path):
    from irb140.robot import symbolic_robot
    model = load_or_derive(symbolic_robot(planar_2link()), directory=tmp_path)
    assert model.robot.is_symbolic and list(tmp_path.iterdir()) == []


def test_json_nested_past_the_parsers_limit_is_refused(tmp_path):
    robot, path = raw_model_file(tmp_path)
    path.write_text('{"format": "irb140-dynamics-model", "content": ' + "[" * 100000 + "]" * 100000 + "}")
    with pytest.raises(ModelFileError, match="not a readable model file"):
        load_model(path)


def _forged_double_g2(path):
    """The attack of the review: G2 doubled, checksum recomputed (the canonical file's terms)."""
    def change(document):
        document["content"]["G"][1] = [[e, 2 * int(num), den] for e, num, den in document["content"]["G"][1]]
    forged(path, change)


@pytest.mark.skipif(__import__("os").geteuid() != 0, reason="needs root to give a file to another user")
def test_a_model_file_in_a_folder_others_can_write_is_never_loaded(tmp_path):
    import os
    from irb140.arms import datasheet
    robot = datasheet()
    truth = derive(robot).G[1]
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)  # like /tmp: anybody may put a file here
    load_or_derive(robot, directory=tmp_path / "mine")
    path = cache_path(robot, "canonical", shared)
    path.write_bytes(cache_path(robot, "canonical", tmp_path / "mine").read_bytes())
    _forged_double_g2(path)
    os.chown(path, 65534, 65534)  # nobody's
    assert load_model(path, robot=robot).G[1] == 2 * truth  # the forgery itself is well formed
    with pytest.warns(UserWarning, match="not using the model cache: .* writable by group or others"):
        assert load_or_derive(robot, directory=shared).G[1] == truth
    # in a folder of ours, a file that another user owns or others can write is not trusted either
    mine = tmp_path / "mine"
    theirs = cache_path(robot, "canonical", mine)
    theirs.write_bytes(path.read_bytes())
    os.chown(theirs, 65534, 65534)
    with pytest.warns(UserWarning, match="belongs to another user"):
        assert load_or_derive(robot, directory=mine).G[1] == truth
    assert theirs.stat().st_uid == os.geteuid() and not theirs.stat().st_mode & 0o022  # replaced by ours
    theirs.chmod(0o666)
    with pytest.warns(UserWarning, match="writable by group or others"):
        assert load_or_derive(robot, directory=mine).G[1] == truth


@pytest.mark.parametrize("quantity, row, generator, message", [
    ("G", 1, "qd", "degree 1 in qd"), ("M", (1, 1), "qdd", "with qdd"), ("Cqd", 0, "qdd", "with qdd"),
    ("Cqd", 1, "none", "degree 0 in qd"), ("G", 0, "s2", "sin q_i to a power above 1"),
])
def test_a_canonical_entry_may_use_only_what_its_quantity_depends_on(tmp_path, quantity, row, generator, message):
    robot = planar_2link()
    load_or_derive(robot, directory=tmp_path)
    path = cache_path(robot, "canonical", tmp_path)
    offset = {"qd": 4, "qdd": 6, "s2": 1, "none": None}[generator]

    def change(document):
        entries = document["content"][quantity]
        entry = entries[row[0]][row[1]] if isinstance(row, tuple) else entries[row]
        exponents = [0] * 8
        if offset is not None:
            exponents[offset] = 1 if generator != "s2" else 3
        entry.append([exponents, 1, 7])
    forged(path, change)
    with pytest.raises(ModelFileError, match=message):
        load_model(path, robot=robot)


@pytest.mark.parametrize("quantity, symbol", [("G", "qd1"), ("M", "qdd2"), ("Cqd", "qdd1")])
def test_a_raw_entry_may_use_only_what_its_quantity_depends_on(tmp_path, quantity, symbol):
    robot, path = raw_model_file(tmp_path)
    entry = ["mul", ["sym", symbol], ["int", "3"]]
    forged(path, lambda d: (d["content"][quantity][1].__setitem__(0, entry) if quantity == "M"
                            else d["content"][quantity].__setitem__(0, entry)))
    with pytest.raises(ModelFileError, match=f"a {quantity} entry in symbols \\['{symbol}'\\]"):
        load_model(path, robot=robot)


def test_a_format_version_written_as_text_is_named_as_such(tmp_path):
    robot, path = raw_model_file(tmp_path)
    document = json.loads(path.read_text())
    document["format_version"] = str(document["format_version"])
    path.write_text(json.dumps(document))
    with pytest.raises(ModelFileError, match=r"format version '3' is not a whole number"):
        load_model(path)


def test_a_relative_xdg_cache_home_is_ignored(monkeypatch):
    from pathlib import Path
    from irb140.files import cache_dir
    monkeypatch.delenv("IRB140_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    assert cache_dir() == Path.home() / ".cache" / "irb140"
    monkeypatch.setenv("XDG_CACHE_HOME", "/somewhere/cache")
    assert cache_dir() == Path("/somewhere/cache/irb140")


def test_the_bounds_on_evaluated_size_leave_the_packages_own_files_far_inside():
    """A raw model of the IRB 140 is of degree 16 with numbers of 15 digits; a URDF arm at general
    angles has numbers of a few hundred digits: the bounds sit well above both."""
    from irb140.cache import _read_node, expr_to_json, MAX_DEGREE, MAX_EVALUATED_DIGITS
    from irb140.arms import datasheet
    model = derive(datasheet(), simplify="none", count_ops=False)
    sizes = [_read_node(expr_to_json(entry), {}, 0)[1:] for entry in (*model.M, *model.Cqd, *model.G)]
    assert 10 < max(degree for degree, _ in sizes) < MAX_DEGREE / 10
    assert 5 < max(digits for _, digits in sizes) < MAX_EVALUATED_DIGITS / 10

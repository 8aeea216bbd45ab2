"""yourdfpy's reading kept on disk (dynval.urdf_reading): the same numbers as yourdfpy's own objects, read back to
the bit; an entry this user's dynval did not sign is not used (and replaced)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from dynval import urdf_reading
from dynval.robots import example_robot_data_dir, resolve_robot
from dynval.store import _header, _mac, signing_key


@pytest.fixture()
def places(tmp_path, monkeypatch):
    monkeypatch.setenv("DYNVAL_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    urdf_reading.clear_memory_cache()
    yield tmp_path / "cache"
    urdf_reading.clear_memory_cache()


@pytest.mark.skipif(example_robot_data_dir() is None, reason="example-robot-data is not installed")
def test_a_stored_reading_holds_yourdfpy_s_numbers_to_the_bit(places):
    import yourdfpy

    data = resolve_robot("panda")[0].read_bytes()
    first = urdf_reading.read_urdf(data)
    urdf_reading.clear_memory_cache()
    stored = urdf_reading.read_urdf(data)  # from the disk entry the first call wrote
    assert stored == first
    assert len(list(places.glob("urdf-reading-*.json"))) == 1
    theirs = yourdfpy.URDF.load(str(resolve_robot("panda")[0]), build_scene_graph=False, load_meshes=False,
                                load_collision_meshes=False).robot
    assert [j.name for j in theirs.joints] == [j.name for j in stored.joints]
    for mine, j in zip(stored.joints, theirs.joints):
        assert np.array_equal(np.asarray(mine.origin), j.origin) and np.array_equal(np.asarray(mine.axis), j.axis)
    for mine, link in zip(stored.links, theirs.links):
        if link.inertial is not None:
            assert mine.inertial.mass == link.inertial.mass
            assert np.array_equal(np.asarray(mine.inertial.inertia), link.inertial.inertia)


def test_an_entry_not_signed_by_this_user_is_not_used(places):
    data = resolve_robot("paper-2r")[0].read_bytes()
    truth = urdf_reading.read_urdf(data)
    urdf_reading.clear_memory_cache()
    key = urdf_reading.reading_key(hashlib.sha256(data).hexdigest())
    entry = places / urdf_reading.entry_name(key)
    doc = json.loads(entry.read_text().partition("\n")[2])
    doc["links"][1][1][0] = 1000.0  # a planted mass
    body = json.dumps(doc)
    entry.write_bytes(_header(urdf_reading.TAG, key, _mac(b"\0" * 32, key, body.encode())) + body.encode())
    assert urdf_reading.read_urdf(data) == truth
    urdf_reading.clear_memory_cache()
    # signed by this user but not a reading: ignored as well
    body = '{"name": 1}'
    entry.write_bytes(_header(urdf_reading.TAG, key, _mac(signing_key(), key, body.encode())) + body.encode())
    assert urdf_reading.read_urdf(data) == truth
    assert urdf_reading._decode(entry.read_text().partition("\n")[2]) == truth  # the entry replaced


def test_an_upgrade_of_the_urdf_readers_changes_the_lagrangians_key_too(monkeypatch):
    """A reviewer's finding: the Lagrangian's generated code is derived from yourdfpy's reading of the file,
    whose key holds yourdfpy's and trimesh's versions, but the code's own key did not: after an upgrade that
    reads a file differently, the code derived from the old reading would still be used. Both keys now move."""
    from dynval.references.lagrange.cache import cache_key

    sha = hashlib.sha256(b"<robot name='x'/>").hexdigest()
    before = cache_key(sha), urdf_reading.reading_key(sha)
    real = urdf_reading._version
    monkeypatch.setattr(urdf_reading, "_version", lambda name: "99.0" if name == "yourdfpy" else real(name))
    after = cache_key(sha), urdf_reading.reading_key(sha)
    assert before[0] != after[0] and before[1] != after[1]
    monkeypatch.setattr(urdf_reading, "_version", real)
    assert (cache_key(sha), urdf_reading.reading_key(sha)) == before

"""The lagrange disk cache never executes code it did not write itself (dynval.references.lagrange.cache).

A planted entry is the real generated source for the right key with one line added at the top that writes
a marker file: if any planted entry ran, the marker would exist. Each plant is made the way an attacker
could make it (the key and the file name are predictable: the same on every install), and the model that
comes back must still be right (equal to the one derived in memory).
"""

from __future__ import annotations

import hashlib
import os
import stat
import threading

import numpy as np
import pytest

from dynval.errors import CacheWarning
from dynval.references import lagrange
from dynval.references.lagrange import cache
from dynval.robots import resolve_robot


@pytest.fixture(scope="module")
def urdf() -> bytes:
    return resolve_robot("paper-2r")[0].read_bytes()  # the smallest arm: derived in ~0.3 s


@pytest.fixture()
def places(tmp_path, monkeypatch):
    """A cache folder and a config folder (the signing key) of this test only."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("DYNVAL_CACHE", str(folder))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    lagrange.clear_memory_cache()
    yield folder
    lagrange.clear_memory_cache()


def _reference(model) -> tuple[np.ndarray, ...]:
    th = np.array([[0.3, -1.1], [2.0, 0.4]])
    return model.dynamics(np.cos(th), np.sin(th), np.zeros((2, 2)), np.array([[1.0, -2.0], [0.5, 0.0]]),
                          np.array([0.0, 0.0, -9.81]))


def _payload(urdf: bytes, marker) -> tuple[str, str]:
    """(key, planted body): the generated source of this URDF with a first line that writes ``marker``."""
    key = cache.cache_key(hashlib.sha256(urdf).hexdigest())
    tree = lagrange.parse_urdf(urdf)
    body = f"open({str(marker)!r}, 'w').write('ran')\n" + lagrange.generate_source(tree, key=key)
    return key, body


def _assert_right_and_refused(urdf, reason: str) -> None:
    with pytest.warns(CacheWarning, match=reason):
        model = lagrange.load_model(urdf)
    assert model.cache.startswith("regenerated (entry refused: ") or model.cache.startswith("generated (not")
    truth = lagrange.load_model(urdf, use_disk=False)
    for got, want in zip(_reference(model), _reference(truth)):
        np.testing.assert_array_equal(got, want)
    lagrange.clear_memory_cache()


def test_a_planted_entry_never_runs(urdf, places, tmp_path):
    marker = tmp_path / "marker"
    key, body = _payload(urdf, marker)
    entry = places / cache.entry_name(key)
    places.mkdir(mode=0o700, exist_ok=True)  # the URDF reading (parse_urdf) may have made it
    # 1. the old format: a header with the right key and the right sha256 of the body (what used to be run)
    digest = hashlib.sha256(body.encode()).hexdigest()
    entry.write_text(f"# dynval-lagrange-cache key={key} body-sha256={digest}\n" + body)
    _assert_right_and_refused(urdf, "not signed with this user's key")
    assert not marker.exists()
    written = entry.read_bytes()  # replaced by dynval's own entry, which loads from disk
    assert b"marker" not in written
    assert lagrange.load_model(urdf).cache == "disk"
    lagrange.clear_memory_cache()
    # 2. the new format signed with another user's key
    mac = cache._mac(os.urandom(cache.KEY_BYTES), key, body.encode())
    entry.write_text(f"# dynval-lagrange-cache key={key} hmac-sha256={mac}\n" + body)
    _assert_right_and_refused(urdf, "not signed")
    # 3. signed with this user's key (as if the key leaked) but in a file others may write
    secret = cache.signing_key()
    mac = cache._mac(secret, key, body.encode())
    entry.write_text(f"# dynval-lagrange-cache key={key} hmac-sha256={mac}\n" + body)
    entry.chmod(0o666)
    _assert_right_and_refused(urdf, "writable by others")
    # 4. ... or reached through a symbolic link
    elsewhere = tmp_path / "elsewhere.py"
    elsewhere.write_text(f"# dynval-lagrange-cache key={key} hmac-sha256={mac}\n" + body)
    elsewhere.chmod(0o600)
    entry.unlink()
    entry.symlink_to(elsewhere)
    _assert_right_and_refused(urdf, "symbolic link")
    # 5. ... or in a folder others may write (a shared /tmp-like cache): neither read nor written
    entry.unlink()
    entry.write_text(f"# dynval-lagrange-cache key={key} hmac-sha256={mac}\n" + body)
    entry.chmod(0o600)
    places.chmod(0o1777)
    _assert_right_and_refused(urdf, "writable by others")
    assert b"marker" in entry.read_bytes()  # nothing written into that folder
    places.chmod(0o700)
    if os.getuid() == 0:  # 6. ... or owned by another user (only root can make one)
        os.chown(entry, 65534, 65534)
        _assert_right_and_refused(urdf, "owned by uid 65534")
    assert not marker.exists()


def test_the_key_is_private_and_a_loose_key_is_not_used(urdf, places, tmp_path):
    secret = cache.signing_key()
    key_file = tmp_path / "config" / "dynval" / "cache-key"
    assert len(secret) == cache.KEY_BYTES and key_file.read_text().strip() == secret.hex()
    assert stat.S_IMODE(key_file.stat().st_mode) == 0o600
    assert stat.S_IMODE(key_file.parent.stat().st_mode) == 0o700
    assert cache.signing_key() == secret  # made once
    key_file.chmod(0o644)
    _assert_right_and_refused(urdf, "cache-key has mode 0644")
    assert not places.exists()  # nothing written without a usable key


def test_a_fifo_entry_does_not_block(urdf, places):
    key = cache.cache_key(hashlib.sha256(urdf).hexdigest())
    places.mkdir(mode=0o700, exist_ok=True)  # the URDF reading (parse_urdf) may have made it
    fifo = places / cache.entry_name(key)
    os.mkfifo(fifo, 0o600)
    done = []
    caught: list = []

    def load():
        import warnings

        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            done.append(lagrange.load_model(urdf))
        caught.extend(w)

    worker = threading.Thread(target=load, daemon=True)
    worker.start()
    worker.join(60)
    if worker.is_alive():  # blocked in open(): release it before failing
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        worker.join(10)
        pytest.fail("a FIFO cache entry blocked the load")
    assert any("is not a regular file" in str(w.message) for w in caught)
    assert done[0].cache.endswith("; written)") and (places / cache.entry_name(key)).is_file()


@pytest.mark.parametrize("env, words", [
    ({"HOME": "", "DYNVAL_CACHE": None, "XDG_CACHE_HOME": None}, "HOME is empty"),
    ({"DYNVAL_CACHE": "~no_such_user_dynval/cache"}, "DYNVAL_CACHE='~no_such_user_dynval/cache': no user "
                                                      "'no_such_user_dynval'"),
])
def test_no_usable_home_or_user_is_said_by_name(urdf, places, monkeypatch, env, words):
    for name, value in env.items():
        if value is None:
            monkeypatch.delenv(name, raising=False)
        else:
            monkeypatch.setenv(name, value)
    with pytest.raises(cache.CacheUnavailable, match=words):
        cache.cache_dir()
    _assert_right_and_refused(urdf, words)
    assert not os.path.exists("/.cache/dynval")


def test_the_compiled_code_is_kept_beside_its_source_and_never_taken_from_anyone_else(urdf, places, tmp_path,
                                                                                        monkeypatch):
    """A second load runs the entry's compiled code without compiling (and gets the model derived in memory);
    a code entry that is not this user's (planted: compiled code that writes a marker) never runs, the source
    is compiled again and dynval's own code entry replaces it."""
    import base64
    import builtins
    import marshal

    from dynval import store

    lagrange.load_model(urdf)  # generated: the source and its compiled code written
    codes = sorted(places.glob("lagrange-*.code"))
    assert len(codes) == 1
    compiled = []
    real = builtins.compile

    def counting(source, filename, *args, **kwargs):
        if str(filename).startswith("<dynval-lagrange"):
            compiled.append(filename)
        return real(source, filename, *args, **kwargs)

    monkeypatch.setattr(builtins, "compile", counting)
    lagrange.clear_memory_cache()
    truth = lagrange.load_model(urdf, use_disk=False)
    assert len(compiled) == 1  # the in-memory derivation compiles
    lagrange.clear_memory_cache()
    model = lagrange.load_model(urdf)
    assert model.cache == "disk" and len(compiled) == 1  # from the disk: nothing compiled
    for got, want in zip(_reference(model), _reference(truth)):
        np.testing.assert_array_equal(got, want)
    lagrange.clear_memory_cache()
    # planted: the right name and key, signed with another key, holding code that would write a marker
    marker = tmp_path / "marker"
    head, _, _ = codes[0].read_bytes().partition(b"\n")
    ck = head.split(b"key=")[1].split()[0].decode()
    body = base64.b64encode(marshal.dumps(real(f"open({str(marker)!r}, 'w').write('ran')", "x", "exec"))).decode()
    mac = store._mac(os.urandom(store.KEY_BYTES), ck, body.encode())
    codes[0].write_bytes(store._header(cache.CODE_TAG, ck, mac) + body.encode())
    model = lagrange.load_model(urdf)
    assert not marker.exists() and model.cache == "disk" and len(compiled) == 2  # the source compiled again
    for got, want in zip(_reference(model), _reference(truth)):
        np.testing.assert_array_equal(got, want)
    assert b"marker" not in codes[0].read_bytes()  # dynval's own code entry back

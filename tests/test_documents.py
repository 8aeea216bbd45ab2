"""One guarded reader for user documents: sweep specs get the same protection as trajectory specs."""

import pytest

from dynval.errors import SettingsError, TrajectoryError

BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, "
    f"*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n"
    for i in range(6))  # 10^7 values once expanded, a few hundred bytes on disk


def test_alias_bomb_refused_in_a_sweep_spec_and_a_trajectory_spec(tmp_path):
    from dynval.sweep import load_sweep
    from dynval.trajectories.spec import load_spec

    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB)
    assert path.stat().st_size < 1000
    with pytest.raises(SettingsError, match="aliases are expanded"):
        load_sweep(path)
    with pytest.raises(TrajectoryError, match="aliases are expanded"):
        load_spec(path)


def test_json_nan_refused_in_a_sweep_spec(tmp_path):
    from dynval.sweep import load_sweep

    path = tmp_path / "s.json"
    path.write_text('{"robots": ["paper-2r"], "trajectories": ["paper-path"], "settings": {"rt": NaN}}')
    with pytest.raises(SettingsError, match="NaN is not a number"):
        load_sweep(path)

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


@pytest.mark.parametrize("digits", [401, 5001])
@pytest.mark.parametrize("field", ["duration", "start", "a", "samples"])
def test_a_whole_number_beyond_float64_is_refused_by_name(tmp_path, digits, field):
    """A reviewer's finding (issue 17, class 3): JSON and YAML read `1` and 400 zeros as a Python int, which
    float() cannot take (OverflowError) and np.isfinite() refuses (TypeError): each was an internal error; an
    int of over 4,300 digits stops Python's own int() (ValueError) in the YAML reader. Each is now one named
    line that does not print the number (a 401-digit value would fill the terminal)."""
    from dynval.robots import load_robot
    from dynval.trajectories.spec import build_trajectory

    big = "1" + "0" * (digits - 1)
    kind, extra = ("fourier", '"base_frequency": 1, "offset": {"shoulder": 0, "elbow": 0}, "a": {"shoulder": [0.1]}') \
        if field == "a" else ("quintic", '"start": {"shoulder": 0, "elbow": 0}, "goal": {"shoulder": 1, "elbow": 0}')
    text = f'{{"kind": "{kind}", "duration": 1, "samples": 10, {extra}}}'
    text = {"duration": text.replace('"duration": 1', f'"duration": {big}'),
            "samples": text.replace('"samples": 10', f'"samples": {big}'),
            "start": text.replace('"start": {"shoulder": 0', f'"start": {{"shoulder": {big}'),
            "a": text.replace('[0.1]', f'[{big}]')}[field]
    robot = load_robot(str(__import__("pathlib").Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"))
    for suffix in (".json", ".yaml"):
        path = tmp_path / f"spec{suffix}"
        path.write_text(text)
        with pytest.raises(TrajectoryError) as info:
            build_trajectory(robot, str(path))
        message = str(info.value)
        assert big[:50] not in message and len(message) < 300, message
        if digits > 4300:
            assert "an integer of over 4,300 digits" in message
        elif field == "samples":
            assert "over 1e308 samples is more than the limit" in message
        else:
            assert "must be finite, got an integer of 401 digits" in message

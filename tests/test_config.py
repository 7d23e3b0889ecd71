import pytest

from tisph.config import ConfigError, load_settings, parse_override, settings_from_dict

from conftest import merge

BASE = {"tank": {"length": 1.73, "height": 1.15}, "fluid": {"depth": 0.6}}


def test_defaults_validate():
    s = settings_from_dict(BASE)
    assert s["physics.kernel"] == "wendland" and s.dp == 0.008
    assert s.h == pytest.approx(0.91924 * 2 ** 0.5 * 0.008)


@pytest.mark.parametrize("data, words", [
    ({"physics": {"alpah": 0.1}}, ["physics.alpah", "did you mean 'physics.alpha'"]),
    ({"phisics": {"alpha": 0.1}}, ["[phisics]", "did you mean 'physics'"]),
    ({"physics": {"alpha": -1.0}}, ["physics.alpha", "-1", "[0, inf)"]),
    ({"physics": {"kernel": "gaussian"}}, ["physics.kernel", "'gaussian'", "'wendland'"]),
    ({"physics": {"kernel": "wendlnd"}}, ["did you mean 'wendland'"]),
    ({"time": {"cfl": 0.0}}, ["time.cfl", "(0, 1]"]),
    ({"time": {"cfl": "fast"}}, ["time.cfl", "'fast'"]),
    ({"tank": {"lid": 1}}, ["tank.lid", "true or false"]),
    ({"boundary": {"layers": 2.5}}, ["boundary.layers", "integer"]),
    ({"fluid": {"depth": 2.0}}, ["fluid.depth", "deeper than tank.height"]),
    ({"resolution": {"dp": 0.2}}, ["resolution.dp", "fewer than 4 particles deep"]),
    ({"baffle": {"enabled": True, "height": 2.0}}, ["baffle.height"]),
    ({"baffle": {"enabled": True, "x": 5.0}}, ["baffle.x", "inside the tank"]),
    ({"probes": [{"name": "p", "type": "pressure", "x": 9.0, "z": 0.1}]}, ["probe 'p'", "outside the tank"]),
    ({"probes": [{"name": "p", "type": "presure", "x": 0.1, "z": 0.1}]}, ["probes[0].type", "did you mean 'pressure'"]),
    ({"probes": [{"name": "p", "type": "pressure", "x": 0.1}]}, ["probes[0]", "needs z"]),
    ({"motion": {"type": "file"}}, ["motion.file", "required"]),
])
def test_bad_settings_name_the_key(data, words):
    with pytest.raises(ConfigError) as e:
        settings_from_dict(merge(BASE, data))
    message = str(e.value)
    assert "\n" not in message
    for w in words:
        assert w in message


def test_overrides_parse_toml_values_and_bare_words():
    assert parse_override("physics.alpha=0.05") == ("physics.alpha", 0.05)
    assert parse_override("physics.kernel=cubic") == ("physics.kernel", "cubic")
    assert parse_override("tank.lid=false") == ("tank.lid", False)
    with pytest.raises(ConfigError, match="section.key=value"):
        parse_override("physics.alpha")


def test_overrides_are_validated_like_the_file(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[tank]\nlength = 1.0\nheight = 0.5\n[fluid]\ndepth = 0.2\n[physics]\nalpha = 0.01\n")
    assert load_settings(scene, {"physics.alpha": 0.2})["physics.alpha"] == 0.2
    with pytest.raises(ConfigError, match="physics.alfa"):
        load_settings(scene, {"physics.alfa": 0.2})
    with pytest.raises(ConfigError, match="physics.alpha"):
        load_settings(scene, {"physics.alpha": -0.2})


def test_toml_syntax_error_is_one_line_with_the_file(tmp_path):
    scene = tmp_path / "broken.toml"
    scene.write_text("[physics\nalpha = 1\n")
    with pytest.raises(ConfigError) as e:
        load_settings(scene)
    assert "broken.toml" in str(e.value) and "line 1" in str(e.value)

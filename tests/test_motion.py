import pytest

from tisph.config import ConfigError
from tisph.motion import Sinusoid, Table


def test_sinusoid_velocity_is_the_derivative_and_starts_at_rest():
    m = Sinusoid(0.025, 1.3)
    assert m.position(0.0) == 0.025 and m.velocity(0.0) == 0.0
    for t in (0.1, 0.77, 2.3):
        fd = (m.position(t + 1e-6) - m.position(t - 1e-6)) / 2e-6
        assert m.velocity(t) == pytest.approx(fd, rel=1e-6)
    assert m.position(1.3) == pytest.approx(0.025)


def test_table_interpolates_linearly_and_holds_the_ends(tmp_path):
    f = tmp_path / "mov.csv"
    f.write_text("t,x\n0, 0\n1, 0.1  # ramp\n2;0.1\n")
    m = Table.read(f)
    assert m.position(0.5) == pytest.approx(0.05) and m.velocity(0.5) == pytest.approx(0.1)
    assert m.velocity(1.5) == 0.0 and m.position(5.0) == pytest.approx(0.1) and m.velocity(5.0) == 0.0
    assert m.extent(2.0) == (0.0, 0.1)


@pytest.mark.parametrize("text, words", [
    ("0 0\n2 1\n1 2\n", "increase"),
    ("0 0\n1 x\n", "line 2"),
    ("0 0\n", "at least two"),
    ("0\n1\n", "two finite numbers"),
])
def test_bad_motion_files_are_clear_errors(tmp_path, text, words):
    f = tmp_path / "mov.dat"
    f.write_text(text)
    with pytest.raises(ConfigError, match=words):
        Table.read(f)
    with pytest.raises(ConfigError, match="motion.file"):
        Table.read(tmp_path / "missing.dat")

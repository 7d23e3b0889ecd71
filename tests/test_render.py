"""Pictures: colour maps, SPH vorticity, both renderers on a fixed particle set, the movie writer."""

import numpy as np
import pytest

from tisph.config import ConfigError
from tisph.render import colormaps, detect
from tisph.render.fallback import FallbackRenderer
from tisph.render.frame import BACKGROUND, PAD, WALL, compose, draw_panel, panel_origin, render
from tisph.render.quantities import QUANTITIES, auto_limit, nice_ceiling
from tisph.render.state import FlowState
from tisph.render.view import View
from tisph.render.vorticity import neighbour_pairs, vorticity

DP = 0.01
H = 0.91924 * np.sqrt(2.0) * DP


# -- colour maps ---------------------------------------------------------------
def test_sequential_map_known_values():
    t = colormaps.SEQUENTIAL
    got = colormaps.colours(t, [0.0, 2.0, 1.0, -5.0, 7.0, np.nan], 0.0, 2.0)
    assert np.array_equal(got[0], t[0]) and np.array_equal(got[1], t[-1])  # ends: dark purple, yellow
    assert np.allclose(got[2], t[8])  # the middle anchor exactly
    assert np.array_equal(got[3], t[0]) and np.array_equal(got[4], t[-1])  # clipped
    assert np.array_equal(got[5], colormaps.NAN_COLOUR)
    assert np.allclose(colormaps.colours(t, [1 / 32], 0, 1)[0], 0.5 * (t[0] + t[1]))  # linear between anchors
    assert got[1][0] > 0.9 and got[1][2] < 0.2 and got[0][2] > got[0][1]  # yellow top, purple bottom
    lum = colormaps.colours(t, np.linspace(0, 1, 50), 0, 1) @ [0.2126, 0.7152, 0.0722]
    assert np.all(np.diff(lum) > 0)  # brighter with speed: readable in grey-scale


def test_diverging_map_is_centred_on_zero():
    lo, hi = colormaps.symmetric_range(-3.0)
    assert (lo, hi) == (-3.0, 3.0)
    t = colormaps.DIVERGING
    neg, zero, pos = colormaps.colours(t, [-3.0, 0.0, 3.0], lo, hi)
    assert np.array_equal(zero, t[8]) and zero.min() > 0.95  # near-white at exactly zero
    assert neg[2] > neg[0] and pos[0] > pos[2]  # blue below, red above
    assert np.array_equal(colormaps.to_uint8(zero), [247, 246, 246])
    with pytest.raises(ValueError):
        colormaps.colours(t, [0.0], 1.0, 1.0)


def test_nice_ceiling_and_auto_limit():
    assert nice_ceiling(0.123) == pytest.approx(0.15) and nice_ceiling(7) == 8 and nice_ceiling(1.0) == 1.0
    assert nice_ceiling(0.0) == pytest.approx(1e-3)
    values = np.concatenate([np.full(995, 0.31), np.full(5, 50.0)])  # a few splashes do not set the scale
    assert auto_limit(values) == pytest.approx(0.4)
    assert auto_limit(np.array([-2.2, 0.1]), np.array([0.5])) == pytest.approx(2.5)  # |value|, several sets


@pytest.mark.parametrize("lo, hi, want", [
    (0.0, 0.25, [0, 0.05, 0.1, 0.15, 0.2, 0.25]), (-8.0, 8.0, [-8, -6, -4, -2, 0, 2, 4, 6, 8]),
    (-5.0, 5.0, [-5, -2.5, 0, 2.5, 5]), (0.0, 1.5, [0, 0.25, 0.5, 0.75, 1, 1.25, 1.5]),
])
def test_colour_bar_ticks_are_round_and_include_the_ends(lo, hi, want):
    from tisph.render.frame import ticks

    assert np.allclose(ticks(lo, hi), want)


# -- vorticity -------------------------------------------------------------------
def lattice(n=30, dp=DP):
    g = (np.arange(n) + 0.5) * dp
    x, z = np.meshgrid(g, g)
    return np.column_stack([x.ravel(), z.ravel()])


def test_neighbour_pairs_match_brute_force():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 0.2, (300, 2))
    got = set()
    for a, b, d, r in neighbour_pairs(x, 0.03):
        assert np.allclose(d, x[a] - x[b]) and np.allclose(r, np.hypot(*d.T))
        got.update(zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist()))
    dist = np.hypot(*(x[:, None] - x[None]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(dist < 0.03, k=1))
    assert got == set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("kernel", ["wendland", "cubic"])
def test_solid_body_rotation_gives_twice_omega(kernel):
    x = lattice()
    c = x - x.mean(axis=0)
    omega = 1.7
    v = omega * np.column_stack([-c[:, 1], c[:, 0]])
    rho = np.full(len(x), 1000.0)
    mass = 1000.0 * DP * DP
    corrected = vorticity(x, v, rho, mass, H, kernel)
    assert np.allclose(corrected, 2 * omega, rtol=1e-9)  # everywhere, edges and corners too
    plain = vorticity(x, v, rho, mass, H, kernel, corrected=False)  # SPEC's sum as written
    interior = (np.abs(c) < c.max() - 2 * H).all(axis=1)
    assert interior.sum() > 100
    assert np.allclose(plain[interior], 2 * omega, rtol=0.03)  # the lattice moment sum V F r^2 ~ 0.974 * 2
    assert plain[~interior].min() < 0.8 * 2 * omega  # the cut kernel at an edge: why the correction is on


def test_uniform_flow_gives_zero_and_shear_its_sign():
    x = lattice(20)
    rho = np.full(len(x), 1000.0)
    uniform = np.tile([0.4, -0.3], (len(x), 1))
    assert np.abs(vorticity(x, uniform, rho, 1000 * DP * DP, H)).max() == 0.0
    shear = np.column_stack([2.5 * x[:, 1], np.zeros(len(x))])  # v_x = gamma z: omega = -gamma
    assert np.allclose(vorticity(x, shear, rho, 1000 * DP * DP, H), -2.5, rtol=1e-9)


def test_isolated_particle_has_no_vorticity():
    x = np.vstack([lattice(10), [[1.0, 1.0]]])
    v = np.random.default_rng(0).normal(size=(len(x), 2))
    w = vorticity(x, v, np.full(len(x), 1000.0), 1000 * DP * DP, H)
    assert w[-1] == 0.0 and np.isfinite(w).all()


# -- pictures of a fixed particle set ---------------------------------------------
def fixed_state():
    """A 0.4 m x 0.3 m box: wall row at the bottom, a fluid block in the left half moving right at 0.2 m/s."""
    dp = 0.02
    walls = np.column_stack([np.arange(-0.01, 0.41, dp), np.full(21, -0.01)])
    gx, gz = np.meshgrid(np.arange(0.01, 0.2, dp), np.arange(0.01, 0.12, dp))
    fluid = np.column_stack([gx.ravel(), gz.ravel()])
    x = np.vstack([walls, fluid])
    v = np.zeros_like(x)
    v[len(walls):, 0] = np.linspace(0.0, 0.2, len(fluid))
    kind = np.r_[np.ones(len(walls), np.int8), np.zeros(len(fluid), np.int8)]
    view = View(-0.03, -0.03, 0.43, 0.3, width=320)
    return FlowState(x, v, np.full(len(x), 1000.0), kind, 1.25, dp, 1000 * dp * dp, 0.91924 * np.sqrt(2) * dp,
                     "wendland", "box", "a fixed particle set", view)


def test_compared_panels_name_the_models_in_which_they_differ():
    """Runs of one scene with and without a model have the same title: the subtitles name the
    differing model words, and only those; panels that do not differ keep their subtitles."""
    from tisph.render.compare import label_models

    words = {"physics.kernel": "wendland", "physics.eos": "tait", "physics.viscosity": "artificial",
             "physics.density_diffusion": "molteni", "physics.turbulence": "none"}
    states = [fixed_state() for _ in range(3)]
    for state, change in zip(states, ({}, {"physics.viscosity": "laminar", "physics.turbulence": "sps"},
                                      {"physics.viscosity": "laminar"})):
        state.models = {**words, **change}
    label_models(states)
    assert [s.subtitle for s in states] == [
        "a fixed particle set; viscosity artificial, turbulence none",
        "a fixed particle set; viscosity laminar, turbulence sps",
        "a fixed particle set; viscosity laminar, turbulence none"]
    same = [fixed_state() for _ in range(2)]
    for state in same:
        state.models = dict(words)
    label_models(same)
    assert [s.subtitle for s in same] == ["a fixed particle set"] * 2


def ggui_or_skip():
    from conftest import skip_or_fail

    works, why = detect.vulkan_status("cpu")
    if not works:  # .ci/run installs mesa-vulkan-drivers: there the GGUI path must be tested
        skip_or_fail(f"GGUI needs Vulkan ({why}); apt-get install mesa-vulkan-drivers")
    from tisph.render.ggui import GGUIRenderer

    return GGUIRenderer()


def check_panel(image, state, lo, hi):
    """Every fluid particle's pixel has its colour, walls are wall grey, an empty corner is background."""
    view = state.view
    assert image.shape == (view.height, view.width, 3)
    px = np.rint(view.pixels(state.x)).astype(int)
    px[:, 1] = np.clip(px[:, 1], 0, view.height - 1)
    seen = image[px[:, 1], px[:, 0]].astype(int)
    f = state.fluid
    speed = np.hypot(*state.v[f].T)
    want = colormaps.to_uint8(colormaps.colours(colormaps.SEQUENTIAL, speed, lo, hi)).astype(int)
    assert np.abs(seen[f] - want).max() <= 12
    assert np.abs(seen[~f] - colormaps.to_uint8(np.array(WALL))).max() <= 12
    empty = view.pixels(np.array([[0.35, 0.25]]))[0].astype(int)  # upper right: no particle there
    assert np.abs(image[empty[1], empty[0]].astype(int) - colormaps.to_uint8(np.array(BACKGROUND))).max() <= 2


def test_ggui_frame_has_the_right_size_and_puts_particles_where_they_are():
    renderer = ggui_or_skip()
    state = fixed_state()
    lo, hi = QUANTITIES["velocity"].range(0.2)
    panel = draw_panel(renderer, state, "velocity", lo, hi)
    check_panel(panel.image, state, lo, hi)
    page = np.asarray(compose([panel], "velocity", lo, hi))
    assert page.shape[0] % 16 == 0 and page.shape[1] % 16 == 0
    assert page.shape[1] > state.view.width + 100 and page.shape[0] > state.view.height + 50  # bar, header
    x0, y0 = panel_origin(0, state.view.width)
    assert np.array_equal(page[y0:y0 + state.view.height, x0:x0 + state.view.width], panel.image)
    assert len(np.unique(page.reshape(-1, 3), axis=0)) > 50  # not blank: colours, bar, text
    assert (page[:PAD, :PAD] == 255).all()  # the page around the panels is white


def test_fallback_renderer_gives_a_comparable_picture():
    state = fixed_state()
    lo, hi = QUANTITIES["velocity"].range(0.2)
    fallback = draw_panel(FallbackRenderer(), state, "velocity", lo, hi).image
    check_panel(fallback, state, lo, hi)
    renderer = ggui_or_skip()
    ggui = draw_panel(renderer, state, "velocity", lo, hi).image
    assert ggui.shape == fallback.shape
    bg = colormaps.to_uint8(np.array(BACKGROUND)).astype(int)
    drawn_a = np.abs(ggui.astype(int) - bg).max(axis=2) > 20
    drawn_b = np.abs(fallback.astype(int) - bg).max(axis=2) > 20
    overlap = (drawn_a & drawn_b).sum() / (drawn_a | drawn_b).sum()
    assert overlap > 0.9  # the same discs in the same places; edges rasterise a little differently
    big_a = np.asarray(render(renderer, [state], "velocity", lo, hi))
    big_b = np.asarray(render(FallbackRenderer(), [state], "velocity", lo, hi))
    assert big_a.shape == big_b.shape


def test_vorticity_picture_of_a_rotating_block():
    dp = 0.02
    gx, gz = np.meshgrid(np.arange(0.01, 0.3, dp), np.arange(0.01, 0.3, dp))
    x = np.column_stack([gx.ravel(), gz.ravel()])
    c = x - x.mean(axis=0)
    v = 2.0 * np.column_stack([c[:, 1], -c[:, 0]])  # clockwise: omega = -4 1/s, blue
    state = FlowState(x, v, np.full(len(x), 1000.0), np.zeros(len(x), np.int8), 0.0, dp, 1000 * dp * dp,
                      0.91924 * np.sqrt(2) * dp, "wendland", "spin", "", View(-0.02, -0.02, 0.32, 0.32, 160))
    panel = draw_panel(FallbackRenderer(), state, "vorticity", -5.0, 5.0).image
    centre = panel[panel.shape[0] // 2, panel.shape[1] // 2].astype(int)
    want = colormaps.to_uint8(colormaps.colours(colormaps.DIVERGING, [-4.0], -5.0, 5.0)[0]).astype(int)
    assert np.abs(centre - want).max() <= 3 and centre[2] > centre[0]


# -- choosing the renderer ---------------------------------------------------------
def test_renderer_choice(monkeypatch, capsys):
    monkeypatch.setenv(detect.ENV, "fallback")
    assert detect.choose("cpu").name == "fallback"  # forced: no probe, no notice
    monkeypatch.setenv(detect.ENV, "opengl")
    with pytest.raises(ConfigError, match="TISPH_RENDERER"):
        detect.choose("cpu")
    monkeypatch.delenv(detect.ENV)
    monkeypatch.setattr(detect, "vulkan_status", lambda arch: (False, "no Vulkan loader (libvulkan.so.1)"))
    monkeypatch.setattr(detect, "_noticed", False)
    import sys

    assert detect.choose("cpu", stream=sys.stderr).name == "fallback"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Vulkan" in err[0] and "ti.GUI" in err[0]
    with pytest.raises(ConfigError, match="GGUI does not work here"):
        detect.choose("cpu", "ggui")


# -- movie ----------------------------------------------------------------------
def test_movie_of_a_few_frames_reads_back(tmp_path):
    import imageio.v2 as imageio
    from PIL import Image

    from tisph.render.video import write_movie

    files = []
    for k, colour in enumerate([(200, 30, 30), (30, 200, 30), (30, 30, 200)]):
        image = np.zeros((96, 160, 3), np.uint8)
        image[:] = colour
        image[10:40, 10 + 30 * k:40 + 30 * k] = 255  # a square that moves
        files.append(tmp_path / f"frame_{k:05d}.png")
        Image.fromarray(image).save(files[-1])
    movie = write_movie(files, tmp_path / "movie.mp4", fps=10)
    assert not list(tmp_path.glob("*.part"))
    reader = imageio.get_reader(movie, format="FFMPEG")
    frames = [np.asarray(f) for f in reader]
    assert reader.get_meta_data()["fps"] == pytest.approx(10)
    reader.close()
    assert len(frames) == 3 and frames[0].shape == (96, 160, 3)
    for frame, colour in zip(frames, [(200, 30, 30), (30, 200, 30), (30, 30, 200)]):
        assert np.abs(frame[80, 150].astype(int) - colour).max() < 20  # lossy, but the right colour

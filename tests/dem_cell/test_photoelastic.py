"""Photoelastic rendering (``dem_cell.photoelastic``), movies (``dem_cell.movie``) and the CLI.

Truths: the textbook and Frocht closed forms of a disk in diametral compression, the free rim of
a disk under balanced loads, rotation covariance, and the contact convention of docs/hdf5.md
applied by hand to a real snapshot.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from PIL import Image
from scipy.signal import argrelmax

from analysis.errors import InputError
from dem_cell.movie import write_movie
from dem_cell.photoelastic import (
    FRINGE_CONSTANT,
    WHITE_LIGHT,
    RimLoads,
    disk_stress,
    intensity,
    render,
    rim_loads,
)
from dem_cell.picture import read_snapshot
from dem_cell.polariscope import snapshot_image
from dem_cell.runner import run_scene

D, T = 1e-2, 6.6e-3  # disk diameter and thickness [m]
R = D / 2
ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])


def diametral(p: float) -> RimLoads:
    """Two opposite loads P squeezing disk 0 along y (on the disk: down at the top, up below)."""
    return RimLoads(
        np.array([0, 0]), np.array([[0.0, 1.0], [0.0, -1.0]]), np.array([[0.0, -p], [0.0, p]])
    )


def balanced(rng: np.random.Generator, k: int = 5) -> RimLoads:
    """k random rim loads on disk 0 projected onto zero net force and zero net torque."""
    beta = rng.uniform(0, 2 * np.pi, k)
    direction = np.column_stack([np.cos(beta), np.sin(beta)])
    f = rng.normal(size=2 * k)
    a = np.zeros((3, 2 * k))
    a[0, 0::2], a[1, 1::2] = 1, 1
    a[2, 0::2], a[2, 1::2] = -direction[:, 1], direction[:, 0]
    f -= a.T @ np.linalg.solve(a @ a.T, a @ f)
    return RimLoads(np.zeros(k, dtype=np.intp), direction, f.reshape(k, 2))


def frocht(p: float, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_x, sigma_y) [Pa] on the unloaded (y=0, at x) and loaded (x=0, at y) diameters.

    Frocht, Photoelasticity II (1948), the disk in diametral compression; Timoshenko & Goodier
    sec. 41.  Written out independently of the superposition that the renderer uses.
    """
    s = 2 * p / (np.pi * D * T)
    unloaded = (
        s * ((D**2 - 4 * x**2) / (D**2 + 4 * x**2)) ** 2,
        -s * (4 * D**4 / (D**2 + 4 * x**2) ** 2 - 1),
    )
    loaded = (
        np.full_like(y, s),
        -2 * p / (np.pi * T) * (2 / (D - 2 * y) + 2 / (D + 2 * y) - 1 / D),
    )
    return unloaded, loaded


class TestDiskStress:
    def test_centre_of_diametral_compression_is_the_textbook_value(self):
        p = 2.0
        s = disk_stress(np.zeros(2), diametral(p).direction, diametral(p).force, R, T)
        scale = p / (np.pi * D * T)
        # exact formulas evaluated in floating point: agreement to rounding (1e-12)
        assert s.difference == pytest.approx(8 * scale, rel=1e-12)
        assert s.xx == pytest.approx(2 * scale, rel=1e-12)
        assert s.yy == pytest.approx(-6 * scale, rel=1e-12)

    def test_both_diameters_match_frocht(self):
        p = 2.0
        u = np.linspace(-0.999, 0.999, 401) * R
        loads = diametral(p)
        (ux, uy), (lx, ly) = frocht(p, u, u)
        on_x = disk_stress(np.column_stack([u, 0 * u]), loads.direction, loads.force, R, T)
        on_y = disk_stress(np.column_stack([0 * u, u]), loads.direction, loads.force, R, T)
        scale = p / (np.pi * D * T)
        # two closed forms of one solution: they differ by rounding only; near the load points
        # (|y| -> R) sigma_y grows like 1/(R - |y|), hence a relative tolerance there
        np.testing.assert_allclose(on_x.xx, ux, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(on_x.yy, uy, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(on_y.xx, lx, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(on_y.yy, ly, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(on_x.xy, 0, atol=1e-9 * scale)

    def test_rim_is_traction_free_under_balanced_loads(self):
        loads = balanced(np.random.default_rng(3))
        theta = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        n = np.column_stack([np.cos(theta), np.sin(theta)])
        n = n[np.min(np.linalg.norm(n[:, None] - loads.direction, axis=2), axis=1) > 0.01]
        s = disk_stress(R * n, loads.direction, loads.force, R, T)
        traction = np.column_stack(
            [s.xx * n[:, 0] + s.xy * n[:, 1], s.xy * n[:, 0] + s.yy * n[:, 1]]
        )
        scale = np.abs(loads.force).sum() / (np.pi * D * T)
        # exact boundary condition of the superposition (away from the load points, where the
        # stress saturates inside CORE); 1e-8 of the stress scale covers the rounding of terms
        # up to ~1/(0.01 R) near them
        np.testing.assert_allclose(traction, 0, atol=1e-8 * scale)

    def test_rotating_points_and_loads_rotates_the_tensor(self):
        rng = np.random.default_rng(4)
        loads = balanced(rng)
        pts = rng.uniform(-0.7, 0.7, (200, 2)) * R
        c, s_ = np.cos(0.7), np.sin(0.7)
        rot = np.array([[c, -s_], [s_, c]])
        a = disk_stress(pts, loads.direction, loads.force, R, T)
        b = disk_stress(pts @ rot.T, loads.direction @ rot.T, loads.force @ rot.T, R, T)
        sa = np.stack([[a.xx, a.xy], [a.xy, a.yy]]).transpose(2, 0, 1)
        sb = np.stack([[b.xx, b.xy], [b.xy, b.yy]]).transpose(2, 0, 1)
        # isotropy of linear elasticity: sigma(R x; R F) = R sigma(x; F) R^T, to rounding
        np.testing.assert_allclose(sb, rot @ sa @ rot.T, rtol=1e-9, atol=1e-9 * np.abs(sa).max())
        np.testing.assert_allclose(b.difference, a.difference, rtol=1e-9)


def test_examples_run():
    import doctest

    import dem_cell.photoelastic

    result = doctest.testmod(dem_cell.photoelastic)
    assert result.attempted > 0 and result.failed == 0


class TestIntensity:
    def test_half_order_fringe_is_bright_and_whole_order_dark(self):
        order = np.array([0.0, 0.5, 1.0, 2.5])
        i = intensity(order * FRINGE_CONSTANT / T, T)
        np.testing.assert_allclose(i, [0, 1, 0, 1], atol=1e-12)

    def test_longer_wavelengths_see_fewer_fringes(self):
        i = intensity(np.array([0.5 * FRINGE_CONSTANT / T]), T, wavelengths=WHITE_LIGHT)
        assert i.shape == (1, 3) and i[0, 1] == pytest.approx(1.0)  # green = reference
        assert i[0, 0] < 1 and i[0, 2] < 1


def render_one(loads: RimLoads, pixels: int, half: float = 1.04 * R):
    return render(
        np.zeros((1, 2)),
        np.array([R]),
        loads,
        thickness=T,
        window=(-half, half, -half, half),
        pixels=pixels,
    )


def count_maxima(profile: np.ndarray) -> int:
    return int(argrelmax(profile)[0].size)


class TestRender:
    def test_fringes_along_both_diameters_match_frocht(self):
        n0 = 3.3  # fringe order at the centre: between fringes, so maxima are unambiguous
        p = n0 * np.pi * D * FRINGE_CONSTANT / 8
        pixels = 401  # odd: the middle row and column pass through the centre
        img = render_one(diametral(p), pixels)
        h = 2 * 1.04 * R / pixels
        coord = -1.04 * R + (np.arange(pixels) + 0.5) * h
        mid = pixels // 2
        fine = np.linspace(-1, 1, 200_001)[1:-1] * R  # the load points themselves are singular
        (ux, uy), (lx, ly) = frocht(p, fine, fine)

        def truth(sx, sy, span):
            inside = np.abs(fine) < span
            return count_maxima(intensity(np.abs(sx - sy)[inside], T))

        # unloaded diameter: the whole diameter (order falls from n0 at the centre to 0 at the
        # rim); loaded: |y| < 0.7 R, beyond which fringes crowd towards the load points below
        # ~10 pixels each.  At >= 10 px per fringe sampling neither merges nor splits a fringe,
        # so the counts must agree exactly.
        span_u, span_l = R - 2 * h, 0.7 * R
        row = img.image[mid][np.abs(coord) < span_u]
        col = img.image[::-1, mid][np.abs(coord) < span_l]
        expect_u, expect_l = truth(ux, uy, span_u), truth(lx, ly, span_l)
        assert (expect_u, expect_l) == (7, 6)  # 3 fringes each side (+ the centre on x)
        assert count_maxima(row) == expect_u
        assert count_maxima(col) == expect_l

    def test_disk_without_force_is_dark(self):
        loads = diametral(1.0)
        pe = render(
            np.array([[0.0, 0.0], [3 * R, 0.0]]),
            np.array([R, R]),
            loads,
            thickness=T,
            window=(-R, 4 * R, -2.5 * R, 2.5 * R),
            pixels=300,
        )
        assert np.all(pe.image[pe.owner == 1] == 0)  # exactly: no load, no stress
        assert (pe.owner == 1).sum() > 1000 and pe.image[pe.owner == 0].max() > 0.5

    def test_rotated_disk_gives_the_rotated_image(self):
        loads = balanced(np.random.default_rng(5))
        turned = RimLoads(loads.body, loads.direction @ ROT90.T, loads.force @ ROT90.T)
        a, b = render_one(loads, 201), render_one(turned, 201)
        # a quarter turn maps the symmetric pixel grid onto itself and the loads exactly; only
        # the pixel coordinates differ by rounding (~1e-18 m), far below the finest fringe
        np.testing.assert_array_equal(b.owner >= 0, np.rot90(a.owner >= 0))
        np.testing.assert_allclose(b.image, np.rot90(a.image), atol=1e-8)
        assert a.image.max() > 0.5


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, tiny_scene):
    from dem_cell.scene import load_scene

    scene = load_scene(tiny_scene, ["run.displacement_cm=0.3", "output.snapshot_interval_s=0.3"])
    return run_scene(scene, tmp_path_factory.mktemp("pe") / "tiny.h5")


class TestStoredContacts:
    def test_per_disk_force_sum_is_the_snapshots(self, tiny_run):
        data, _, _ = read_snapshot(tiny_run)
        a, b, f = data["contact_body_a"], data["contact_body_b"], data["contact_force"]
        n = data["position"].shape[0]
        expected = np.zeros((n, 2))
        for j in range(a.size):  # docs/hdf5.md: the force on b by a; a feels the opposite
            if b[j] >= 0:
                expected[b[j]] += f[j]
            if a[j] >= 0:
                expected[a[j]] -= f[j]
        loads = rim_loads(a, b, data["contact_normal"], f)
        assert a.size > 20 and np.all(loads.body >= 0)
        # the same additions in another order: rounding of a few terms only
        np.testing.assert_allclose(loads.total(n), expected, atol=1e-12 * np.abs(f).max())

    def test_load_points_sit_at_the_stored_contact_points(self, tiny_run):
        data, _, _ = read_snapshot(tiny_run)
        loads = rim_loads(
            data["contact_body_a"],
            data["contact_body_b"],
            data["contact_normal"],
            data["contact_force"],
        )
        point = data["position"][loads.body] + data["radius"][loads.body, None] * loads.direction
        on_a = data["contact_body_a"] >= 0
        stored = np.concatenate([data["contact_point"], data["contact_point"][on_a]])
        overlap = np.concatenate([data["contact_overlap"], data["contact_overlap"][on_a]])
        # the stored point is midway into the overlap; a wrong normal sign would put the load
        # a whole diameter away.  1 % of a radius covers the normal's tilt off the centre line.
        gap = np.linalg.norm(point - stored, axis=1)
        assert np.all(gap <= np.abs(overlap) / 2 + 0.01 * data["radius"][loads.body])

    def test_disks_without_contacts_are_dark_and_loaded_ones_lit(self, tiny_run):
        data, _, cell = read_snapshot(tiny_run)
        pe = snapshot_image(data, cell, pixels=600, fringe_constant=5.0)
        n = data["position"].shape[0] - 1
        touched = np.zeros(n + 1, bool)
        touched[data["contact_body_a"][data["contact_body_a"] >= 0]] = True
        touched[data["contact_body_b"]] = True
        shown = np.unique(pe.owner[pe.owner >= 0])
        free = [i for i in shown if not touched[i]]
        assert free, "the snapshot should hold disks without contacts"
        for i in free:
            assert np.all(pe.image[pe.owner == i] == 0)
        loads = rim_loads(
            data["contact_body_a"],
            data["contact_body_b"],
            data["contact_normal"],
            data["contact_force"],
        )
        # 1e-6 N gives ~1e-5 fringe at f_sigma = 5 N/m, I ~ 1e-9: still far above float32's
        # smallest number, so every disk loaded that much must show
        pushed = np.bincount(loads.body, np.linalg.norm(loads.force, axis=1), n + 1) > 1e-6
        loaded = [i for i in shown if i < n and pushed[i]]
        assert len(loaded) > 20
        assert all(pe.image[pe.owner == i].max() > 0 for i in loaded)


class TestMovie:
    @pytest.mark.parametrize("photoelastic", [False, True])
    def test_one_frame_per_snapshot_cursor_at_snapshot_times(
        self, tiny_run, tmp_path, photoelastic
    ):
        out = tmp_path / "cell.gif"
        movie = write_movie(tiny_run, out, photoelastic=photoelastic, pixels=120)
        with h5py.File(tiny_run) as h5:
            count = int(h5["snapshots"].attrs["count"])
            times = [h5[f"snapshots/{k:05d}"].attrs["time"] for k in range(count)]
        assert count >= 3 and movie.frames == count
        with Image.open(out) as im:
            assert im.n_frames == count
        np.testing.assert_array_equal(movie.cursor_times, times)
        assert [p.name for p in tmp_path.iterdir()] == ["cell.gif"]

    def test_bad_suffix_and_fps_write_nothing(self, tiny_run, tmp_path):
        with pytest.raises(InputError, match="allowed: .gif, .mp4"):
            write_movie(tiny_run, tmp_path / "cell.avi")
        with pytest.raises(InputError, match="--fps 0 is out of range"):
            write_movie(tiny_run, tmp_path / "cell.gif", fps=0)
        assert list(tmp_path.iterdir()) == []

    def test_mp4_without_ffmpeg_says_so(self, tiny_run, tmp_path):
        from matplotlib import animation

        if animation.writers.is_available("ffmpeg"):
            pytest.skip("ffmpeg is installed here")
        with pytest.raises(InputError, match="needs ffmpeg on PATH"):
            write_movie(tiny_run, tmp_path / "cell.mp4")
        assert list(tmp_path.iterdir()) == []


def dragcell(argv) -> int:
    from dragcell.cli import main

    return main([str(a) for a in argv])


class TestShowCommand:
    def test_photoelastic_png_has_the_requested_pixels(self, tiny_run, tmp_path, capsys):
        out = tmp_path / "pe.png"
        assert dragcell(["show", tiny_run, "--photoelastic", "--pixels", 150, "--out", out]) == 0
        with Image.open(out) as im:
            assert im.size == (150, 150)
        crop = tmp_path / "crop.png"
        assert (
            dragcell(
                [
                    "show",
                    tiny_run,
                    "--photoelastic",
                    "--around",
                    "tracer",
                    "--radius-cm",
                    1.5,
                    "--colour",
                    "--pixels",
                    64,
                    "--out",
                    crop,
                ]
            )
            == 0
        )
        with Image.open(crop) as im:
            assert im.size == (64, 64)

    @pytest.mark.parametrize(
        "args, text",
        [
            (["--pixels", 8], "--pixels 8 is out of range (16..4096)"),
            (["--around", "pin", "--radius-cm", 2], "--around 'pin' is unknown (allowed: tracer)"),
            (["--around", "tracer"], "--around tracer needs --radius-cm"),
            (["--around", "tracer", "--radius-cm", -1], "--radius-cm -1 is out of range"),
            (["--fringe-constant", -3], "--fringe-constant -3 must be a positive number"),
            (["--snapshot", 99], "--snapshot 99 is out of range"),
            (["--out-suffix", ".jpg"], "is written as PNG"),
        ],
    )
    def test_bad_option_one_line_exit_2_no_file(self, tiny_run, tmp_path, capsys, args, text):
        out = tmp_path / "pe.png"
        if args[0] == "--out-suffix":
            args, out = [], out.with_suffix(args[1])
        assert dragcell(["show", tiny_run, "--photoelastic", *args, "--out", out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and text in err[0]
        assert list(tmp_path.iterdir()) == []

    @pytest.mark.parametrize(
        "command, args",
        [
            ("show", ["--around", "tracer", "--radius-cm", 2]),
            ("show", ["--colour"]),
            ("show", ["--pixels", 100]),
            ("movie", ["--fringe-constant", 50]),
        ],
    )
    def test_photoelastic_options_need_the_flag(self, tiny_run, tmp_path, capsys, command, args):
        out = tmp_path / ("x.png" if command == "show" else "x.gif")
        assert dragcell([command, tiny_run, *args, "--out", out]) == 2
        assert f"{args[0]} needs --photoelastic" in capsys.readouterr().err
        assert list(tmp_path.iterdir()) == []

    def test_movie_command(self, tiny_run, tmp_path, capsys):
        out = tmp_path / "cell.gif"
        assert dragcell(["movie", tiny_run, "--photoelastic", "--pixels", 64, "--out", out]) == 0
        assert "frames, pillow)" in capsys.readouterr().out and out.exists()

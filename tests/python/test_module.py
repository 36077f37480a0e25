"""The asperity Python module: values bit for bit the exact evaluator's (through eval_points,
a C++ program with nothing of the module in it), numpy shapes, errors that carry file, line
and column, and a render equal to the command line's."""
import glob
import os
import subprocess
import tempfile

import numpy as np
import pytest

import asperity

SOURCE = os.environ.get("ASPERITY_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
EVAL_POINTS = os.environ.get("ASPERITY_EVAL_POINTS")
CLI = os.environ.get("ASPERITY")


def bundled_scenes():
    paths = sorted(glob.glob(os.path.join(SOURCE, "scenes", "*.toml")))
    paths += sorted(glob.glob(os.path.join(SOURCE, "scenes", "analytic", "*.toml")))
    assert len(paths) >= 10
    return paths


def exact_values(scene_path, field, points):
    """f at the points from the C++ exact evaluator, as float64."""
    text = "".join(f"{x.hex()} {y.hex()} {z.hex()}\n" for x, y, z in points.tolist())
    out = subprocess.run([EVAL_POINTS, scene_path, field], input=text, capture_output=True,
                         text=True, check=True).stdout
    return np.array([float.fromhex(v) for v in out.split()])


@pytest.mark.parametrize("path", bundled_scenes(), ids=os.path.basename)
def test_values_equal_the_exact_evaluator_bit_for_bit(path):
    scene = asperity.load(path)
    lo, hi = (np.array(b) for b in scene.bounds)
    points = np.random.default_rng(7).uniform(lo, hi, (1000, 3))
    for name in scene.fields:
        got = scene.field(name).values(points)
        want = exact_values(path, name, points)
        assert got.dtype == np.float64 and got.shape == (1000,)
        # Bits, not closeness (NaN equal to NaN): the module adds nothing to the evaluator.
        same = (got.view(np.uint64) == want.view(np.uint64)) | (np.isnan(got) & np.isnan(want))
        assert same.all(), f"{name}: {np.count_nonzero(~same)} of 1000 differ"


def test_a_million_points_in_any_shape_and_in_float():
    scene = asperity.load(os.path.join(SOURCE, "scenes", "hypertexture-sphere.toml"))
    f = scene.field("surface")
    points = np.random.default_rng(3).uniform(-1.6, 1.6, (1000, 1000, 3))
    exact = f.values(points)
    assert exact.shape == (1000, 1000)
    flat = f.values(points.reshape(-1, 3))
    assert np.array_equal(flat, exact.reshape(-1))
    fast = f.values(points, exact=False)
    assert fast.dtype == np.float32 and fast.shape == (1000, 1000)
    # The batch evaluator rounds to float: within its float error of the exact values, and
    # 1e-4 absolute fails if it answered a different field (values here are of order 1).
    assert np.max(np.abs(fast - exact)) < 1e-4
    # A single point, a non-contiguous view, float32 and lists are converted.
    assert f.values([0.0, 0.0, 0.0]).shape == ()
    assert np.array_equal(f.values(points[:, ::2]), exact[:, ::2])
    assert f.values(points[:10, 0].astype(np.float32)).shape == (10,)


def test_gradients_intervals_and_bounds():
    scene = asperity.parse('[fields]\nsurface = "sphere(radius = 1)"\n', "sphere.toml")
    f = scene.field("surface")
    g = f.gradients([[2.0, 0.0, 0.0], [0.0, 0.0, -3.0]])
    assert np.allclose(g, [[1, 0, 0], [0, 0, -1]])
    lo, hi = f.interval((1, 1, 1), (2, 2, 2))
    assert lo <= np.sqrt(3) - 1 <= np.sqrt(12) - 1 <= hi
    boxes = f.intervals([[1, 1, 1], [-1, -1, -1]], [[2, 2, 2], [1, 1, 1]])
    assert boxes.shape == (2, 2) and boxes[1, 0] <= -1 and boxes[1, 1] >= 0
    assert f.lipschitz() == pytest.approx(1)
    with pytest.raises(ValueError, match="lo must not exceed hi"):
        f.intervals([[1, 1, 1]], [[0, 2, 2]])


def test_scene_errors_carry_file_line_and_column():
    with pytest.raises(asperity.SceneError) as e:
        asperity.parse('[fields]\nbody = "sphere(radius = 1)"\nsurface = "bdy + 1"\n', "typo.toml")
    assert (e.value.file, e.value.line, e.value.column) == ("typo.toml", 3, 12)
    assert e.value.message == "unknown name 'bdy'" and "did you mean 'body'" in e.value.hint
    assert "typo.toml:3:12" in str(e.value)
    with pytest.raises(asperity.SceneError, match="cannot open"):
        asperity.load("/nonexistent/scene.toml")
    scene = asperity.parse('[fields]\nsurface = "x"\n')
    with pytest.raises(KeyError, match="no field named 'nope'"):
        scene.field("nope")
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        scene.field("surface").values(np.zeros((4, 2)))


def test_parameters_are_set_and_checked():
    text = ('[params]\nr = { value = 0.5, min = 0.1, max = 2 }\n'
            '[fields]\nsurface = "sphere(radius = r)"\n')
    assert asperity.parse(text).params == {"r": {"value": 0.5, "file_value": 0.5, "min": 0.1, "max": 2.0}}
    f = asperity.parse(text, params={"r": 2}).field("surface")
    assert f.values([0.0, 0.0, 0.0]) == -2
    with pytest.raises(asperity.SceneError) as e:
        asperity.parse(text, "p.toml", params={"r": 3})
    assert e.value.line == 2 and "outside its range" in e.value.message
    with pytest.raises(asperity.SceneError, match="did you mean 'r'"):
        asperity.parse(text, params={"rr": 1})


@pytest.mark.parametrize("tracer", ["sphere", "segment"])
def test_a_render_equals_the_command_lines(tracer):
    path = os.path.join(SOURCE, "scenes", "figure6-fir-branch.toml")
    scene = asperity.load(path)
    got = scene.render(size=(48, 32), tracer=tracer)
    assert got["rgba"].shape == (32, 48, 4) and got["stats"]["tracer"] == tracer
    assert got["stats"]["hits"] > 100  # the branch fills part of the frame
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "cli.exr")
        subprocess.run([CLI, "render", path, "--size", "48", "32", "--tracer", tracer, "-o", out,
                        "-q"], check=True, capture_output=True)
        cli = asperity.read_image(out)
    for k, channel in enumerate("RGBA"):
        assert np.array_equal(got["rgba"][..., k], cli[channel]), channel
    for k, channel in enumerate(["N.X", "N.Y", "N.Z"]):
        assert np.array_equal(got["normal"][..., k], cli[channel]), channel
    assert np.array_equal(got["depth"], cli["Z"])


def test_exports_write_files():
    scene = asperity.load(os.path.join(SOURCE, "scenes", "analytic", "torus.toml"))
    with tempfile.TemporaryDirectory() as d:
        pov = scene.export_pov(os.path.join(d, "t.pov"), mode="normal", size=(32, 32))
        assert "isosurface" in open(pov).read()
        vdb = scene.export_vdb(os.path.join(d, "t.vdb"), voxel=0.05)
        assert vdb["active_voxels"] > 0 and os.path.getsize(os.path.join(d, "t.vdb")) > 0
        mesh = scene.export_mesh(os.path.join(d, "t.ply"), cell=0.1)
        assert mesh["triangles"] > 100 and os.path.exists(os.path.join(d, "t.ply"))
        with pytest.raises(OSError):
            scene.export_pov(os.path.join(d, "missing", "folder", "t.pov"))


def test_help_explains():
    assert "numpy" in asperity.__doc__
    assert "exact" in asperity.Field.values.__doc__

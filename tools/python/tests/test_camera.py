# Camera models from Python: equal to the C++ Camera (vircam_camera_grid, the same code through a
# file) value for value on dense grids, and to independent NumPy formulas of the conventions
# (docs/conventions.md) for the pinhole, equirect and Double Sphere models.
import os
import subprocess

import numpy as np
import pytest

import vircam
from conftest import camera_grid_binary

# Every model, with parameters in their interesting range; the presets cover the paper's cameras.
EXTRA_CAMERAS = {
    "kannala_brandt": ("kannala_brandt", 320, 240, dict(fx=100, fy=101, cx=160, cy=120, k1=0.05, k2=-0.01, k3=0.002, k4=-0.0003), None),
    "unified": ("unified", 320, 240, dict(fx=150, fy=150, cx=161, cy=119, alpha=0.6), None),
    "extended_unified": ("extended_unified", 320, 240, dict(fx=150, fy=150, cx=160, cy=120, alpha=0.6, beta=1.1), 190.0),
    "pinhole_radtan": ("pinhole_radtan", 320, 240, dict(fx=200, fy=210, cx=160, cy=120, k1=-0.2, k2=0.05, p1=0.001, p2=-0.002, k3=0.0), None),
    "fov": ("fov", 320, 240, dict(fx=120, fy=120, cx=160, cy=120, w=0.9), None),
}


def all_cameras(tmp_path):
    """(name, vircam.Camera, spec the C++ helper reads) for the presets and one camera per other model."""
    out = [(name, vircam.Camera.preset(name), name) for name in vircam.camera_presets()]
    for name, (model, w, h, params, fov) in EXTRA_CAMERAS.items():
        cam = vircam.Camera.from_params(model, w, h, params, fov=fov)
        path = tmp_path / f"{name}.yaml"
        cam.save(path)
        out.append((name, cam, str(path)))
    return out


def ray_grid():
    """Unit rays over the whole sphere (poles and the -z direction included), plus odd lengths."""
    lon, lat = np.meshgrid(np.linspace(-np.pi, np.pi, 181), np.linspace(-np.pi / 2, np.pi / 2, 91))
    rays = np.stack([np.cos(lat) * np.sin(lon), -np.sin(lat), np.cos(lat) * np.cos(lon)], axis=-1)
    return rays * np.linspace(0.5, 3, rays.shape[1])[None, :, None]  # project takes any length


def pixel_grid(cam):
    """Every 7th pixel centre, the corners, and pixels outside the image."""
    u, v = np.meshgrid(np.arange(-3.5, cam.width + 4, 7.0), np.arange(-3.5, cam.height + 4, 7.0))
    return np.stack([u, v], axis=-1)


def cpp(spec, mode, points, tmp_path):
    binary = camera_grid_binary()
    if not binary:
        pytest.skip("VIRCAM_CAMERA_GRID is not set")
    src, dst = tmp_path / "in.bin", tmp_path / "out.bin"
    np.ascontiguousarray(points, dtype="<f8").tofile(src)
    subprocess.run([binary, spec, mode, src, dst], check=True)
    width = 3 if mode == "project" else 4
    return np.fromfile(dst, dtype="<f8").reshape(*points.shape[:-1], width)


def test_project_and_unproject_equal_the_cpp_camera_on_dense_grids(tmp_path):
    rays = ray_grid()
    for name, cam, spec in all_cameras(tmp_path):
        px, ok = cam.project(rays)
        assert px.shape == rays.shape[:-1] + (2,) and ok.shape == rays.shape[:-1] and ok.dtype == bool
        ref = cpp(spec, "project", rays, tmp_path)
        np.testing.assert_array_equal(ok, ref[..., 2] == 1, err_msg=name)
        np.testing.assert_array_equal(px, ref[..., :2], err_msg=name)  # NaN where invalid, on both sides
        assert ok.any(), name

        pixels = pixel_grid(cam)
        ray, ok = cam.unproject(pixels)
        ref = cpp(spec, "unproject", pixels, tmp_path)
        np.testing.assert_array_equal(ok, ref[..., 3] == 1, err_msg=name)
        np.testing.assert_array_equal(ray, ref[..., :3], err_msg=name)
        np.testing.assert_allclose(np.linalg.norm(ray[ok], axis=-1), 1, atol=1e-12, err_msg=name)


def test_pinhole_matches_the_pinhole_formula():
    cam = vircam.Camera.from_params("pinhole", 640, 480, dict(fx=500, fy=510, cx=320.5, cy=239.5))
    rays = ray_grid()
    px, ok = cam.project(rays)
    np.testing.assert_array_equal(ok, rays[..., 2] > 0)
    front = rays[..., 2] > 1e-9  # pixels of rays at grazing angles are huge
    expect = np.stack([500 * rays[..., 0] / rays[..., 2] + 320.5, 510 * rays[..., 1] / rays[..., 2] + 239.5], -1)
    np.testing.assert_allclose(px[front], expect[front], rtol=1e-12, atol=1e-9)
    ray, ok = cam.unproject(pixel_grid(cam))
    assert ok.all()
    p = pixel_grid(cam)
    d = np.stack([(p[..., 0] - 320.5) / 500, (p[..., 1] - 239.5) / 510, np.ones(p.shape[:-1])], -1)
    np.testing.assert_allclose(ray, d / np.linalg.norm(d, axis=-1, keepdims=True), atol=1e-12)


def test_equirect_matches_the_conventions():
    cam = vircam.Camera.equirect(720, 360)
    u, v = np.meshgrid(np.arange(720) + 0.5, np.arange(360) + 0.5)
    ray, ok = cam.unproject(np.stack([u, v], -1))
    assert ok.all()
    lon, lat = (u - 360) * 2 * np.pi / 720, (180 - v) * np.pi / 360
    expect = np.stack([np.cos(lat) * np.sin(lon), -np.sin(lat), np.cos(lat) * np.cos(lon)], -1)
    np.testing.assert_allclose(ray, expect, atol=1e-12)
    px, ok = cam.project(expect)
    assert ok.all()
    np.testing.assert_allclose(px, np.stack([u, v], -1), atol=1e-9)


def test_double_sphere_matches_usenkos_formula():
    cam = vircam.Camera.preset("fisheye2")
    p = cam.params
    fx, fy, cx, cy, xi, alpha = (p[k] for k in ("fx", "fy", "cx", "cy", "xi", "alpha"))
    rays = ray_grid()
    x, y, z = rays[..., 0], rays[..., 1], rays[..., 2]
    d1 = np.sqrt(x * x + y * y + z * z)
    zz = xi * d1 + z
    d2 = np.sqrt(x * x + y * y + zz * zz)
    den = alpha * d2 + (1 - alpha) * zz
    w1 = alpha / (1 - alpha) if alpha <= 0.5 else (1 - alpha) / alpha
    w2 = (w1 + xi) / np.sqrt(2 * w1 * xi + xi * xi + 1)
    valid = z > -w2 * d1  # Usenko et al. 2018, eq. (43); fisheye2 has no fov limit beyond it
    if cam.fov_limit_deg is not None:
        valid &= z / d1 >= np.cos(np.radians(cam.fov_limit_deg / 2))
    px, ok = cam.project(rays)
    margin = np.abs(z + w2 * d1) > 1e-9  # away from the domain's edge, where rounding decides
    np.testing.assert_array_equal(ok[margin], valid[margin])
    expect = np.stack([fx * x / den + cx, fy * y / den + cy], -1)
    np.testing.assert_allclose(px[ok], expect[ok], rtol=1e-10, atol=1e-7)


def test_shapes_and_dtypes_are_kept():
    cam = vircam.Camera.preset("pinhole")
    px, ok = cam.project(np.zeros((2, 3, 4, 3), np.float32) + [0, 0, 1])
    assert px.shape == (2, 3, 4, 2) and px.dtype == np.float64 and ok.all()
    ray, ok = cam.unproject([cam.width / 2, cam.height / 2])
    assert ray.shape == (3,) and ok.shape == () and bool(ok)
    np.testing.assert_allclose(ray, [0, 0, 1], atol=1e-12)


def test_camera_files_specs_and_yaml_round_trip(tmp_path):
    cam = vircam.Camera.preset("fisheye3")
    assert cam.model == "double_sphere" and (cam.width, cam.height) == (1280, 1024)
    assert cam.fov_limit_deg == 195
    assert vircam.Camera("fisheye3") == cam
    assert vircam.Camera.from_yaml(cam.to_yaml()) == cam
    cam.save(tmp_path / "c.json")
    assert vircam.Camera.from_file(tmp_path / "c.json") == cam
    assert vircam.Camera(str(tmp_path / "c.json")) == cam
    eq = vircam.Camera("equirect:400x200")
    assert (eq.model, eq.width, eq.height) == ("equirect", 400, 200) and eq.field_of_view_deg() == 360
    import pickle
    assert pickle.loads(pickle.dumps(cam)) == cam

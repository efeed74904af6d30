# vircam.remap on NumPy arrays: byte for byte the output of `vircam remap` on the same pixels
# (written losslessly: PNG for 8/16-bit, EXR for float), for every pixel type and channel count;
# batches and rotation stacks equal one call per view; the rotation forms agree.
import numpy as np
import pytest

import vircam
from conftest import random_image

FISHEYE = dict(fx=10.0, fy=10.0, cx=24.0, cy=20.0, xi=-0.18, alpha=0.59)


@pytest.fixture
def cameras(tmp_path):
    """Small output cameras, as objects and as files the command line reads."""
    fish = vircam.Camera.from_params("double_sphere", 48, 40, FISHEYE, fov=195)
    pin = vircam.Camera.from_params("pinhole", 40, 30, dict(fx=25, fy=25, cx=20, cy=15))
    fish.save(tmp_path / "fish.yaml")
    pin.save(tmp_path / "pin.yaml")
    return {"fish": (fish, tmp_path / "fish.yaml"), "pin": (pin, tmp_path / "pin.yaml")}


# Each command line run starts a Vulkan device and builds a pipeline (~1 s on lavapipe), so the
# cases cover each pixel type, channel count, camera and interpolation once, not every product.
@pytest.mark.parametrize(
    "dtype,channels,ext,camera,interp",
    [(np.uint8, 3, "png", "fish", "bilinear"), (np.uint8, 3, "png", "pin", "nearest"),
     (np.uint8, 3, "png", "fish", "bicubic"), (np.uint8, 1, "png", "fish", "bilinear"),
     (np.uint8, 4, "png", "pin", "bicubic"), (np.uint16, 3, "png", "fish", "bicubic"),
     (np.uint16, 2, "png", "fish", "nearest"), (np.float32, 3, "exr", "fish", "bilinear"),
     (np.float32, 1, "exr", "pin", "bicubic")])
def test_remap_equals_the_cli_byte_for_byte(tmp_path, cli, cameras, dtype, channels, ext, camera, interp):
    pano = random_image((48, 96, channels), dtype, seed=channels)
    vircam.write_image(tmp_path / f"pano.{ext}", pano)
    np.testing.assert_array_equal(vircam.read_image(tmp_path / f"pano.{ext}"), pano)  # lossless input
    cam, path = cameras[camera]
    cli("remap", tmp_path / f"pano.{ext}", "--to", path, "--rotate", "30,10,-5", "--interp", interp,
        "--out", tmp_path / f"out.{ext}", "--mask", tmp_path / "mask.png")
    out, mask = vircam.remap(pano, cam, rotate=(30, 10, -5), interp=interp)
    expect = vircam.read_image(tmp_path / f"out.{ext}")
    assert out.dtype == dtype and out.shape == (cam.height, cam.width, channels)
    assert out.tobytes() == expect.tobytes()
    assert mask.tobytes() == vircam.read_image(tmp_path / "mask.png")[..., 0].tobytes()
    assert 0 < np.count_nonzero(mask) < mask.size or camera == "pin"


def test_paint_back_equals_the_cli(tmp_path, cli, cameras):
    fish_cam, fish_path = cameras["fish"]
    crop = random_image((fish_cam.height, fish_cam.width, 3), np.uint8, seed=7)
    vircam.write_image(tmp_path / "crop.png", crop)
    cli("remap", tmp_path / "crop.png", "--from", fish_path, "--to", "equirect:96x48", "--quat", "0.9,0.1,0.3,0.05",
        "--invert-rotation", "--out", tmp_path / "back.png", "--mask", tmp_path / "back_mask.png")
    back, mask = vircam.remap(crop, "equirect:96x48", from_=fish_cam, quat=(0.9, 0.1, 0.3, 0.05), invert_rotation=True)
    assert back.tobytes() == vircam.read_image(tmp_path / "back.png").tobytes()
    assert mask.tobytes() == vircam.read_image(tmp_path / "back_mask.png")[..., 0].tobytes()
    # the same camera given as a file path, a string spec
    back2, _ = vircam.remap(crop, "equirect:96x48", from_=str(fish_path), quat=(0.9, 0.1, 0.3, 0.05), invert_rotation=True)
    np.testing.assert_array_equal(back2, back)


def test_batches_and_rotation_stacks_equal_one_call_per_view(cameras):
    cam, _ = cameras["fish"]
    batch = random_image((3, 48, 96, 3), np.uint8, seed=1)
    ypr = np.array([[0, 0, 0], [90, 20, 0], [-150, -30, 10], [180, 0, 45]], float)
    out, mask = vircam.remap(batch, cam, rotate=ypr)
    assert out.shape == (3, 4, cam.height, cam.width, 3) and mask.shape == (3, 4, cam.height, cam.width)
    for i in range(3):
        for k in range(4):
            one, one_mask = vircam.remap(batch[i], cam, rotate=ypr[k])
            np.testing.assert_array_equal(out[i, k], one)
            np.testing.assert_array_equal(mask[i, k], one_mask)
    # a batch with one rotation has no K axis; the same batch as a list of rotations keeps it
    out1, _ = vircam.remap(batch, cam, rotate=ypr[1])
    assert out1.shape == (3, cam.height, cam.width, 3)
    np.testing.assert_array_equal(out1, out[:, 1])


def test_rotation_forms_agree(cameras):
    cam, _ = cameras["pin"]
    pano = random_image((48, 96, 3), np.float32, seed=3)
    r = vircam.rotation_from_yaw_pitch_roll(40, -20, 15)
    q = np.array([0.7, 0.2, -0.4, 0.1])
    a, _ = vircam.remap(pano, cam, rotate=(40, -20, 15))
    b, _ = vircam.remap(pano, cam, rotation=r)
    np.testing.assert_array_equal(a, b)
    c, _ = vircam.remap(pano, cam, quat=q)
    d, _ = vircam.remap(pano, cam, rotation=vircam.rotation_from_quaternion(*q))
    np.testing.assert_array_equal(c, d)
    e, _ = vircam.remap(pano, cam, rotation=np.stack([r, r.T]))
    np.testing.assert_array_equal(e[0], a)
    f, _ = vircam.remap(pano, cam, rotation=r.T)
    np.testing.assert_array_equal(e[1], f)


def test_layouts_masks_and_resident_inputs(cameras):
    cam, _ = cameras["fish"]
    pano = random_image((48, 96, 3), np.uint16, seed=5)
    ref, ref_mask = vircam.remap(pano, cam, rotate=(10, 0, 0))
    # a non-contiguous view (every other column of a wider image) is copied, with the same result
    wide = np.zeros((48, 192, 3), np.uint16)
    wide[:, ::2] = pano
    view = wide[:, ::2]
    assert not view.flags.c_contiguous
    np.testing.assert_array_equal(vircam.remap(view, cam, rotate=(10, 0, 0))[0], ref)
    out, mask = vircam.remap(pano, cam, rotate=(10, 0, 0), mask=False)
    assert mask is None
    np.testing.assert_array_equal(out, ref)
    # gray without a channel axis stays without one
    gray = pano[..., 0].copy()
    g, _ = vircam.remap(gray, cam, rotate=(10, 0, 0))
    assert g.shape == (cam.height, cam.width)
    np.testing.assert_array_equal(g, vircam.remap(gray[..., None], cam, rotate=(10, 0, 0))[0][..., 0])
    # uploaded once, remapped many times on one Remapper
    remapper = vircam.Remapper()
    resident = remapper.upload(pano)
    assert (resident.width, resident.height, resident.channels) == (96, 48, 3)
    for _ in range(2):
        out, mask = remapper.run(resident, cam, rotate=(10, 0, 0))
        np.testing.assert_array_equal(out, ref)
        np.testing.assert_array_equal(mask, ref_mask)
    with pytest.raises(ValueError, match="another vircam.Remapper"):
        vircam.remap(resident, cam)


def test_a_list_of_resident_images_is_a_batch(cameras):
    cam, _ = cameras["fish"]
    batch = random_image((3, 48, 96, 3), np.uint8, seed=4)
    rot = [(0, 0, 0), (120, 5, 0)]
    remapper = vircam.Remapper()
    for interp in ("bilinear", "aa"):  # aa: each resident's pyramid, built once, gives the same bytes
        ref, ref_mask = remapper.run(batch, cam, rotate=rot, interp=interp)
        residents = [remapper.upload(im) for im in batch]
        for _ in range(2):
            out, mask = remapper.run(residents, cam, rotate=rot, interp=interp)
            assert out.shape == ref.shape == (3, 2, 40, 48, 3)
            np.testing.assert_array_equal(out, ref)
            np.testing.assert_array_equal(mask, ref_mask)
        one, _ = remapper.run(residents[2:], cam, rotate=rot, interp=interp)  # a list of one is a batch of one
        np.testing.assert_array_equal(one, ref[2:])
    with pytest.raises(ValueError, match="one size and format"):
        remapper.run([residents[0], remapper.upload(batch[0, :, :, :1])], cam)
    with pytest.raises(TypeError, match="must hold vircam.ResidentImage"):
        remapper.run([residents[0], batch[1]], cam)
    with pytest.raises(TypeError, match="must be a NumPy array"):  # nor a list of ResidentImages
        remapper.run([], cam)
    with pytest.raises(ValueError, match="another vircam.Remapper"):
        vircam.Remapper().run(residents, cam)


def test_help_says_what_the_cli_docs_say():
    doc = vircam.remap.__doc__
    for words in ("input_from_output", "invert_rotation", "bicubic", "255 where the input camera sees",
                  "equirect:WxH", "maxTexelBufferElements"):
        assert words in doc


def test_out_arrays_are_written_in_place(cameras):
    cam, _ = cameras["fish"]
    batch = random_image((2, 48, 96, 3), np.uint8, seed=9)
    ref, ref_mask = vircam.remap(batch, cam, rotate=[(0, 0, 0), (45, 0, 0)])
    out = np.zeros_like(ref)
    mask = np.zeros_like(ref_mask)
    got, got_mask = vircam.remap(batch, cam, rotate=[(0, 0, 0), (45, 0, 0)], out=out, mask_out=mask)
    assert got is out and got_mask is mask
    np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(mask, ref_mask)
    with pytest.raises(ValueError, match=r"out has shape \(2, 48, 40, 3\), the output is \(2, 2, 40, 48, 3\)"):
        vircam.remap(batch, cam, rotate=[(0, 0, 0), (45, 0, 0)], out=np.zeros((2, 48, 40, 3), np.uint8))
    with pytest.raises(TypeError, match="out has dtype uint16, the output is uint8"):
        vircam.remap(batch, cam, rotate=[(0, 0, 0), (45, 0, 0)], out=out.astype(np.uint16))
    with pytest.raises(ValueError, match="C-contiguous and writable"):
        ro = out.copy()
        ro.flags.writeable = False
        vircam.remap(batch, cam, rotate=[(0, 0, 0), (45, 0, 0)], out=ro)
    with pytest.raises(ValueError, match="mask_out given with mask=False"):
        vircam.remap(batch, cam, mask=False, mask_out=mask)


def test_plans_give_the_bytes_of_the_direct_remap(cameras):
    # make_plan / run(plan, image): the same arrays as run(image, to, ...) with the same arguments
    # (a plan stores the positions the direct kernel computes), for a batch and a rotation stack,
    # a resident input and out= arrays; the automatic plans of repeated views likewise.
    cam, _ = cameras["fish"]
    batch = random_image((2, 48, 96, 3), np.uint8, seed=11)
    rot = [(0, 0, 0), (170, 20, 5), (-60, 70, 0)]
    direct = vircam.Remapper(plan_cache_mb=0)
    ref, ref_mask = direct.run(batch, cam, rotate=rot, interp="bicubic")
    assert direct.cached_plans == 0
    remapper = vircam.Remapper()
    plan = remapper.make_plan(cam, from_="equirect:96x48", rotate=rot, interp="bicubic")
    assert plan.views == 3 and plan.bytes == 3 * 48 * 40 * 8
    out, mask = remapper.run(plan, batch)
    assert out.shape == ref.shape == (2, 3, 40, 48, 3)
    np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(mask, ref_mask)
    resident = remapper.upload(batch[1])
    into = np.zeros_like(ref[1])
    got, got_mask = remapper.run(plan, resident, out=into, mask=False)
    assert got is into and got_mask is None
    np.testing.assert_array_equal(into, ref[1])
    # automatic: a view seen a second time gets a plan, with the same bytes
    for k in range(3):
        again, _ = remapper.run(batch[0], cam, rotate=rot[0], interp="bicubic")
        np.testing.assert_array_equal(again, ref[0, 0])
    assert remapper.cached_plans == 1 and remapper.cached_plan_bytes == 48 * 40 * 8
    with pytest.raises(ValueError, match="aa"):
        remapper.make_plan(cam, from_="equirect:96x48", interp="aa")
    with pytest.raises(ValueError, match="another vircam.Remapper"):
        direct.run(plan, batch)
    with pytest.raises(ValueError, match="input camera"):
        remapper.run(plan, batch[:, :, :48])

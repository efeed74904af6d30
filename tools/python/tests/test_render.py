# vircam.render_cpu / RenderScene on NumPy: bit for bit the C++ RenderCpu (vircam_render_ref) on
# the same glTF scene (two materials, a texture, a directional light with shadows), camera and
# poses; its depth is vircam.raycast_cpu's for the same rays (bit for bit) and the GPU raycaster's
# (1e-5 relative); ambient-only lighting with the clamp curve is sRGB(ambient x albedo) (one 8-bit
# level: float rounding); the GPU renderer equals the CPU one where this build has it.
import base64
import json
import os
import subprocess

import numpy as np
import pytest

import vircam
from test_depth import POSES, box_room

WALL = (0.8, 0.4, 0.2)


def write_gltf(path, texture):
    """The box room of test_depth as glTF: the floor (y = 1.5, +y is down) textured, the rest WALL-coloured,
    and a directional light shining down (+y) through the node's rotation of -Z."""
    positions, triangles = box_room(2)
    uvs = positions[:, [0, 2]].astype(np.float32) * 0.5
    floor = np.all(np.isclose(positions[triangles][:, :, 1], 1.5), axis=1)
    blobs = [positions.astype(np.float32).tobytes(), uvs.tobytes(), triangles[floor].astype(np.uint32).tobytes(),
             triangles[~floor].astype(np.uint32).tobytes()]
    views, offset = [], 0
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(b)})
        offset += len(b)
    data = b"".join(blobs)
    doc = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "directional", "color": [1, 1, 0.9], "intensity": 1.5}]}},
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3",
             "min": positions.min(0).tolist(), "max": positions.max(0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": len(uvs), "type": "VEC2"},
            {"bufferView": 2, "componentType": 5125, "count": int(floor.sum()) * 3, "type": "SCALAR"},
            {"bufferView": 3, "componentType": 5125, "count": int((~floor).sum()) * 3, "type": "SCALAR"}],
        "images": [{"uri": texture}],
        "textures": [{"source": 0}],
        "materials": [{"name": "floor", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
                      {"name": "wall", "pbrMetallicRoughness": {"baseColorFactor": [*WALL, 1]}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0},
                                   {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 3, "material": 1}]}],
        "nodes": [{"mesh": 0}, {"rotation": [np.sqrt(0.5), 0, 0, np.sqrt(0.5)],
                                "extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "scenes": [{"nodes": [0, 1]}],
        "scene": 0,
    }
    path.write_text(json.dumps(doc))


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    checker = (np.indices((16, 16)).sum(0) % 2 * 200 + 30).astype(np.uint8)
    vircam.write_image(d / "floor.png", np.repeat(checker[..., None], 3, axis=2))
    write_gltf(d / "room.gltf", "floor.png")
    vircam.write_poses(d / "poses.txt", POSES, "hloc")
    vircam.Camera.from_params("pinhole", 40, 30, dict(fx=20, fy=20, cx=20, cy=15)).save(d / "pin.yaml")
    return d


def srgb(x):
    x = np.clip(x, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


@pytest.mark.parametrize("camera,tone,kind,shadows", [("equirect:64x32", "filmic", "range", 1), ("pin.yaml", "reinhard", "z", 0)])
def test_render_cpu_equals_the_cpp_result_bit_for_bit(room, tmp_path, camera, tone, kind, shadows):
    ref = os.environ.get("VIRCAM_RENDER_REF")
    if not ref:
        pytest.skip("VIRCAM_RENDER_REF is not set")
    spec = str(room / camera) if camera.endswith(".yaml") else camera
    subprocess.run([ref, room / "room.gltf", spec, room / "poses.txt", tmp_path, tone, "1.25", "0.2", str(shadows), kind],
                   check=True)
    scene = vircam.read_scene(room / "room.gltf")
    assert len(scene.materials) == 2 and scene.texture_names and len(scene.lights) == 1
    np.testing.assert_allclose(scene.lights[0]["direction"], (0, 1, 0), atol=1e-6)
    out = vircam.render_cpu(scene, spec, vircam.read_poses(room / "poses.txt", "hloc"), tone=tone, exposure=1.25,
                            ambient=0.2, shadows=bool(shadows), depth_kind=kind)
    cam = vircam.Camera(spec)
    assert out["rgb"].shape == (3, cam.height, cam.width, 3) and out["rgb"].dtype == np.uint8
    for j in range(3):
        assert out["rgb"][j].tobytes() == vircam.read_image(tmp_path / f"{j}_rgb.png").tobytes()
        assert out["depth"][j].tobytes() == vircam.read_image(tmp_path / f"{j}_depth.exr").tobytes()
        assert out["mask"][j].tobytes() == vircam.read_image(tmp_path / f"{j}_mask.png").tobytes()
    assert len(np.unique(out["rgb"][0].reshape(-1, 3), axis=0)) > 4  # lit, shadowed, textured: not flat


def test_depth_is_the_raycasters_and_ambient_is_srgb_of_the_albedo(room):
    scene = vircam.read_scene(room / "room.gltf")
    mesh = vircam.read_mesh(room / "room.gltf")
    cam = vircam.Camera("equirect:64x32")
    pose = POSES["c.jpg"]
    out = vircam.render_cpu(scene, cam, pose, use_scene_lights=False, ambient=(0.5, 0.6, 0.7), tone="clamp")
    cpu = vircam.raycast_cpu(vircam.Bvh(mesh), cam, pose, ids=True)
    assert out["depth"].tobytes() == cpu["depth"].tobytes() and out["mask"].tobytes() == cpu["mask"].tobytes()
    gpu = vircam.RaycastScene(mesh).depth(cam, pose)
    np.testing.assert_allclose(out["depth"], gpu["depth"], rtol=1e-5)
    walls = scene.triangle_material[cpu["ids"]] == 1
    assert walls.sum() > cam.width * cam.height // 2
    want = np.round(255 * srgb(np.array([0.5, 0.6, 0.7]) * WALL))
    assert np.abs(out["rgb"][walls].astype(int) - want).max() <= 1


def test_gpu_renderer_equals_the_cpu_one(room):
    scene = vircam.read_scene(room / "room.gltf")
    try:
        rs = vircam.RenderScene(scene)
    except RuntimeError as e:  # this build's Renderer has no GPU kernel yet (engine/ops/render.cpp)
        assert "not yet implemented" in str(e)
        pytest.skip(str(e))
    cam = vircam.Camera("equirect:64x32")
    poses = list(POSES.values())
    gpu, cpu = rs.render(cam, poses), vircam.render_cpu(scene, cam, poses)
    np.testing.assert_array_equal(gpu["mask"], cpu["mask"])
    assert np.abs(gpu["rgb"].astype(int) - cpu["rgb"]).max() <= 1
    np.testing.assert_allclose(gpu["depth"], cpu["depth"], rtol=1e-5)


def test_light_kinds_are_the_engines_names(room):
    """Scene.lights and lights= name a light's kind as engine/core/scene.h's LightKindName does."""
    scene = vircam.read_scene(room / "room.gltf")
    assert [light["kind"] for light in scene.lights] == ["directional"]
    cam = vircam.Camera("equirect:16x8")
    dark = vircam.render_cpu(scene, cam, np.eye(4), use_scene_lights=False, ambient=0, depth=False)["rgb"]
    for kind in ("directional", "point", "spot", "area"):
        light = {"kind": kind, "position": (0, 0, 0), "direction": (0, 1, 0), "intensity": 5.0}
        lit = vircam.render_cpu(scene, cam, np.eye(4), use_scene_lights=False, ambient=0, depth=False,
                                lights=[light], shadows=False)["rgb"]
        assert lit.sum() > dark.sum(), kind  # each name gives a light that lights something
    with pytest.raises(ValueError, match="light kind 'sun': use directional, point, spot or area"):
        vircam.render_cpu(scene, cam, np.eye(4), lights=[{"kind": "sun"}])


def test_render_errors(room, tmp_path):
    scene = vircam.read_scene(room / "room.gltf")
    cam = vircam.Camera("equirect:16x8")
    with pytest.raises(RuntimeError, match="nope.gltf"):
        vircam.read_scene(tmp_path / "nope.gltf")
    with pytest.raises(ValueError, match="tone 'hdr': use clamp, reinhard or filmic"):
        vircam.render_cpu(scene, cam, np.eye(4), tone="hdr")
    with pytest.raises(ValueError, match="light key 'colour'"):
        vircam.render_cpu(scene, cam, np.eye(4), lights=[{"kind": "point", "colour": (1, 1, 1)}])
    with pytest.raises(ValueError, match="exposure"):
        vircam.render_cpu(scene, cam, np.eye(4), exposure=-1)
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        vircam.render_cpu(scene, cam, np.eye(3))
    one = vircam.Scene.from_mesh(vircam.read_mesh(room / "room.gltf"), base_color=WALL)
    lit = vircam.render_cpu(one, cam, np.eye(4), use_scene_lights=False,
                            lights=[{"kind": "point", "position": (0, 0, 0), "intensity": 2.0}])
    assert lit["mask"].all() and lit["rgb"].max() > 0

# 2D-3D from depth maps (host/localize/features.h) on the box room of test_depth: lifted reference
# points equal an independent NumPy implementation of the rule (nearest depth sample, 3x3
# discontinuity test, seam wrap) and lie on the room's walls; correspondences from a reference
# depth map give the query's exact pose through solve_absolute_pose (threshold in pixels or degrees).
import numpy as np
import pytest

import vircam
from test_depth import POSES, analytic_range, box_room, pixel_centres


def numpy_lift(cam, pose, depth, pixels, step=0.05):
    rays, ok = cam.unproject(pixels)
    h, w = depth.shape
    ix = np.floor(pixels[:, 0] * w / cam.width).astype(int)
    iy = np.floor(pixels[:, 1] * h / cam.height).astype(int)
    inside = (ix >= 0) & (iy >= 0) & (ix < w) & (iy < h)
    valid = ok & inside
    d = np.where(valid, depth[np.clip(iy, 0, h - 1), np.clip(ix, 0, w - 1)], 0)
    valid &= d > 0
    for n in np.nonzero(valid)[0]:
        ys = range(max(0, iy[n] - 1), min(h - 1, iy[n] + 1) + 1)
        xs = [(x + w) % w for x in range(ix[n] - 1, ix[n] + 2)]  # an equirect wraps
        block = depth[np.ix_(list(ys), xs)]
        valid[n] = (block > 0).all() and (block.max() - block.min()) / block.min() <= step
    world = rays * d[:, None].astype(np.float64) @ pose.world_from_cam()[:3, :3].T + pose.center_in_world
    return np.where(valid[:, None], world, np.nan), valid


@pytest.fixture(scope="module")
def room_scene():
    return vircam.RaycastScene(vircam.Mesh(*box_room(2)))


def test_lift_equals_numpy_and_lies_on_the_walls(room_scene):
    cam = vircam.Camera("equirect:128x64")
    pose = POSES["a.jpg"]
    depth = room_scene.depth(cam, pose)["depth"]
    depth[10, 20] = 0  # a hole: its neighbours are rejected too
    rng = np.random.default_rng(0)
    pixels = np.concatenate([rng.uniform(0, 1, (400, 2)) * (128, 64), pixel_centres(cam).reshape(-1, 2)[::7]])
    points, valid = vircam.lift_reference_points(cam, pose, depth, pixels)
    want, want_valid = numpy_lift(cam, pose, depth, pixels)
    np.testing.assert_array_equal(valid, want_valid)
    np.testing.assert_allclose(points[valid], want[valid], rtol=1e-12, atol=1e-12)
    assert 0.25 * len(pixels) < valid.sum() < len(pixels) and np.isnan(points[~valid]).all()
    # at pixel centres the lifted point is where that pixel's ray meets a wall (float32 depth)
    centres = pixel_centres(cam).reshape(-1, 2)
    pts, ok = vircam.lift_reference_points(cam, pose, depth, centres)
    rays, _ = cam.unproject(centres)
    truth = analytic_range(pose, rays)[:, None] * (rays @ pose.world_from_cam()[:3, :3].T) + pose.center_in_world
    np.testing.assert_allclose(pts[ok], truth[ok], atol=1e-4)
    # a half-size depth map covers the same field: pixels are scaled to it
    small = room_scene.depth("equirect:64x32", pose)["depth"]
    _, ok_small = vircam.lift_reference_points(cam, pose, small, centres)
    np.testing.assert_array_equal(ok_small, numpy_lift(cam, pose, small, centres)[1])
    with pytest.raises(ValueError, match="one float32 channel"):
        vircam.lift_reference_points(cam, pose, depth.astype(np.uint16), pixels)
    with pytest.raises(ValueError, match="max_relative_step"):
        vircam.lift_reference_points(cam, pose, depth, pixels, max_relative_step=-1)


def test_correspondences_give_the_query_pose(room_scene):
    ref_cam = vircam.Camera("equirect:256x128")
    ref_pose = POSES["seq/b.jpg"]
    depth = room_scene.depth(ref_cam, ref_pose)["depth"]
    # reference keypoints at pixel centres (the depth sample's own ray), seen by a pinhole query
    ref_kp = pixel_centres(ref_cam).reshape(-1, 2)[::5]
    world, ok = vircam.lift_reference_points(ref_cam, ref_pose, depth, ref_kp)
    query_cam = vircam.Camera.from_params("pinhole", 320, 240, dict(fx=200, fy=200, cx=160, cy=120))
    w = np.eye(4)
    w[:3, :3] = vircam.rotation_from_yaw_pitch_roll(20, -5, 3)
    w[:3, 3] = (-0.5, 0.1, 0.6)
    query_pose = vircam.Pose.from_world_from_cam(w)
    in_cam = np.nan_to_num(world) @ query_pose.rotation_matrix.T + query_pose.translation
    query_kp, seen = query_cam.project(in_cam)
    seen &= ok & query_cam.in_image(np.nan_to_num(query_kp))
    idx = np.nonzero(seen)[0]
    assert len(idx) > 100
    matches = np.stack([np.arange(len(idx)), idx], axis=1)
    bearings, points, qpx = vircam.correspondences_2d3d(query_cam, query_kp[idx], ref_cam, ref_pose, ref_kp, depth,
                                                        matches)
    assert len(points) == len(idx)  # all lift: they were chosen among the liftable ones
    np.testing.assert_allclose(points, world[idx], atol=1e-12)
    np.testing.assert_allclose(qpx, query_kp[idx])
    np.testing.assert_allclose(np.linalg.norm(bearings, axis=1), 1, atol=1e-12)
    for kwargs in (dict(threshold_px=2.0, camera=query_cam), dict(threshold_deg=vircam.angular_threshold_deg(query_cam, 2.0))):
        sol = vircam.solve_absolute_pose(bearings, points, seed=1, **kwargs)
        err = vircam.pose_error(query_pose, sol.cam_from_world)
        assert err.translation_m < 1e-4 and err.rotation_deg < 1e-3
        assert len(sol.inliers) == len(points)
    with pytest.raises(ValueError, match="out of range"):
        vircam.correspondences_2d3d(query_cam, query_kp[idx], ref_cam, ref_pose, ref_kp, depth, [[0, 10**7]])
    with pytest.raises(ValueError, match="threshold_px needs camera"):
        vircam.solve_absolute_pose(bearings, points, threshold_px=2.0)

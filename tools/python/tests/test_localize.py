# Absolute pose from Python: a known pose recovered from exact 2D-3D correspondences of a 360
# camera (bearings over the whole sphere) with outliers; the inliers are exactly the true ones.
import numpy as np
import pytest

import vircam


def scene(n=200, outliers=0.3, seed=0):
    rng = np.random.default_rng(seed)
    r = vircam.rotation_from_yaw_pitch_roll(35, -10, 5)
    t = np.array([0.5, -1.0, 2.0])
    pose = vircam.Pose.from_cam_from_world(np.block([[r, t[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    bearings = rng.normal(size=(n, 3))
    bearings /= np.linalg.norm(bearings, axis=1, keepdims=True)
    depth = rng.uniform(2, 20, size=(n, 1))
    points = (bearings * depth - t) @ r  # p_in_world = R^T (p_in_cam - t)
    bad = rng.random(n) < outliers
    points[bad] = points[rng.permutation(np.flatnonzero(bad))]  # shuffled among themselves
    bad &= np.linalg.norm(points - (bearings * depth - t) @ r, axis=1) > 1e-9
    return pose, bearings, points, ~bad


def test_recovers_a_known_pose_and_its_inliers():
    truth, bearings, points, inlier = scene()
    sol = vircam.solve_absolute_pose(bearings, points, threshold_deg=0.5, seed=1)
    assert sol is not None
    e = vircam.pose_error(truth, sol.cam_from_world)
    assert e.translation_m < 1e-6 and e.rotation_deg < 1e-6
    assert sol.inliers == list(np.flatnonzero(inlier))
    assert vircam.angular_inliers(truth, bearings, points, 0.5) == list(np.flatnonzero(inlier))
    again = vircam.solve_absolute_pose(bearings, points, threshold_deg=0.5, seed=1)
    np.testing.assert_array_equal(again.cam_from_world.rotation, sol.cam_from_world.rotation)


def test_no_pose_and_bad_arguments():
    _, bearings, points, _ = scene(n=5, outliers=0)
    assert vircam.solve_absolute_pose(bearings[:3], points[:3]) is None  # fewer than 4
    with pytest.raises(ValueError, match=r"points must have shape \(\.\.\., 3\), got \(5, 2\)"):
        vircam.solve_absolute_pose(bearings, points[:, :2])
    with pytest.raises(ValueError):
        vircam.solve_absolute_pose(bearings, points[:4])  # different sizes
    with pytest.raises(ValueError):
        vircam.solve_absolute_pose(bearings, points, threshold_deg=-1)
    eq = vircam.Camera.equirect(3600, 1800)
    assert vircam.angular_threshold_deg(eq, 10) == pytest.approx(1.0)


def test_features_of_a_shifted_image_match_at_the_shift():
    # A smooth random texture and the same texture shifted by (7, 4) pixels: matched keypoints
    # must differ by exactly the shift (a SIFT keypoint is located to a small fraction of a pixel).
    rng = np.random.default_rng(3)
    coarse = rng.uniform(0, 255, size=(40, 52))
    big = np.kron(coarse, np.ones((6, 6)))
    k = np.exp(-0.5 * (np.arange(-6, 7) / 2.0) ** 2)
    k /= k.sum()
    big = np.apply_along_axis(lambda r: np.convolve(r, k, "same"), 1, big)
    big = np.apply_along_axis(lambda c: np.convolve(c, k, "same"), 0, big)
    img = big.astype(np.uint8)
    a = np.ascontiguousarray(img[20:200, 20:280])
    b = np.ascontiguousarray(img[16:196, 13:273])  # content of a moves by (+7, +4)
    kp_a, d_a = vircam.extract_features(a, max_width=0)
    kp_b, d_b = vircam.extract_features(b, max_width=0)
    assert kp_a.shape[1] == 2 and d_a.shape == (len(kp_a), 128) and d_a.dtype == np.float32
    assert len(kp_a) > 30
    m = vircam.match_features(kp_a, d_a, kp_b, d_b)
    assert len(m) > 20
    shift = kp_b[m[:, 1]] - kp_a[m[:, 0]]
    good = np.all(np.abs(shift - [7, 4]) < 0.25, axis=1)
    assert good.mean() > 0.9, shift
    with pytest.raises(TypeError, match="dtype float64"):
        vircam.extract_features(big)
    with pytest.raises(ValueError, match="differ in length"):
        vircam.match_features(kp_a, d_a, kp_b, d_b[:, :64])

# 360Loc c2: Double Sphere fisheye, 150 degrees, 1280x1024 (the paper's Table 2; docs/cameras.md).
# Rules (the same for fisheye1, fisheye2, fisheye3):
#  - xi = -0.18, alpha = 0.59: a representative wide-angle lens calibration (the Double Sphere
#    paper, Usenko et al. 2018, calibrated fisheye lenses with parameters in this range).
#  - fx = fy such that the ray at theta = FoV/2 = 75 deg from the optical axis lands at radius
#    W/2 = 640 px from the centre (the FoV's image circle spans the image width), by the Double
#    Sphere projection: fx = 640 / (sin(theta) / (alpha d2 + (1 - alpha)(xi + cos(theta)))),
#    d2 = sqrt(sin^2(theta) + (xi + cos(theta))^2); rounded to 0.01 -> 400.27.
#    (That ray is inside the model's valid domain: xi + cos(theta) > -w1 d2, w1 = (1-alpha)/alpha.)
#  - cx = W/2 = 640, cy = H/2 = 512; fov: 150 masks rays outside the FoV, as the lens's circle does.
model: double_sphere
imgw: 1280
imgh: 1024
fx: 400.27
fy: 400.27
cx: 640
cy: 512
xi: -0.18
alpha: 0.59
fov: 150

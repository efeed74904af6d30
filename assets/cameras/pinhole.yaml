# 360Loc c4: pinhole, 85 degrees, 1920x1200 (the paper's Table 2; docs/cameras.md).
# Rule: 85 degrees is the horizontal FoV, so fx = fy = (W/2) / tan(85/2 deg) = 960 / tan(42.5 deg)
# = 1047.656..., rounded to 0.1 -> 1047.7; the principal point is the image centre, cx = W/2,
# cy = H/2. (The diagonal FoV is larger: 2 atan(sqrt(960^2 + 600^2) / 1047.7) = 94.4 degrees.)
model: pinhole
imgw: 1920
imgh: 1200
fx: 1047.7
fy: 1047.7
cx: 960
cy: 600

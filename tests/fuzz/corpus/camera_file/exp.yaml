model: pinhole
imgw: 1e3
imgh: 0x10
fx: 1.0e-05
fy: .inf
cx: nan
cy: 5

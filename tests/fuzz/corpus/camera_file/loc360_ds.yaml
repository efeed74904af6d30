%YAML:1.0
imgw: 1280
imgh: 1024
fx: 313.5
fy: 313.5
cx: 640
cy: 512
xi: -0.2
alpha: 0.6

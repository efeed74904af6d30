imgw: 10
imgh: 10
fx: 5
fy: 5
cx: 5
cy: 5
xi: 0.1

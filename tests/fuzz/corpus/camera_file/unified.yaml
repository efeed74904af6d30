model: unified
imgw: 640
imgh: 480
fx: 300.5
fy: 301
cx: 320
cy: 240
alpha: 0.6

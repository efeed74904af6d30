model: cube
imgw: 600
imgh: 100

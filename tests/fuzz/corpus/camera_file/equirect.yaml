model: equirect
imgw: 4096
imgh: 2048

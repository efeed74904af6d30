model: equirect
imgw: 2147483647
imgh: 1073741824

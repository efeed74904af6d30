# 360Loc c0: the 360-degree camera, equirectangular (docs/cameras.md).
# Size: 4096x2048, the size of 360Loc's public release (the paper captured 6144x3072).
# An equirect has no parameters beyond its size (it must be twice as wide as high).
model: equirect
imgw: 4096
imgh: 2048

// vircam remap: one image of one camera -> another camera (docs/cli.md).
#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "host/views/cube_faces.h"
#include "host/io/image_io.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {
Mat3 RotationFromCli(const std::string& rotate, const std::string& quat) {
  if (!quat.empty()) return ParseRotation(RotationForm::Quaternion, quat, "--quat");
  if (!rotate.empty()) return ParseRotation(RotationForm::YawPitchRoll, rotate, "--rotate");
  return Mat3::Identity();
}

Runner AddRemapCommand(CLI::App& app) {
  struct Options {
    std::string input, to, from, rotate, quat, interp = "aa", out, mask, device;
    bool invert = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "remap", "Render camera --to from an image of camera --from (a virtual camera, or painting one back)");
  cmd->add_option("INPUT", o->input, "input image (png, jpg, exr, tif, ...; six cube faces: a path with {face})")->required();
  cmd->add_option("--to", o->to, "output camera: preset name, camera file, equirect[:WxH] or cube:S[:dice]")->required();
  cmd->add_option("--from", o->from, "input camera (default: an equirect of the input's size)");
  auto* rot = cmd->add_option("--rotate", o->rotate,
                              "YAW,PITCH,ROLL degrees: the output camera's orientation in the input camera's frame");
  cmd->add_option("--quat", o->quat, "W,X,Y,Z: the same rotation as a unit quaternion")->excludes(rot);
  cmd->add_flag("--invert-rotation", o->invert,
                "use the inverse rotation: paints back (--from CAM --to equirect) a crop made with the same --rotate");
  // aa by default: a virtual camera usually minifies the panorama, where bilinear aliases; where it
  // does not minify, aa is exactly bilinear (docs/cli.md).
  AddInterpOption(cmd, o->interp, "default aa (footprint-adaptive antialiasing)");
  cmd->add_option("--out", o->out, "output image (a cube map's six faces: a path with {face})")->required();
  cmd->add_option("--mask", o->mask, "also write the validity mask (8-bit, 255 valid, 0 not)");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    Mat3 input_from_output = RotationFromCli(o->rotate, o->quat);
    if (o->invert) input_from_output.transposeInPlace();
    // Everything that can be checked from the header and the camera files is, before the pixels
    // are decoded and before the GPU is touched.
    // A cube map may come as six face files: INPUT and --out / --mask with "{face}" (r l u d f b).
    const bool faces_in = IsCubeFacePattern(o->input);
    if (faces_in && o->from.empty())
      throw std::runtime_error(o->input + ": six cube face files need --from cube:S or cube:S:dice (or a cube camera file)");
    ImageInfo info = ProbeImage(faces_in ? CubeFacePath(o->input, 0) : std::filesystem::path(o->input));
    Camera from = o->from.empty() ? Camera::Equirect(info.width, info.height)
                                  : ResolveCamera(o->from, std::make_pair(info.width, info.height));
    if (faces_in) {
      const auto* cube = std::get_if<CubeModel>(&from.model());
      const int s = !cube ? 0 : cube->layout == CubeLayout::Dice ? from.height() / 3 : from.height();
      if (!cube || info.width != s || info.height != s)
        throw std::runtime_error(CubeFacePath(o->input, 0).string() + ": face is " + std::to_string(info.width) + "x" +
                                 std::to_string(info.height) + " but camera --from is " + from.Describe());
      info.width = from.width(), info.height = from.height();
    }
    if (from.width() != info.width || from.height() != info.height)
      throw std::runtime_error(o->input + ": image is " + std::to_string(info.width) + "x" +
                               std::to_string(info.height) + " but camera --from is " + from.Describe());
    Camera to = ResolveCamera(o->to, std::make_pair(from.width(), from.height()));
    const bool to_cube = std::holds_alternative<CubeModel>(to.model());
    for (const std::string* path : {&o->out, &o->mask})
      if (IsCubeFacePattern(*path) && !to_cube)
        throw std::runtime_error(*path + ": \"{face}\" writes a cube map's six faces, but --to is " + to.Describe());
    gpu::Context ctx(CommandContextOptions(o->device));
    Remapper remapper(ctx);
    try {
      remapper.RequireInputFits(info.width, info.height, info.channels, info.type);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(o->input + ": " + e.what());
    }
    Image input;
    if (faces_in) {
      std::array<Image, 6> faces;
      for (int f = 0; f < 6; ++f) faces[f] = ReadImage(CubeFacePath(o->input, f));
      try {
        input = JoinCubeFaces(faces, std::get<CubeModel>(from.model()).layout);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(o->input + ": " + e.what());
      }
    } else {
      input = ReadImage(o->input);
    }
    RemapResult r = remapper.Run(input, from, {to, input_from_output, *InterpFromName(o->interp)});
    auto write = [&](const std::string& path, const Image& image) {
      if (!IsCubeFacePattern(path)) return WriteImage(path, image);
      const std::array<Image, 6> faces = SplitCubeFaces(image, to);
      for (int f = 0; f < 6; ++f) WriteImage(CubeFacePath(path, f), faces[f]);
    };
    write(o->out, r.image);
    if (!o->mask.empty()) write(o->mask, r.mask);
    std::printf("%s -> %s (%s) on %s\n", o->input.c_str(), o->out.c_str(), to.Describe().c_str(),
                ctx.info().name.c_str());
    return kExitOk;
  };
}

}  // namespace vircam::cli

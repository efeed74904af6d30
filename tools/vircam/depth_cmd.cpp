// vircam depth: depth maps of a mesh for a camera at many poses (docs/cli.md, docs/depth.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "engine/core/bvh.h"
#include "engine/core/camera_file.h"
#include "engine/core/mesh_io.h"
#include "engine/gpu/context.h"
#include "engine/ops/raycast.h"
#include "host/io/atomic_file.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "tools/vircam/commands.h"
#include "host/jobs/pose_jobs.h"
#include "tools/vircam/options.h"

namespace vircam::cli {
namespace {

namespace fs = std::filesystem;

// A .npy file (NumPy's format: np.load reads it): uint32, shape (height, width).
void WriteNpyU32(const fs::path& path, const std::vector<uint32_t>& v, int width, int height) {
  std::string header = "{'descr': '<u4', 'fortran_order': False, 'shape': (" + std::to_string(height) + ", " +
                       std::to_string(width) + "), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8);
  bytes += char(header.size() & 0xff);
  bytes += char(header.size() >> 8);
  bytes += header;
  const size_t at = bytes.size();
  bytes.resize(at + v.size() * 4);
  std::memcpy(bytes.data() + at, v.data(), v.size() * 4);
  WriteFileAtomic(path, std::as_bytes(std::span(bytes)));
}

Image MillimetrePng(const Image& depth) {
  Image png(depth.width, depth.height, 1, PixelType::U16);
  for (size_t i = 0; i < size_t(depth.width) * depth.height; ++i) {
    const float m = depth.ptr<float>()[i];
    png.ptr<uint16_t>()[i] = uint16_t(std::clamp(std::lround(double(m) * 1000.0), 0l, 65535l));
  }
  return png;
}

}  // namespace

Runner AddDepthCommand(CLI::App& app) {
  struct Options {
    std::string mesh, camera, out, kind = "range", device;
    PoseFileCli poses;
    bool png_mm = false, normals = false, ids = false, force = false;
    int batch = 4;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("depth", "Depth maps of a mesh (glTF, PLY, OBJ) for a camera at every pose of a pose file");
  // --mesh: the name before --scene was the rule (docs/cli.md), kept for scripts that use it.
  cmd->add_option("--scene,--mesh", o->mesh, "the scene's mesh: .gltf .glb .ply .obj (world frame of the poses)")->required();
  cmd->add_option("--camera", o->camera, "camera: preset name, camera file, or equirect:WxH")->required();
  o->poses.Add(cmd, "pose file: 360Loc camera_pose.json / pose txt, or hloc", "360loc", true);
  cmd->add_option("--out", o->out, "output folder: <name>.exr per pose (float32 metres, 0 = no hit)")->required();
  cmd->add_option("--kind", o->kind, "range (distance along the ray, default) or z (camera-frame z)")
      ->check(CLI::IsMember(EnumNames<DepthKind>(DepthKindName, DepthKindFromName)));
  cmd->add_flag("--png-mm", o->png_mm, "also <name>.png: 16-bit millimetres (0 = no hit, saturates at 65.535 m)");
  cmd->add_flag("--normals", o->normals, "also <name>_normal.exr: world-frame normals facing the camera (RGB)");
  cmd->add_flag("--ids", o->ids, "also <name>_ids.npy: uint32 triangle index per pixel (0xffffffff = no hit)");
  cmd->add_option("--batch", o->batch, "poses per GPU submission (default 4)")->check(CLI::Range(1, 256));
  o->job.Add(cmd, "poses");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    Job job("depth", o->job.Make(), "poses");
    const Camera camera = ResolveCamera(o->camera, std::make_pair(2048, 1024));
    std::vector<std::string> bad_poses;  // a pose whose numbers are wrong fails alone
    const PoseList poses = ReadPosesKeepingBad(o->poses.poses, o->poses.Format(), bad_poses);
    MeshFileStats ms;
    const Mesh mesh = ReadMesh(o->mesh, &ms);
    std::printf("%s: %zu vertices, %zu triangles", o->mesh.c_str(), ms.vertices, ms.triangles);
    if (ms.degenerate_removed) std::printf(" (warning: %zu degenerate triangles removed)", ms.degenerate_removed);
    if (ms.skipped_primitives) std::printf(" (%zu point/line primitives skipped)", ms.skipped_primitives);
    std::printf("\n");
    const Bvh bvh = BuildBvh(mesh);
    std::printf("bvh: %zu nodes, depth %d, built in %.2f s\n", bvh.nodes.size(), bvh.depth, bvh.build_seconds);
    RaycastOptions opt;
    opt.kind = *DepthKindFromName(o->kind);
    opt.want_normals = o->normals;

    const PoseJobs plan = PlanPoseJobs(job, poses, o->poses.poses, o->out,
                                       {".exr", o->png_mm ? ".png" : "", o->normals ? "_normal.exr" : "",
                                        o->ids ? "_ids.npy" : ""}, bad_poses);
    gpu::Context ctx(CommandContextOptions(o->device));
    job.summary().device = ctx.info().name;
    Raycaster rc(ctx);
    const Raycaster::Scene scene = rc.Upload(bvh);
    ForEachBatch(plan.todo.size(), size_t(o->batch), [&](size_t b, size_t e) {
      std::vector<RaycastJob> jobs;
      for (size_t i = b; i < e; ++i) jobs.push_back({camera, plan.todo[i].pose->pose.cam_from_world()});
      const std::vector<RaycastResult> results = rc.Run(scene, jobs, opt);
      for (size_t i = b; i < e; ++i) {
        const RaycastResult& r = results[i - b];
        const std::vector<fs::path>& f = plan.todo[i].outputs;  // exr, png, normal, ids
        try {
          WriteImage(f[0], r.depth);
          if (!f[1].empty()) WriteImage(f[1], MillimetrePng(r.depth));
          if (!f[2].empty()) WriteImage(f[2], r.normals);
          if (!f[3].empty()) WriteNpyU32(f[3], r.triangle, camera.width(), camera.height());
          job.Written();
        } catch (const std::exception& ex) {
          job.Fail({f[0], std::string("pose \"") + plan.todo[i].pose->name + "\": " + ex.what()});
        }
      }
      job.Progress(e, plan.todo.size());
    });
    const int status = job.Finish();
    std::printf("%s\n", job.summary().Line().c_str());
    return status;
  };
}

}  // namespace vircam::cli

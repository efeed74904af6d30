#include "tools/vircam/devices_cmd.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <memory>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "engine/gpu/context.h"

namespace vircam::cli {
namespace {

std::string MiB(uint64_t bytes) { return std::to_string(bytes >> 20); }

}  // namespace

int RunDevicesCommand(bool json) {
  std::vector<gpu::DeviceInfo> devices;
  try {
    devices = gpu::ListDevices();
  } catch (const std::exception& e) {
    std::cerr << "vircam devices: " << e.what() << "\n";
    return 1;
  }
  if (json) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();  // keys in table order
    for (const auto& d : devices) {
      out.push_back({
          {"index", d.index},
          {"name", d.name},
          {"type", d.type_name},
          {"api_version", gpu::ApiVersionString(d.api_version)},
          {"driver", d.driver},
          {"max_storage_buffer_range", d.max_storage_buffer_range},
          {"max_texel_buffer_elements", d.max_texel_buffer_elements},
          {"max_memory_allocation_size", d.max_memory_allocation_size},
          {"max_compute_workgroup_count",
           {d.max_compute_workgroup_count[0], d.max_compute_workgroup_count[1],
            d.max_compute_workgroup_count[2]}},
          {"max_compute_workgroup_invocations", d.max_compute_workgroup_invocations},
          {"max_push_constants_size", d.max_push_constants_size},
          {"max_image_dimension_2d", d.max_image_dimension_2d},
          {"device_local_heap_bytes", d.device_local_heap_bytes},
          {"has_compute_queue", d.has_compute_queue},
      });
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  if (devices.empty()) {
    std::cout << "no Vulkan devices found\n";
    return 0;
  }
  const std::vector<std::string> header = {"#",      "name",      "type",          "api",
                                           "driver", "ssbo MiB",  "image MiB",     "max alloc MiB",
                                           "wg invoc", "local heap MiB"};
  std::vector<std::vector<std::string>> rows = {header};
  for (const auto& d : devices) {
    rows.push_back({std::to_string(d.index), d.name, d.type_name,
                    gpu::ApiVersionString(d.api_version), d.driver,
                    MiB(d.max_storage_buffer_range), MiB(d.max_texel_buffer_elements * 4),
                    MiB(d.max_memory_allocation_size),
                    std::to_string(d.max_compute_workgroup_invocations),
                    MiB(d.device_local_heap_bytes)});
  }
  std::vector<size_t> width(header.size(), 0);
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (const auto& row : rows) {
    std::string line;
    for (size_t c = 0; c < row.size(); ++c) {
      // Numbers right-aligned, text left-aligned; names and drivers are the text columns.
      const bool text = c == 1 || c == 2 || c == 4;
      const std::string pad(width[c] - row[c].size(), ' ');
      line += text ? row[c] + pad : pad + row[c];
      if (c + 1 < row.size()) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    std::cout << line << "\n";
  }
  return 0;
}

std::function<int()> AddDevicesCommand(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "devices", "List the Vulkan devices and the limits vircam honours on them");
  cmd->add_flag("--json", *json, "print JSON instead of a table");
  return [json] { return RunDevicesCommand(*json); };
}

}  // namespace vircam::cli

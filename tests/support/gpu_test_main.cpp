// main() of vircam_gpu_tests: runs the GPU tests, then destroys the shared validated Context
// while its messages still go somewhere, so leaks reported at vkDestroyDevice fail the run.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/gpu/context.h"
#include "tests/support/gpu_fixture.h"

namespace vircam::testing {
namespace {

std::mutex g_mutex;
std::unique_ptr<gpu::Context> g_context;
std::string g_error;  // why creating it failed, so later tests fail fast with the same reason
std::mutex g_messages_mutex;
std::vector<std::string> g_teardown_messages;

}  // namespace

gpu::Context& SharedGpuContext() {
  std::lock_guard lock(g_mutex);
  if (!g_context) {
    if (!g_error.empty()) throw std::runtime_error(g_error);
    try {
      gpu::ContextOptions options;
      options.validation = true;
      // Messages from the Context's own destruction are only seen here.
      options.on_validation_message = [](const std::string& m) {
        std::lock_guard lock(g_messages_mutex);
        g_teardown_messages.push_back(m);
      };
      g_context = std::make_unique<gpu::Context>(options);
    } catch (const std::exception& e) {
      g_error = e.what();
      throw;
    }
  }
  return *g_context;
}

}  // namespace vircam::testing

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  int result = RUN_ALL_TESTS();
  using namespace vircam::testing;
  if (g_context) {
    g_teardown_messages.clear();
    g_context.reset();
    if (!g_teardown_messages.empty()) {
      std::fprintf(stderr, "Vulkan validation reported while destroying the shared context:\n");
      for (const auto& m : g_teardown_messages) std::fprintf(stderr, "  %s\n", m.c_str());
      result = 1;
    }
  }
  return result;
}

#pragma once
// GpuTest: the fixture for *_gpu_test.cpp. All tests share one Context with the Khronos validation
// layer on (created on first use; a failure to create it fails every GPU test), and each test
// fails if validation reported anything while it ran.
#include <gtest/gtest.h>

#include <string>

#include "engine/gpu/context.h"

namespace vircam::testing {

// The shared context (defined in gpu_test_main.cpp). Throws what Context's constructor threw.
gpu::Context& SharedGpuContext();

class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      context_ = &SharedGpuContext();
    } catch (const std::exception& e) {
      FAIL() << "cannot create the shared Vulkan context (validation on): " << e.what();
    }
    context_->clear_validation_messages();
  }

  void TearDown() override {
    if (context_ == nullptr) return;
    const auto messages = context_->validation_messages();
    std::string text;
    for (const auto& m : messages) text += "\n  " + m;
    EXPECT_TRUE(messages.empty()) << "Vulkan validation reported:" << text;
    context_->clear_validation_messages();
  }

  gpu::Context& ctx() { return *context_; }

 private:
  gpu::Context* context_ = nullptr;
};

}  // namespace vircam::testing

find_package(CLI11 REQUIRED)
file(GLOB _cli_sources CONFIGURE_DEPENDS vircam/*.cpp)
list(FILTER _cli_sources EXCLUDE REGEX "_test\\.cpp$")
add_executable(vircam ${_cli_sources})
target_link_libraries(vircam PRIVATE vircam_host CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp vircam_warnings)

if(VIRCAM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

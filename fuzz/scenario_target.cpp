// One fuzz target per scenario reader: bytes -> file -> APP::read(file), the
// whole reading and validation step of the app. A flexinv::Error is the
// expected outcome of a bad file; anything else escaping (a raw nlohmann
// exception, std::bad_alloc, an out-of-range index) and any sanitizer report is
// a finding.
#include FLEXINV_FUZZ_HEADER

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = [] {
    char dir[] = "/tmp/flexinv-fuzz-XXXXXX";
    const char* d = ::mkdtemp(dir);
    const std::string folder = d ? d : "/tmp";
    // the manipulator scenario names its model file next to it
    std::ifstream model(FLEXINV_FUZZ_SCENARIOS "/flexarm.json", std::ios::binary);
    std::ofstream(folder + "/flexarm.json", std::ios::binary) << model.rdbuf();
    return folder + "/scenario.json";
  }();
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    (void)flexinv::apps::FLEXINV_FUZZ_NAMESPACE::read(path);
  } catch (const flexinv::Error&) {
  }
  return 0;
}

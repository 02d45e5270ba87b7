// libFuzzer harness: the binary weights file reader (readWeightsFile) and the weight checks.
#include <cstdint>

#include "cagebake/grids/error.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = cagebake_fuzz::writeInput(data, size, "cbw");
  try {
    const cagebake::BoundWeights w = cagebake::readWeightsFile(path);
    (void)cagebake::checkWeights(w);
  } catch (const cagebake::Error&) {
  }
  return 0;
}

// libFuzzer target for a bundle's manifest (docs/bundle-format.md), which every agent reads
// first: the input bytes are one manifest.json. readManifest parses it with the runtime's own
// strict JSON reader; a manifest it accepts must write back to text that reads back to the
// same manifest. A BundleError is the expected answer to bad input; any crash, sanitizer
// report, leak, hang or broken round trip is a bug.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "canopy/runtime/bundle.h"

namespace rt = canopy::runtime;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rt::BundleManifest manifest;
  try {
    manifest = rt::readManifest(text);
  } catch (const rt::BundleError&) {
    return 0;
  }
  const std::string written = rt::writeManifest(manifest);
  if (rt::writeManifest(rt::readManifest(written)) != written) std::abort();
  return 0;
}

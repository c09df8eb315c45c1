// libFuzzer target for a bundle's manifest (docs/bundle-format.md), which every agent reads
// first: the input bytes are one manifest.json. readManifest parses it with simdjson (strict
// RFC 8259) and checks every field; a manifest it accepts must write back to text that reads
// back to the same manifest. A BundleError is the expected answer to bad input; any crash,
// sanitizer report, leak, hang or broken round trip is a bug.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "canopy/format/bundle.h"

namespace format = canopy::format;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  format::BundleManifest manifest;
  try {
    manifest = format::readManifest(text);
  } catch (const format::BundleError&) {
    return 0;
  }
  const std::string written = format::writeManifest(manifest);
  if (format::writeManifest(format::readManifest(written)) != written) std::abort();
  return 0;
}

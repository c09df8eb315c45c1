// libFuzzer target for the whole front end: the input bytes are one .task
// file, parsed, checked, and its diagnostics rendered both as text (with and
// without colour) and as JSON. Any crash, sanitizer report, leak or hang in
// there is a bug; diagnostics of any kind are the expected answer.

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <streambuf>
#include <string>

#include "canopy/compiler/compilation.h"

namespace {

/// Accepts and drops everything, so rendering runs in full but writes nothing.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return traits_type::not_eof(c); }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  canopy::Compilation compilation;
  compilation.parseText("fuzz.task", std::string(reinterpret_cast<const char*>(data), size));
  compilation.check();

  NullBuffer buffer;
  std::ostream null(&buffer);
  canopy::DiagnosticEngine::RenderOptions plain;
  compilation.diags().printText(null, plain);
  canopy::DiagnosticEngine::RenderOptions colored;
  colored.color = true;
  compilation.diags().printText(null, colored);
  compilation.diags().printJson(null);
  return 0;
}

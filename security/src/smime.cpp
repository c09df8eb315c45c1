#include "canopy/security/smime.h"

#include <fmt/format.h>

#include "canopy/security/keys.h"
#include "openssl_util.h"

namespace canopy::security {

using namespace detail;

namespace {
constexpr int kFlags = PKCS7_DETACHED | PKCS7_TEXT;

Bio memoryOf(const std::string& text) {
  Bio bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  if (!bio) fail("out of memory");
  return bio;
}
}  // namespace

std::string signDocument(const std::filesystem::path& keys_dir, const std::string& text) {
  Cert ca = readCertificate(keys_dir / kCaCertFile);
  Key key = readPrivateKey(keys_dir / kCaKeyFile);
  Bio in = memoryOf(text);
  Pkcs7 p7(PKCS7_sign(ca.get(), key.get(), nullptr, in.get(), kFlags));
  if (!p7) fail("cannot sign a document with the fleet CA");
  // PKCS7_sign read the text; SMIME_write_PKCS7 writes it again as the detached part.
  Bio again = memoryOf(text);
  Bio out(BIO_new(BIO_s_mem()));
  if (!out || SMIME_write_PKCS7(out.get(), p7.get(), again.get(), kFlags) != 1) {
    fail("cannot write an S/MIME document");
  }
  BUF_MEM* memory = nullptr;
  BIO_get_mem_ptr(out.get(), &memory);
  return std::string(memory->data, memory->length);
}

std::string verifyDocument(const std::string& smime, const std::filesystem::path& ca_certificate) {
  Cert ca = readCertificate(ca_certificate);
  Bio in = memoryOf(smime);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content));
  Bio content_owner(content);
  if (!p7) fail("not an S/MIME signed document");
  if (!content) throw SecurityError("the S/MIME document has no detached text");
  STACK_OF(X509)* signers = sk_X509_new_null();
  sk_X509_push(signers, ca.get());
  Bio out(BIO_new(BIO_s_mem()));
  // As Fast DDS checks it: the signer must be the CA itself (NOINTERN ignores certificates the
  // message carries; NOVERIFY, because the CA is the trust anchor, not a chain to verify).
  const int ok = out ? PKCS7_verify(p7.get(), signers, nullptr, content, out.get(),
                                    PKCS7_TEXT | PKCS7_NOINTERN | PKCS7_NOVERIFY)
                     : 0;
  sk_X509_free(signers);
  if (ok != 1)
    fail(
        "the signature does not verify against the fleet CA: the text was changed or "
        "another key signed it");
  BUF_MEM* memory = nullptr;
  BIO_get_mem_ptr(out.get(), &memory);
  // PKCS7_TEXT signed the canonical (CRLF) form; give back the lines as they were written.
  std::string text(memory->data, memory->length);
  std::string lines;
  lines.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\r' || i + 1 >= text.size() || text[i + 1] != '\n') lines += text[i];
  }
  return lines;
}

}  // namespace canopy::security

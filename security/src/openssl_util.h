#pragma once

// Owning pointers for OpenSSL objects and the helpers every file of the part shares.

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace canopy::security::detail {

template <auto Free>
struct Deleter {
  template <typename T>
  void operator()(T* p) const {
    Free(p);
  }
};

using Bio = std::unique_ptr<BIO, Deleter<BIO_free_all>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509_free>>;
using Crl = std::unique_ptr<X509_CRL, Deleter<X509_CRL_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE_free>>;
using StoreContext = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7_free>>;

/// `what`, and OpenSSL's queued reasons; clears the queue. Throws SecurityError.
[[noreturn]] void fail(const std::string& what);

std::string readText(const std::filesystem::path& path);
/// Writes `text` to `path` with `mode` (0600 for keys), replacing it atomically.
void writeText(const std::filesystem::path& path, std::string_view text, unsigned mode);

Cert readCertificate(const std::filesystem::path& path);
Key readPrivateKey(const std::filesystem::path& path);
Crl readCrl(const std::filesystem::path& path);

std::string pemOf(X509* cert);
std::string pemOf(X509_CRL* crl);
std::string privatePemOf(EVP_PKEY* key);

/// The subject as Fast DDS prints it for its permissions check.
std::string rfc2253(const X509_NAME* name);
/// One entry of the subject, empty when there is none.
std::string subjectEntry(const X509_NAME* name, int nid);
/// `2026-12-21T06:00:00` (UTC).
std::string isoTime(const ASN1_TIME* time);

}  // namespace canopy::security::detail

#include "openssl_util.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <ctime>
#include <fstream>
#include <sstream>

#include "canopy/security/keys.h"

namespace canopy::security::detail {

void fail(const std::string& what) {
  std::string reasons;
  for (unsigned long e = ERR_get_error(); e != 0; e = ERR_get_error()) {
    char buffer[256];
    ERR_error_string_n(e, buffer, sizeof buffer);
    reasons += reasons.empty() ? " (" : "; ";
    reasons += buffer;
  }
  if (!reasons.empty()) reasons += ")";
  throw SecurityError(what + reasons);
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SecurityError(fmt::format("{}: cannot read the file", path.string()));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeText(const std::filesystem::path& path, std::string_view text, unsigned mode) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::filesystem::path temporary = path.string() + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC,
                        static_cast<mode_t>(mode));
  if (fd < 0) throw SecurityError(fmt::format("{}: cannot write the file", path.string()));
  // open() applies the umask; a key must be 0600 whatever it is.
  bool ok = ::fchmod(fd, static_cast<mode_t>(mode)) == 0;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ::close(fd) == 0 && ok;
  if (!ok || std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::filesystem::remove(temporary, ec);
    throw SecurityError(fmt::format("{}: cannot write the file", path.string()));
  }
}

namespace {
Bio fileBio(const std::filesystem::path& path) {
  const std::string text = readText(path);
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || BIO_write(bio.get(), text.data(), static_cast<int>(text.size())) !=
                  static_cast<int>(text.size())) {
    fail("out of memory");
  }
  return bio;
}

std::string drain(BIO* bio) {
  BUF_MEM* memory = nullptr;
  BIO_get_mem_ptr(bio, &memory);
  return memory ? std::string(memory->data, memory->length) : std::string();
}
}  // namespace

Cert readCertificate(const std::filesystem::path& path) {
  Bio bio = fileBio(path);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(fmt::format("{}: not a PEM certificate", path.string()));
  return cert;
}

Key readPrivateKey(const std::filesystem::path& path) {
  Bio bio = fileBio(path);
  Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  if (!key) fail(fmt::format("{}: not a PEM private key", path.string()));
  return key;
}

Crl readCrl(const std::filesystem::path& path) {
  Bio bio = fileBio(path);
  Crl crl(PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr));
  if (!crl) fail(fmt::format("{}: not a PEM certificate revocation list", path.string()));
  return crl;
}

std::string pemOf(X509* cert) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || PEM_write_bio_X509(bio.get(), cert) != 1) fail("cannot write a certificate");
  return drain(bio.get());
}

std::string pemOf(X509_CRL* crl) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || PEM_write_bio_X509_CRL(bio.get(), crl) != 1) fail("cannot write a CRL");
  return drain(bio.get());
}

std::string privatePemOf(EVP_PKEY* key) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio ||
      PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1) {
    fail("cannot write a private key");
  }
  return drain(bio.get());
}

std::string rfc2253(const X509_NAME* name) {
  Bio bio(BIO_new(BIO_s_mem()));
  // The flags of Fast DDS 2.9's PKIDH.cpp, so that the grant's subject compares equal.
  if (!bio || X509_NAME_print_ex(bio.get(), name, 0, XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB) < 0) {
    fail("cannot print a subject name");
  }
  return drain(bio.get());
}

std::string subjectEntry(const X509_NAME* name, int nid) {
  const int index = X509_NAME_get_index_by_NID(name, nid, -1);
  if (index < 0) return {};
  const ASN1_STRING* data = X509_NAME_ENTRY_get_data(X509_NAME_get_entry(name, index));
  return std::string(reinterpret_cast<const char*>(ASN1_STRING_get0_data(data)),
                     static_cast<std::size_t>(ASN1_STRING_length(data)));
}

std::string isoTime(const ASN1_TIME* time) {
  std::tm tm{};
  if (ASN1_TIME_to_tm(time, &tm) != 1) fail("cannot read a certificate's time");
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

}  // namespace canopy::security::detail

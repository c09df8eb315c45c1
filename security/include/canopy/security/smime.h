#pragma once

/// Signed documents as DDS Security reads them: S/MIME, a detached PKCS#7 signature over the
/// text (PKCS7_sign with PKCS7_DETACHED | PKCS7_TEXT), the signer being the fleet's CA.

#include <filesystem>
#include <string>

namespace canopy::security {

/// `text` signed with DIR's CA key: the S/MIME message.
std::string signDocument(const std::filesystem::path& keys_dir, const std::string& text);

/// The text of `smime` (with LF line ends, as it was signed) if the CA certificate at
/// `ca_certificate` signed it, else throws SecurityError saying why.
std::string verifyDocument(const std::string& smime, const std::filesystem::path& ca_certificate);

}  // namespace canopy::security

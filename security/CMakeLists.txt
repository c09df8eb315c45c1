# canopy::security — DDS Security for a fleet (docs/security.md): the keys directory (CA, host
# certificates, CRL), the governance and permissions documents derived from a bundle manifest,
# their S/MIME signatures, and the checks an agent makes before it starts a secured participant.

find_package(OpenSSL REQUIRED)
add_library(canopy_security STATIC
  src/keys.cpp
  src/openssl_util.cpp
  src/policy.cpp
  src/secure_bundle.cpp
  src/smime.cpp
  src/startup_check.cpp)
add_library(canopy::security ALIAS canopy_security)
target_include_directories(canopy_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_security
  PUBLIC canopy::format
  PRIVATE OpenSSL::Crypto fmt::fmt canopy::warnings)
target_compile_features(canopy_security PUBLIC cxx_std_20)
set_target_properties(canopy_security PROPERTIES POSITION_INDEPENDENT_CODE ON)

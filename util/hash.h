// SHA-256 digests (OpenSSL) for input hashes, cache keys and image checksums.
#pragma once
#include <cstddef>
#include <string>
#include <string_view>

namespace millviz {
std::string sha256_hex(std::string_view data);
std::string sha256_hex(const void* data, std::size_t size);
}  // namespace millviz

#include "serial.h"

#include <fstream>
#include <sstream>

#include "hash.h"
#include "io.h"

namespace millviz {

void write_checked_file(const std::filesystem::path& p, const char magic[8], const std::string& payload) {
  std::string out(magic, 8);
  out += payload;
  out += sha256_hex(payload);
  write_file_atomic(p, out);
}

std::string read_checked_file(const std::filesystem::path& p, const char magic[8]) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw CorruptFileError(p.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  if (s.size() < 8 + 64 || s.compare(0, 8, magic, 8) != 0)
    throw CorruptFileError(p.string() + ": not a millviz file of this kind or version (expected magic '" +
                           std::string(magic, 8) + "')");
  std::string payload = s.substr(8, s.size() - 8 - 64);
  if (sha256_hex(payload) != s.substr(s.size() - 64))
    throw CorruptFileError(p.string() + ": corrupt (its SHA-256 does not match its contents; delete it to start over)");
  return payload;
}

}  // namespace millviz

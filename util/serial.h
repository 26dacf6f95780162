// Binary serialisation of checkpoints and cached trajectories: little-endian PODs and vectors, a magic
// and version in front, a SHA-256 of the payload at the end, so that a truncated or corrupt file is
// detected and named instead of being half-read.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace millviz {

struct CorruptFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ByteWriter {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod<std::uint64_t>(v.size());
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    buf_.append(s);
  }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

class ByteReader {
 public:
  ByteReader(const std::string& data, std::string name) : d_(data), name_(std::move(name)) {}
  template <class T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (d_.size() - pos_) / sizeof(T)) fail("a list of " + std::to_string(n) + " items runs past the end");
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), d_.data() + pos_, n * sizeof(T));  // an empty vector's data() may be null
    pos_ += n * sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s = d_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == d_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw CorruptFileError(name_ + ": corrupt (" + what + " at byte " + std::to_string(pos_) + ")");
  }

 private:
  void need(std::size_t n) const {
    if (n > d_.size() - pos_) fail("truncated");
  }
  const std::string& d_;
  std::size_t pos_ = 0;
  std::string name_;
};

// File = magic (8 bytes) + payload + SHA-256 hex of the payload (64 bytes). Written atomically.
void write_checked_file(const std::filesystem::path& p, const char magic[8], const std::string& payload);
// Returns the payload; throws CorruptFileError naming the file when the magic, length or digest is wrong.
std::string read_checked_file(const std::filesystem::path& p, const char magic[8]);

}  // namespace millviz

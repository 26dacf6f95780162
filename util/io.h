// Output files: every write goes to a temporary file in the target folder and is renamed over the
// target, so a reader never sees a half-written file and a failed run never damages an old one.
#pragma once
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace millviz {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A write that failed midway (disk full, I/O error): a runtime failure, not bad input. The target is
// untouched and no temporary file is left.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Creates `dir` (and parents) and checks that a file can be created in it. Throws OutputError
// naming the folder and the reason.
void ensure_writable_dir(const std::filesystem::path& dir);

// Writes `content` to `path` atomically (temporary file + fsync + rename). Throws OutputError.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

// Reads a whole file; throws OutputError naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& path);

// Formats a double with the shortest text that reads back to the same value (data files: exact).
std::string fmt(double v);

// Formats a double for messages: `digits` significant digits, trailing zeros dropped, an exponent only
// for very small or very large magnitudes ("0.30054", "553.2", "2e-5", "12346"); "nan", "inf" as such.
std::string fmt_sig(double v, int digits = 4);

// Formats a duration for messages, from seconds [s]: "0.4 s", "42 s", "3 min 20 s", "2 h 05 min".
std::string fmt_duration(double seconds);

}  // namespace millviz

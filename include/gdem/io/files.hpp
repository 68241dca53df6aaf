// gdem/io/files.hpp — output files that a killed program never leaves half-written.
//
// line_file appends whole lines: each line reaches the file with one write(2) call, so a signal
// or a crash leaves the file ending at a line boundary. write_atomically writes <path>.tmp and
// renames it over <path>. keep_lines rewrites a file (atomically) keeping only the lines a
// predicate accepts, as a resumed run does with the rows past its checkpoint.
#pragma once

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <unistd.h>

namespace gdem::io {

class line_file {
public:
  line_file() = default;
  line_file(const line_file&) = delete;
  line_file& operator=(const line_file&) = delete;
  ~line_file() { close(); }

  /// Open for appending; `truncate` empties the file first.
  void open(const std::string& path, bool truncate) {
    close();
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | (truncate ? O_TRUNC : 0),
                 0644);
    if (fd_ < 0)
      throw std::runtime_error("cannot write '" + path + "'");
    path_ = path;
  }
  [[nodiscard]] bool is_open() const noexcept { return fd_ >= 0; }

  /// Append `line` (which should end in '\n') with one write call (retried if interrupted).
  void write(const std::string& line) {
    std::size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR)
        continue;
      if (n <= 0)
        throw std::runtime_error("error writing '" + path_ + "'");
      done += static_cast<std::size_t>(n);
    }
  }

  void close() noexcept {
    if (fd_ >= 0)
      ::close(fd_);
    fd_ = -1;
  }

private:
  int fd_ = -1;
  std::string path_;
};

/// Write `text` to `path` through `path`.tmp and a rename.
inline void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    os << text;
    os.flush();
    if (!os)
      throw std::runtime_error("cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot move '" + tmp + "' into place");
}

/// Rewrite `path` keeping the lines (without their '\n') for which keep(line, index) is true;
/// a last line without its '\n' (a cut line) is dropped. Returns the number of lines kept.
inline std::size_t keep_lines(const std::string& path,
                              const std::function<bool(const std::string&, std::size_t)>& keep) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error("cannot read '" + path + "'");
  std::string out, line;
  std::size_t k = 0, kept = 0;
  while (std::getline(in, line)) {
    if (in.eof())
      break; // no '\n' after it
    if (keep(line, k++)) {
      out += line;
      out += '\n';
      ++kept;
    }
  }
  in.close();
  write_atomically(path, out);
  return kept;
}

} // namespace gdem::io

// gdem-run: progress on standard error — steps/s, ETA, phi, I, mu_1. A live line on a terminal,
// plain lines (at most every 10 s and at each tenth of the run) otherwise.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace gdem_run {

class progress {
public:
  progress(std::string mode) {
    enabled_ = mode != "none";
    live_ = mode == "auto" && isatty(STDERR_FILENO) != 0;
  }

  /// A phase of `total` steps; a resumed one starts at step `start` (the rate counts from there).
  void begin(const std::string& phase, std::uint64_t total, std::uint64_t start = 0) {
    phase_ = phase;
    total_ = total;
    start_ = start;
    t0_ = last_ = clock::now();
    next_tenth_ = 1;
  }

  void update(std::uint64_t done, double phi, double inertial, double mu1, bool force = false) {
    if (!enabled_)
      return;
    const auto now = clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    const double frac = total_ ? double(done) / double(total_) : 0.0;
    bool due = force || (live_ ? since > 0.25 : since > 10.0);
    if (!live_ && frac * 10 >= next_tenth_) {
      due = true;
      while (frac * 10 >= next_tenth_)
        ++next_tenth_;
    }
    if (!due)
      return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - t0_).count();
    const double rate = el > 0 && done > start_ ? double(done - start_) / el : 0.0;
    const double eta = rate > 0 ? double(total_ - std::min(done, total_)) / rate : 0.0;
    std::fprintf(stderr,
                 "%s[%s] %llu/%llu (%3.0f%%) %8.0f steps/s ETA %s | phi %.4f I %.4g mu1 %.4f%s",
                 live_ ? "\r" : "", phase_.c_str(), static_cast<unsigned long long>(done),
                 static_cast<unsigned long long>(total_), 100 * frac, rate, format(eta).c_str(),
                 phi, inertial, mu1, live_ ? "   " : "\n");
    std::fflush(stderr);
  }

  void end() {
    if (enabled_ && live_)
      std::fprintf(stderr, "\n");
  }

private:
  using clock = std::chrono::steady_clock;
  static std::string format(double s) {
    char buf[32];
    const long t = static_cast<long>(s + 0.5);
    if (t >= 3600)
      std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else
      std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
    return buf;
  }
  bool enabled_ = true, live_ = false;
  std::string phase_;
  std::uint64_t total_ = 0, start_ = 0;
  int next_tenth_ = 1;
  clock::time_point t0_, last_;
};

} // namespace gdem_run

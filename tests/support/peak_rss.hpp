// The process's peak resident set size, for the tests that feed a reader a hostile stream and
// check that its memory stays bounded by its configuration, not by the input.
#pragma once

#include <sys/resource.h>

namespace lqdg::test {

/// The peak RSS of this process so far, in KiB (getrusage's ru_maxrss).
inline long peak_rss_kib() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace lqdg::test

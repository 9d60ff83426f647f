// Force-included into fuzz_toml's sources (tests/fuzz/CMakeLists.txt): toml++ compiled as the
// programs get it. They link Debian's libtomlplusplus, built with NDEBUG by gcc, where
// TOML_ASSERT_ASSUME compiles to nothing and the parser's own checks report the error (a table
// header "[" followed by a line break is "expected bare key starting character", exit 2). Built
// header-only here, without NDEBUG, those assumptions would be assertions that abort before the
// parser reports, which no program ever does.
#pragma once
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0)
#endif

#pragma once
// Test helpers shared by every test executable.
//
// Real data (JAFFE, clips, annotated landmarks) lives outside the repository
// in ../shared/data. Tests find it through one data root: the PADFACE_DATA
// environment variable, else the PADFACE_DATA_ROOT CMake option (compiled
// in). Where it is missing, a test that needs it SKIPS with a clear message,
// unless PADFACE_REQUIRE_DATA=1 (set by .ci/run), where it FAILS.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "padface/core/model_files.h"

namespace padface::test {

inline std::string DataRoot() {
  if (const char* env = std::getenv("PADFACE_DATA"); env && *env) return env;
#ifdef PADFACE_TEST_DATA_ROOT
  return PADFACE_TEST_DATA_ROOT;
#else
  return "";
#endif
}

inline bool DataRequired() {
  const char* req = std::getenv("PADFACE_REQUIRE_DATA");
  return req && std::string(req) == "1";
}

// Source tree root (for models/, recordings/).
inline std::string SourceRoot() { return PADFACE_TEST_SOURCE_ROOT; }

// Runs a shell command line; returns its exit code (-1 if it did not exit
// normally), its stdout and stderr together in *out.
inline int RunCommand(const std::string& command_line, std::string* out) {
  FILE* p = ::popen((command_line + " 2>&1").c_str(), "r");
  std::string text;
  if (p) {
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) text.append(buf, n);
  }
  const int status = p ? ::pclose(p) : -1;
  *out = text;
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The hand-designed PEP-to-FAP templates (models/pep_fap_hand.json). Tests
// whose expectations are stated against those values use them; the shipped,
// JAFFE-calibrated set is covered by the database tests.
inline const PepFapTemplates& HandTemplates() {
  static const PepFapTemplates t = [] {
    auto r = LoadPepFapTemplates(SourceRoot() + "/models/pep_fap_hand.json");
    PADFACE_CHECK(r.ok(), "models/pep_fap_hand.json must load");
    return *r;
  }();
  return t;
}

}  // namespace padface::test

// Declares `var` as the absolute path of `relative` inside the data root;
// skips (or fails, when data is required) the current test when it is absent.
#define PADFACE_REQUIRE_DATA_PATH(var, relative)                                   \
  const std::string var = ::padface::test::DataRoot() + "/" + (relative);          \
  do {                                                                              \
    if (!std::filesystem::exists(var)) {                                            \
      if (::padface::test::DataRequired()) {                                        \
        FAIL() << "required test data missing: " << var                             \
               << " (set PADFACE_DATA to the shared data root)";                    \
      } else {                                                                      \
        GTEST_SKIP() << "test data not found: " << var                              \
                     << " (set PADFACE_DATA to ../shared/data to run this test)";   \
      }                                                                             \
    }                                                                               \
  } while (0)

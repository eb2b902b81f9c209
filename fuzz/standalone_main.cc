// A driver for the fuzz targets without libFuzzer (the default GCC build):
// runs LLVMFuzzerTestOneInput on every seed file, then on seeded random
// mutations of them (bit flips, byte changes, inserted "interesting" tokens
// such as nan, 1e400, deep brackets, CR and a BOM, deletions, duplications,
// splices) for a set time or number of runs. A crash or sanitizer report
// fails the run. It finds fewer bugs than libFuzzer's coverage-guided search
// (scripts/fuzz.sh); CTest runs it for a few seconds per target.
//
// Usage: TARGET [--seconds S] [--runs N] [--seed K] FILE_OR_FOLDER...
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const char* const kTokens[] = {"nan",  "-inf", "1e400", "1e-400", "4294967297", "-1",
                               "0",    "\r",   "\r\n",  "\n",     "\xEF\xBB\xBF", "\"",
                               ",",    "[[[[[[[[", "{\"a\":", "]}", "\\u0000", "1e308",
                               "null", "true", "#",     "=",      ";",          "\t"};

std::string Mutate(std::string s, const std::vector<std::string>& corpus, std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  const int steps = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < steps; ++k) {
    switch (rng() % 7) {
      case 0:
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1:
        if (!s.empty()) s[pick(s.size())] = static_cast<char>(rng() & 0xFF);
        break;
      case 2:
        s.insert(pick(s.size() + 1), kTokens[pick(sizeof kTokens / sizeof kTokens[0])]);
        break;
      case 3:
        if (!s.empty()) {
          const size_t at = pick(s.size());
          s.erase(at, 1 + pick(std::min<size_t>(64, s.size() - at)));
        }
        break;
      case 4:
        if (!s.empty() && s.size() < (1u << 20)) {
          const size_t at = pick(s.size());
          const size_t len = 1 + pick(std::min<size_t>(256, s.size() - at));
          s.insert(pick(s.size() + 1), s.substr(at, len));
        }
        break;
      case 5: {
        const std::string& other = corpus[pick(corpus.size())];
        if (!other.empty()) s = s.substr(0, pick(s.size() + 1)) + other.substr(pick(other.size()));
        break;
      }
      case 6:
        if (!s.empty()) s.resize(pick(s.size()));
        break;
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10;
  long runs = -1;
  uint64_t seed = 2007;
  std::vector<std::string> corpus;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--runs" && i + 1 < argc) {
      runs = std::atol(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.is_regular_file()) corpus.push_back(Read(e.path()));
    } else if (std::filesystem::is_regular_file(a)) {
      corpus.push_back(Read(a));
    } else {
      std::fprintf(stderr, "%s: no such seed file or folder: %s\n", argv[0], a.c_str());
      return 2;
    }
  }
  if (corpus.empty()) corpus.push_back("");
  const auto start = std::chrono::steady_clock::now();
  long executions = 0;
  for (const std::string& s : corpus) {
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(s.data()), s.size());
    ++executions;
  }
  std::mt19937_64 rng(seed);
  for (;;) {
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (runs >= 0 ? executions >= runs : el >= seconds) break;
    const std::string m = Mutate(corpus[rng() % corpus.size()], corpus, rng);
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(m.data()), m.size());
    ++executions;
  }
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: %ld executions in %.1f s (%zu seeds), no crash\n", argv[0], executions, el,
              corpus.size());
  return 0;
}

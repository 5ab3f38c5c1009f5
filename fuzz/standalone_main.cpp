// A libFuzzer-compatible driver for compilers without -fsanitize=fuzzer (g++):
//   TARGET FILE...                          replay each file once
//   TARGET -max_total_time=S [-seed=N] DIR...  mutate the files in DIR for S seconds
// Mutations: byte flips, deletions, insertions, chunk copies and JSON tokens
// ("1e400", "true", "[", "{", "\"k\":", "-0", "5e-324", ...) spliced in. Not
// coverage-guided: a smoke fuzzer that CI can run under ASan/UBSan; use the
// clang build (libFuzzer) for real campaigns.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void run(const std::string& s) { LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()); }

std::string mutate(std::string s, std::mt19937_64& rng, const std::vector<std::string>& seeds) {
  static const char* tokens[] = {"1e400", "-1e400", "true", "false", "null", "[", "]", "{", "}", "\"k\":", ",",
                                 "-0", "5e-324", "1e308", "2147483647", "9223372036854775808", "2.7", "\"\"",
                                 "[[", "{\"a\":{\"a\":", "\"abc\"", "0", "-1", "\\u0000", "\xff"};
  const int n = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < n; ++k) {
    const std::size_t pos = s.empty() ? 0 : rng() % (s.size() + 1);
    switch (rng() % 6) {
      case 0:
        if (!s.empty() && pos < s.size()) s[pos] = static_cast<char>(s[pos] ^ (1 << (rng() % 8)));
        break;
      case 1:
        if (!s.empty() && pos < s.size()) s.erase(pos, 1 + rng() % std::min<std::size_t>(16, s.size() - pos));
        break;
      case 2:
        s.insert(pos, tokens[rng() % (sizeof tokens / sizeof *tokens)]);
        break;
      case 3: {  // replace a number-looking run with a token
        std::size_t e = pos;
        while (e < s.size() && (std::isdigit(static_cast<unsigned char>(s[e])) || s[e] == '.' || s[e] == 'e' || s[e] == '-')) ++e;
        s.replace(pos, e - pos, tokens[rng() % (sizeof tokens / sizeof *tokens)]);
        break;
      }
      case 4: {  // copy a chunk of another seed here
        const std::string& o = seeds[rng() % seeds.size()];
        if (!o.empty()) {
          const std::size_t a = rng() % o.size(), len = 1 + rng() % std::min<std::size_t>(200, o.size() - a);
          s.insert(pos, o.substr(a, len));
        }
        break;
      }
      default:
        if (!s.empty()) s.resize(rng() % s.size());  // truncate
        break;
    }
  }
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  double seconds = -1;
  std::uint64_t seed = 1;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("-max_total_time=", 0) == 0) seconds = std::stod(a.substr(16));
    else if (a.rfind("-seed=", 0) == 0) seed = std::stoull(a.substr(6));
    else if (a[0] == '-') continue;  // other libFuzzer flags: ignored
    else if (std::filesystem::is_directory(a))
      for (const auto& e : std::filesystem::directory_iterator(a)) {
        if (e.is_regular_file()) inputs.push_back(slurp(e.path()));
      }
    else inputs.push_back(slurp(a));
  }
  if (inputs.empty()) inputs.push_back("{}");
  for (const auto& s : inputs) run(s);
  if (seconds <= 0) {
    std::printf("replayed %zu inputs\n", inputs.size());
    return 0;
  }
  std::mt19937_64 rng(seed);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  long runs = 0;
  std::vector<std::string> pool = inputs;
  while (std::chrono::steady_clock::now() < end) {
    std::string s = mutate(pool[rng() % pool.size()], rng, inputs);
    run(s);
    if (pool.size() < 4096 && rng() % 8 == 0) pool.push_back(std::move(s));  // stack mutations
    ++runs;
  }
  std::printf("standalone fuzzing: %ld runs in %.0f s, %zu seeds, no finding\n", runs, seconds, inputs.size());
  return 0;
}

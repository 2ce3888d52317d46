// Running the real binary from a test: one shell command line, its exit status and its output
// (stdout and stderr together), as a user would see them. Used by the tests that go through `silo`.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace silo::test {

struct Result {
  int status;          // the exit status, or 128 + the signal that ended it
  std::string output;  // stdout and stderr together
};

inline Result sh(const std::string& cmd) {
  Result r{-1, ""};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace silo::test

#include "support/test_util.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace horde::testing {

SparseVector Binary(std::initializer_list<FeatureIndex> indices) {
  SparseVector v(indices.size());
  for (FeatureIndex i : indices) v.push_back(i);
  return v;
}

SparseVector Real(std::initializer_list<std::pair<FeatureIndex, double>> entries) {
  SparseVector v(entries.size());
  for (const auto& [i, x] : entries) v.push_back(i, x);
  return v;
}

std::string TestDataPath(const std::string& relative) {
  return std::string(HORDE_SOURCE_DIR) + "/tests/data/" + relative;
}

std::string HordeBinary() {
  if (const char* env = std::getenv("HORDE_BINARY")) return env;
  return HORDE_BINARY;
}

namespace {
std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

int RunCommand(const std::string& command, std::string* out, std::string* err) {
  char out_path[] = "/tmp/horde_test_out_XXXXXX";
  char err_path[] = "/tmp/horde_test_err_XXXXXX";
  const int fo = mkstemp(out_path);
  const int fe = mkstemp(err_path);
  if (fo < 0 || fe < 0) return -1;
  const std::string full = command + " >" + out_path + " 2>" + err_path;
  const int status = std::system(full.c_str());
  if (out) *out = Slurp(out_path);
  if (err) *err = Slurp(err_path);
  std::remove(out_path);
  std::remove(err_path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace horde::testing

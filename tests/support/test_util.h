// Helpers shared by the tests.
#ifndef HORDE_TESTS_SUPPORT_TEST_UTIL_H_
#define HORDE_TESTS_SUPPORT_TEST_UTIL_H_

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "horde/features/sparse_vector.h"

namespace horde::testing {

// A binary sparse vector with these active indices.
SparseVector Binary(std::initializer_list<FeatureIndex> indices);
// A real-valued sparse vector from (index, value) pairs.
SparseVector Real(std::initializer_list<std::pair<FeatureIndex, double>> entries);

// The path of a file in tests/data/ (reference data, tests/data/README.md).
std::string TestDataPath(const std::string& relative);
// The path of the horde binary under test.
std::string HordeBinary();

// Runs a shell command; returns its exit code and fills stdout / stderr.
int RunCommand(const std::string& command, std::string* out, std::string* err);

}  // namespace horde::testing

#endif  // HORDE_TESTS_SUPPORT_TEST_UTIL_H_

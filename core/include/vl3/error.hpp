// vl3 error type: every failure a user can cause is reported as vl3::Error,
// whose message names the file, the field and what was expected.
#pragma once
#include <stdexcept>
#include <string>

namespace vl3 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Builds "<where>: <what>" so that messages always start with the file or key at fault.
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw Error(where.empty() ? what : where + ": " + what);
}

}  // namespace vl3

// A scratch folder under /tmp for one test, removed with everything in it
// when the test ends.
#pragma once
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

namespace hbeo::data::testing {

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& prefix) {
    std::string t = "/tmp/" + prefix + "_XXXXXX";  // mkdtemp replaces the X's with a unique suffix
    path = ::mkdtemp(t.data());
  }
  ~TempDir() { std::system(("rm -rf '" + path + "'").c_str()); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  // Writes text to path/name and returns that path.
  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = path + "/" + name;
    std::ofstream(p) << text;
    return p;
  }
};

}  // namespace hbeo::data::testing
